"""Index constants of the vectors shared by the dynamics front end and its Numba kernels.

Three flat float64 vectors cross the Python/Numba boundary:

* the **state** ``s`` (``N_STATE`` entries): the five reduced coordinates of MODEL.md section 5 and their
  time derivatives, SI units (m and m/s).  ``x`` is the dynamic transmission error (DTE) along the
  transverse line of action, ``x = r_bp theta_p - r_bg theta_g``;
* the **packed parameters** ``p`` (``N_PARAM`` entries): masses, stiffnesses, damping coefficients and
  geometry, already converted to the quantities the right-hand side uses (damping coefficients, not ratios);
* the **statistics** ``st`` (``N_STAT`` entries) filled by one stretch: running sums over the recorded part.

Inside the kernels two more layouts hold the inputs of the RK4 stages (:mod:`ecvt_gym.dynamics.kernels`):

* the **period values** (``N_PERIOD_VALUES`` entries, ``PERIOD_*``): the speed and torque constants of one
  mesh period, formed once per period;
* the **stage blocks** (``N_STAGE_VALUES`` entries each, ``STAGE_*``): what the right-hand side needs at one
  stage phase; an RK4 step reads three consecutive blocks (start, middle, end phase).

The statics constants (``K_*``: what the static equilibrium, the mesh damping and the torque-dependent
packing read), the contact zones (``ZONE_*``) and the kernels' status codes (``STATUS_*``) complete the
list.  Every index lives here, nowhere else, so that a kernel and its front end cannot drift apart.
"""

from __future__ import annotations

# --- state vector -------------------------------------------------------------------------------------------
S_Y_P = 0  # pinion axial displacement y_p (m)
S_Z_P = 1  # pinion displacement along the line of action z_p (m)
S_Y_G = 2  # gear axial displacement y_g (m)
S_Z_G = 3  # gear displacement along the line of action z_g (m)
S_X = 4  # dynamic transmission error x = r_bp theta_p - r_bg theta_g (m)
S_V_Y_P = 5  # dy_p/dt (m/s)
S_V_Z_P = 6  # dz_p/dt (m/s)
S_V_Y_G = 7  # dy_g/dt (m/s)
S_V_Z_G = 8  # dz_g/dt (m/s)
S_V_X = 9  # dx/dt (m/s)
N_DOF = 5
N_STATE = 10

STATE_NAMES = (
    "y_p_m",
    "z_p_m",
    "y_g_m",
    "z_g_m",
    "dte_m",
    "v_y_p_m_s",
    "v_z_p_m_s",
    "v_y_g_m_s",
    "v_z_g_m_s",
    "v_dte_m_s",
)

# --- packed parameter vector --------------------------------------------------------------------------------
P_MASS_P = 0  # pinion mass m_p (kg)
P_MASS_G = 1  # gear mass m_g (kg)
P_MASS_E = 2  # equivalent torsional mass m_e = I_p I_g / (I_p r_bg^2 + I_g r_bp^2) (kg), DTE coordinate
P_K_Y_P = 3  # pinion bearing axial stiffness (N/m), along y
P_K_Z_P = 4  # pinion bearing radial stiffness (N/m), along the line of action z
P_K_Y_G = 5  # gear bearing axial stiffness (N/m)
P_K_Z_G = 6  # gear bearing radial stiffness (N/m)
P_C_Y_P = 7  # pinion bearing axial damping coefficient (N s/m)
P_C_Z_P = 8  # pinion bearing radial damping coefficient (N s/m)
P_C_Y_G = 9  # gear bearing axial damping coefficient (N s/m)
P_C_Z_G = 10  # gear bearing radial damping coefficient (N s/m)
P_C_MESH = 11  # mesh damping coefficient along the tooth normal (N s/m), active in contact only
P_SIN_BETA_B = 12  # sin of the base helix angle
P_COS_BETA_B = 13  # cos of the base helix angle
P_BASE_RADIUS_P = 14  # pinion base radius r_bp (m)
P_HALF_BACKLASH = 15  # half backlash b along the tooth normal (m)
P_STE_AMPLITUDE = 16  # static transmission error amplitude e_a along the tooth normal (m)
P_STE_PHASE = 17  # static transmission error phase phi (rad)
P_TEETH_P = 18  # pinion tooth count z_p: mesh frequency f_mesh = z_p n_p / 60
P_DIVERGENCE_BOUND = 19  # |x| above this (m) is reported as divergence
P_LYAP_LENGTH = 20  # length scale of the Lyapunov distance (m); velocities are scaled by it times omega_mesh
P_GAP_DAMPING = 21  # share of the mesh damping kept while the teeth are apart (0: contact only, 1: always)
P_EXCITATION_CYCLES = 22  # 0: the STE is the sinusoid above; n >= 1: the excitation table spans n mesh cycles
N_PARAM = 23

# --- statics constants: what the static equilibrium, the mesh damping and the packing read (packing.py) -
K_SIN_BETA_B = 0
K_COS_BETA_B = 1
K_BASE_RADIUS_P = 2  # m
K_K_Y_P = 3  # pinion bearing axial stiffness (N/m)
K_K_Z_P = 4  # pinion bearing radial stiffness (N/m)
K_K_Y_G = 5  # gear bearing axial stiffness (N/m)
K_K_Z_G = 6  # gear bearing radial stiffness (N/m)
K_HALF_BACKLASH = 7  # the model's half backlash (m)
K_MESH_DAMPING_RATIO = 8  # zeta_m
K_MASS_E = 9  # equivalent mass of the DTE coordinate (kg)
K_K_MIN = 10  # smallest tabulated mesh stiffness of either flank (N/m)
K_EXCITATION_BOUND = 11  # largest half backlash + largest STE (m)
N_STATICS = 12

# --- excitation table: the teeth-driven STE and half backlash over the error period (see force_law) ----
EXC_STE = 0  # flank-mean unloaded transmission error e_m = (e_d + e_c) / 2 along the tooth normal (m)
EXC_STE_RATE = 1  # de_m/dphase (m per mesh cycle)
EXC_HALF_BACKLASH = 2  # widening of the half backlash by the flanks' unloaded TE, (u_d + u_c) / 2 (m)
EXC_HALF_BACKLASH_RATE = 3  # its rate per mesh cycle (m per cycle)
N_EXC_ROWS = 4

# --- statistics of one stretch ------------------------------------------------------------------------------
ST_DTE_SHIFT = (
    0  # DTE at the start of the recorded part (m): sums below are taken about it (less cancellation)
)
ST_DTE_SUM = 1  # sum of (x - shift) over every recorded RK4 step
ST_DTE_SQSUM = 2  # sum of (x - shift)^2
ST_DTE_MIN = 3  # minimum x (m)
ST_DTE_MAX = 4  # maximum x (m)
ST_N_SAMPLES = 5  # number of recorded steps
ST_N_SEPARATED = 6  # recorded steps with |delta| <= b (teeth apart, no contact force)
ST_N_BACK = 7  # recorded steps with delta < -b (back-flank contact)
ST_LYAP_LOG_SUM = 8  # sum of ln(d / d0) over the renormalisations
ST_LYAP_TIME = 9  # time over which the Lyapunov sum was accumulated (s)
ST_FINAL_PHASE = 10  # mesh phase at the end (mesh cycles), or at the failure
ST_FINAL_TIME = 11  # time at the end (s), or at the failure
ST_N_TOTAL_STEPS = 12  # RK4 steps taken
# the flanks' elastic approach f(delta) = delta -/+ b (drive/coast, 0 apart: the mesh deflection without
# the backlash datum) and the normal mesh force F_n at the end of every recorded step
ST_CONTACT_DEFLECTION_SUM = 13  # sum of f(delta) (m)
ST_CONTACT_DEFLECTION_SQSUM = 14  # sum of f(delta)^2 (m^2)
ST_CONTACT_DEFLECTION_MIN = 15  # minimum f(delta) (m)
ST_CONTACT_DEFLECTION_MAX = 16  # maximum f(delta) (m)
ST_MESH_FORCE_SUM = 17  # sum of F_n (N)
ST_MESH_FORCE_MIN = 18  # minimum F_n (N)
ST_MESH_FORCE_MAX = 19  # maximum F_n (N)
ST_STATIC_FORCE_SUM = 20  # sum of the static mesh force T / (r_bp cos beta_b) (N) at the same steps
N_STAT = 21

# --- settling rule of a stretch (Settling.vector(), read by kernels/period.section_settled) ----------------
SE_MAX_CHUNKS = 0  # settling chunks of n_record periods allowed after the stretch (0: none)
SE_MAX_N = 1  # largest period tried: min(max_period, n_record // min_repeats)
SE_PTP_FLOOR = 2  # DTE peak-to-peak (m) at or below which nothing moves: settled
SE_RETURN_TOL_SHARE = 3  # absolute return tolerance as a share of the DTE peak-to-peak
SE_REL_TOL = 4  # return tolerance relative to the section's range
SE_NOISE_REL_TOL = 5  # return tolerance relative to the section's largest magnitude
SE_SPREAD_SHARE = 6  # settled: 2 std of every sub-sequence below this share of the DTE peak-to-peak
N_SETTLE = 7

# --- period values: the speed and torque constants of one mesh period ------------------------------------
PERIOD_SPEED_CONSTANT = 0  # 1.0: the speed is constant over the period (the values below hold), 0.0: ramp
PERIOD_F_MESH = 1  # mesh frequency (Hz) at constant speed
PERIOD_DT_DPHASE = 2  # dt/dphase = 1 / f_mesh (s per mesh cycle) at constant speed
PERIOD_Q_P = 3  # dt/dphase / m_p (s per cycle per kg)
PERIOD_Q_G = 4  # dt/dphase / m_g
PERIOD_Q_E = 5  # dt/dphase / m_e
PERIOD_TORQUE_CONSTANT = 6  # 1.0: the torque is constant over the period and the stiffness grid holds it
PERIOD_FORCE_X = 7  # T / r_bp (N) at constant torque
PERIOD_INV_M_P = 8  # 1 / m_p (1/kg), for the ramp path
PERIOD_INV_M_G = 9  # 1 / m_g
PERIOD_INV_M_E = 10  # 1 / m_e
N_PERIOD_VALUES = 11

# --- stage block: the inputs of the right-hand side at one stage phase -------------------------------------
STAGE_STE = 0  # static transmission error e (m)
STAGE_STE_RATE = 1  # de/dt (m/s)
STAGE_K_DRIVE = 2  # drive-flank TVMS (N/m)
STAGE_K_COAST = 3  # coast-flank TVMS (N/m)
STAGE_DT_DPHASE = 4  # dt/dphase (s per mesh cycle)
STAGE_Q_P = 5  # dt/dphase / m_p
STAGE_Q_G = 6  # dt/dphase / m_g
STAGE_Q_E = 7  # dt/dphase / m_e
STAGE_FORCE_X = 8  # T / r_bp (N)
STAGE_HALF_BACKLASH = 9  # half backlash b at the stage phase (m): constant, or from the excitation table
STAGE_HALF_BACKLASH_RATE = 10  # db/dt (m/s)
N_STAGE_VALUES = 11
#: stage blocks of an event split: step start, middle of sub-step a, the event, middle of sub-step b, step end
N_SPLIT_BLOCKS = 5

# --- contact zones of the mesh deflection delta, and the zone lock of the force law -----------------------
# (b is the stage's half backlash: a constant with the sinusoidal STE, phase-dependent when teeth drive)
ZONE_DRIVE = 1  # delta > b: drive-flank contact
ZONE_APART = 0  # |delta| <= b: teeth apart (only the gap share of the mesh damping acts)
ZONE_BACK = -1  # delta < -b: back-flank (coast) contact
ZONE_AUTO = 2  # zone lock meaning: the force law follows delta (no lock)

# --- status codes returned by the kernels ---------------------------------------------------------------
STATUS_OK = 0
STATUS_NONFINITE = 1  # a state entry became NaN or infinite
STATUS_DIVERGED = 2  # |x| exceeded the divergence bound
STATUS_BAD_SPEED = 3  # the pinion speed reached <= 0 inside the stretch
STATUS_NOT_RUN = -1  # batch point not integrated (a previous failure or not reached)

STATUS_TEXT = {
    STATUS_OK: "ok",
    STATUS_NONFINITE: "non-finite state",
    STATUS_DIVERGED: "divergent state",
    STATUS_BAD_SPEED: "pinion speed <= 0",
    STATUS_NOT_RUN: "not run",
}
