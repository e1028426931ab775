"""Gear pair: geometry, ISO 6336 check, contact lines, slice stiffness, the torque-dependent TVMS, flank
micro-geometry and errors, and the loaded tooth contact (LTE and mesh stiffness tables, Harris map)."""

from ecvt_gym.gear import micro_geometry
from ecvt_gym.gear.contact_lines import contact_line_lengths
from ecvt_gym.gear.geometry import GearGeometry, HelicalGearPair
from ecvt_gym.gear.harris_map import HarrisMap, harris_map, save_harris_map_figure
from ecvt_gym.gear.iso6336 import IsoStiffness, iso6336_stiffness
from ecvt_gym.gear.loaded_contact import LoadedContact, LoadedContactState, LoadedContactTables
from ecvt_gym.gear.micro_geometry import *  # noqa: F403 (its public names are the package's)
from ecvt_gym.gear.tooth_stiffness import SliceStiffnessFit, fit_slice_stiffness, slice_stiffness_n_per_m2
from ecvt_gym.gear.tvms import MeshStiffness, PairState, TorqueRampTVMS

__all__ = [
    "HelicalGearPair",
    "GearGeometry",
    "IsoStiffness",
    "iso6336_stiffness",
    "contact_line_lengths",
    "SliceStiffnessFit",
    "fit_slice_stiffness",
    "slice_stiffness_n_per_m2",
    "MeshStiffness",
    "PairState",
    "TorqueRampTVMS",
    *micro_geometry.__all__,
    "LoadedContact",
    "LoadedContactState",
    "LoadedContactTables",
    "HarrisMap",
    "harris_map",
    "save_harris_map_figure",
]
