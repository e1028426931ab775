"""Helpers several test modules share (``tests/`` is on ``sys.path``; it is not a package)."""

from __future__ import annotations

from typing import Any


def integrate_from_static(model: Any, speed_rpm: Any, torque_nm: float, **kwargs: Any) -> Any:
    """``model.integrate`` started from the static state at ``torque_nm`` (the start most tests take).

    :param model: a :class:`ecvt_gym.dynamics.GearDynamics`.
    :param speed_rpm: pinion speed (rpm), a scalar or breakpoints.
    :param torque_nm: constant pinion torque (N m).
    :param kwargs: the other keywords of ``integrate`` (``n_periods``, ``n_transient``, ...).
    """
    return model.integrate(model.static_state(torque_nm), speed_rpm=speed_rpm, torque_nm=torque_nm, **kwargs)


#: the columns of a gear-pair row (:func:`pair_kwargs`): teeth, normal module and pressure angle, helix
#: angle and face width
PAIR_FIELDS = (
    "teeth_pinion",
    "teeth_gear",
    "normal_module_mm",
    "normal_pressure_angle_deg",
    "helix_angle_deg",
    "face_width_mm",
)


def pair_kwargs(*values: float, **more: float) -> dict[str, float]:
    """``HelicalGearPair`` keywords from one row in the order of :data:`PAIR_FIELDS` (more by keyword)."""
    return dict(zip(PAIR_FIELDS, values, strict=True), **more)


#: the split of every tiny training run of the tests: two European cycles, a heavier variant, NEDC monitor
TINY_SPLIT = {
    "env_variants": [{}, {"vehicle": {"mass_kg": 2500.0}}],
    "train_cycles": ["wltc3b", "nedc"],
    "eval_cycle": "nedc",
}


def write_zoo_config(path: Any, block: dict[str, Any]) -> Any:
    """``block`` (with :data:`TINY_SPLIT`) as a zoo-layout YAML file for ECVTGear-v0 at ``path``."""
    import yaml

    path.write_text(yaml.safe_dump({"ECVTGear-v0": {**TINY_SPLIT, **block}}), encoding="utf-8")
    return path


def train_tiny(root: Any, config: Any, seed: int, export_name: str) -> dict[str, Any]:
    """One tiny training run of ``config`` under ``root``: its paths (root, config, run_dir, model)."""
    from ecvt_gym_agents import train

    model = root / "models" / export_name
    run_dir = train.train(
        config, seed=seed, log_dir=root / "runs", export=model, progress_bar=False, command="test"
    )
    return {"root": root, "config": config, "run_dir": run_dir, "model": model}
