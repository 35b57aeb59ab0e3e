"""Choosing the plant behind the simulated boards by name."""

from __future__ import annotations

from firmware_sim.wheel_plant import WheelPlant
from slipctl.plant import Plant

PLANT_KINDS = ("wheel", "vehicle")


def make_plant(kind: str = "wheel") -> Plant:
    """``wheel``: the boards' own motor-and-wheel model; ``vehicle``: the pymunk simulator."""
    if kind == "wheel":
        return WheelPlant()
    if kind == "vehicle":
        try:
            from slipctl.sim.plant import VehiclePlant
        except ImportError as exc:
            raise ValueError(
                f"plant 'vehicle' needs slipctl.sim.plant.VehiclePlant, not available: {exc}"
            ) from exc
        return VehiclePlant()
    raise ValueError(f"unknown plant {kind!r}: choose one of {', '.join(PLANT_KINDS)}")
