"""Obstacles on a flat floor: ramps and vertical steps, as convex polygons.

The floor is the line y = 0. An obstacle starts at ``start_x_m`` and ends in a
plateau at its height that is long enough for the whole vehicle to drive onto.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# Plateau after the rise: the vehicle is 0.73 m long, leave room to settle.
PLATEAU_LENGTH_M = 1.5
# Floor extent either side of the course.
FLOOR_HALF_LENGTH_M = 20.0


@dataclass(frozen=True)
class Obstacle:
    """A rise of ``height_m`` over ``run_m`` (run 0: a vertical step)."""

    height_m: float
    run_m: float
    start_x_m: float = 0.5

    @classmethod
    def ramp(cls, height_m: float, run_m: float, start_x_m: float = 0.5) -> Obstacle:
        return cls(height_m, run_m, start_x_m)

    @classmethod
    def ramp_angle(cls, height_m: float, angle_deg: float, start_x_m: float = 0.5) -> Obstacle:
        return cls(height_m, height_m / math.tan(math.radians(angle_deg)), start_x_m)

    @classmethod
    def step(cls, height_m: float, start_x_m: float = 0.5) -> Obstacle:
        return cls(height_m, 0.0, start_x_m)

    @property
    def top_start_x_m(self) -> float:
        """Where the plateau begins."""
        return self.start_x_m + self.run_m

    @property
    def end_x_m(self) -> float:
        return self.top_start_x_m + PLATEAU_LENGTH_M

    @property
    def angle_rad(self) -> float:
        return math.pi / 2 if self.run_m == 0.0 else math.atan2(self.height_m, self.run_m)

    def describe(self) -> str:
        if self.height_m <= 0.0:
            return "flat floor"
        if self.run_m == 0.0:
            return f"{self.height_m * 1000:.0f} mm vertical step"
        return (
            f"{self.height_m * 1000:.0f} mm ramp over {self.run_m * 1000:.0f} mm "
            f"({math.degrees(self.angle_rad):.1f}°)"
        )

    def polygon(self) -> list[tuple[float, float]]:
        """The obstacle as one convex polygon (counter-clockwise), or [] if flat."""
        if self.height_m <= 0.0:
            return []
        x0, x1, x2, h = self.start_x_m, self.top_start_x_m, self.end_x_m, self.height_m
        if self.run_m == 0.0:
            return [(x0, 0.0), (x2, 0.0), (x2, h), (x0, h)]
        return [(x0, 0.0), (x2, 0.0), (x2, h), (x1, h)]

    def height_at(self, x_m: float) -> float:
        """Surface height under x (the floor beyond the plateau is the floor)."""
        if self.height_m <= 0.0 or x_m < self.start_x_m or x_m > self.end_x_m:
            return 0.0
        if x_m >= self.top_start_x_m:
            return self.height_m
        return self.height_m * (x_m - self.start_x_m) / self.run_m


FLAT = Obstacle(0.0, 0.0)
