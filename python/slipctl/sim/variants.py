"""The controllers compared on the simulated plant, and the one set of PID gains they share.

Every variant is the Rust core (``slipctl.Controller``) with a different
``kinematics_mode`` / ``slip_mode`` / ``integrator_sees_c``; the simulator never
computes a control law itself. The gains were chosen once, for the standard
controller on flat ground (``slipctl.sim.tuning``, criterion there), and are
used unchanged by every variant on every obstacle.
"""

from __future__ import annotations

from typing import Any

from slipctl.sim.params import VehicleParams, WorldParams



def _core_gains() -> dict[str, float]:
    import slipctl

    defaults = slipctl.ControllerConfig()
    return {k: float(getattr(defaults, k)) for k in ("kp", "ki", "kd")}


# Chosen by `slipctl sim --tune` (slipctl.sim.tuning): the fastest 2 % settling
# of a 0.25 m/s speed step on flat ground with at most 5 % overshoot (kp 4,
# ki 20: 1.6 % overshoot, 84 ms settling), and stored as the core's defaults
# (`ControllerConfig::paper()`), the one source of them.
STANDARD_GAINS: dict[str, float] = _core_gains()

# name → (kinematics_mode, slip_mode, integrator_sees_c, what it is)
VARIANTS: dict[str, tuple[str, str, bool, str]] = {
    "standard": ("fixed", "standard", False, "PID on fixed kinematics (the paper's baseline)"),
    "jacobian": ("body", "standard", False, "eq. (1)-(2) body Jacobian only"),
    "slip": ("fixed", "proposed", False, "slip estimation (3)-(7) only"),
    "proposed": ("body", "proposed", False, "Jacobian + slip estimation (the paper's scheme)"),
    "proposed_isc": (
        "body",
        "proposed",
        True,
        "proposed, integrator told about c (integrator_sees_c)",
    ),
}

# The Table II comparison and the sweeps use these.
COMPARED = ("standard", "jacobian", "slip", "proposed", "proposed_isc")


def controller_kwargs(
    name: str,
    vehicle: VehicleParams | None = None,
    world: WorldParams | None = None,
    gains: dict[str, float] | None = None,
) -> dict[str, Any]:
    """``ControllerConfig`` keyword arguments for a variant on this vehicle."""
    vehicle = vehicle or VehicleParams()
    world = world or WorldParams()
    kinematics, slip, integrator_sees_c, _ = VARIANTS[name]
    kwargs: dict[str, Any] = {
        "period_s": world.control_period_s,
        "wheel_radius_m": vehicle.wheel_radius_m,
        "gear_ratio": vehicle.motor.gear_ratio,
        "tau_limit_nm": vehicle.motor.stall_torque_nm,
        "kinematics_mode": kinematics,
        "slip_mode": slip,
        "integrator_sees_c": integrator_sees_c,
    }
    kwargs.update(gains if gains is not None else STANDARD_GAINS)
    return kwargs


def make_controller(
    name: str,
    vehicle: VehicleParams | None = None,
    world: WorldParams | None = None,
    gains: dict[str, float] | None = None,
) -> Any:
    """A fresh ``slipctl.Controller`` for a variant."""
    import slipctl

    cfg = slipctl.ControllerConfig(**controller_kwargs(name, vehicle, world, gains))
    return slipctl.Controller(cfg)
