"""What the per-step motion indicators read when the teeth carry errors (docs/environment.md, "Tooth errors").

Run ``python -m benchmarks.tooth_error_indicators [--steps 150] [--seed 1]``. ``ECVTGear-v0`` at its defaults
(the teeth-driven mesh of ``ev_micro_geometry``) under seeded random actions, for the perfect pair, 5 um
of pinion run-out, and 2 um rms random single pitch deviations on the pinion (seed 0, both flanks). For the
integrated windows it prints the share read as 1T and as unresolved, the settled window's mean length in mesh
periods and the mean Poincare spread, as the env reads them (the section relative to each tooth pair's loaded
static TE, ``StretchJob.section_dte``) and, for the same windows' last records, as the raw section reads
(``indicators.motion_code`` and ``poincare_spread`` on ``GearWindow.poincare_dte_m``).
"""

from __future__ import annotations

import argparse
import dataclasses

import gymnasium
import numpy as np

import ecvt_gym  # noqa: F401  (registers ECVTGear-v0)
from ecvt_gym import gear as g
from ecvt_gym.envs import indicators


def variants(n_teeth: int) -> dict[str, object]:
    """The micro-geometries compared: the default, with run-out, with random pitch deviations."""
    base = g.ev_micro_geometry()
    runout = dataclasses.replace(base, pinion=dataclasses.replace(base.pinion, runout_eccentricity_um=5.0))
    deviations = np.random.default_rng(0).normal(0.0, 2.0, n_teeth)
    pitch = tuple((deviations - deviations.mean()).tolist())
    drive = dataclasses.replace(base.pinion.drive, single_pitch_deviations_um=pitch)
    coast = dataclasses.replace(base.pinion.coast, single_pitch_deviations_um=pitch)
    pitched = dataclasses.replace(base, pinion=dataclasses.replace(base.pinion, drive=drive, coast=coast))
    return {"perfect": base, "run-out 5 um": runout, "pitch 2 um rms": pitched}


def read(micro: object, steps: int, seed: int) -> dict[str, float]:
    """The indicator shares over the integrated windows of ``steps`` seeded random steps."""
    # rgb_array keeps each window on env.last_window (the dashboard's record), never drawn here
    env = gymnasium.make("ECVTGear-v0", micro_geometry=micro, render_mode="rgb_array")
    env.reset(seed=seed)
    env.action_space.seed(seed)
    codes, raw_codes, periods, spreads, raw_spreads = [], [], [], [], []
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        if info["gear_integrated"]:
            window = env.unwrapped.last_window[1]
            codes.append(window.motion_code)
            periods.append(window.n_periods)
            spreads.append(window.poincare_spread)
            raw_codes.append(indicators.motion_code(window.poincare_dte_m, window.dte_ptp_m, 3, None))
            raw_spreads.append(indicators.poincare_spread(window.poincare_dte_m, window.dte_ptp_m))
        if terminated or truncated:
            env.reset()
    env.close()
    c, rc = np.array(codes), np.array(raw_codes)
    return {
        "windows": float(c.size),
        "1T": float(np.mean(c == 1)),
        "unresolved": float(np.mean(c == 0)),
        "periods": float(np.mean(periods)),
        "spread": float(np.mean(spreads)),
        "raw 1T": float(np.mean(rc == 1)),
        "raw unresolved": float(np.mean(rc == 0)),
        "raw spread": float(np.mean(raw_spreads)),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps must be >= 1, got {args.steps}")
    n_teeth = g.HelicalGearPair().teeth_pinion
    header = ("teeth", "windows", "1T", "unresolved", "periods per window", "Poincare spread", "raw: 1T",
              "unresolved", "spread")  # fmt: skip
    print("| " + " | ".join(header) + " |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, micro in variants(n_teeth).items():
        r = read(micro, args.steps, args.seed)
        print(
            f"| {label} | {r['windows']:.0f} | {r['1T']:.0%} | {r['unresolved']:.0%} | {r['periods']:.1f} | "
            f"{r['spread']:.3f} | {r['raw 1T']:.0%} | {r['raw unresolved']:.0%} | {r['raw spread']:.3f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
