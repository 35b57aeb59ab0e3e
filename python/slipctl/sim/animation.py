"""An animated GIF of climbs, one panel per controller, drawn from the telemetry."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from slipctl.sim.closed_loop import Record  # noqa: E402

FPS = 10


def climb_gif(records: list[Record], path: Path, fps: int = FPS, max_frames: int = 120) -> None:
    """Side view of each record, time-synchronised; wheel spokes show rotation and slip."""
    r = records[0].vehicle.wheel_radius_m
    ob = records[0].obstacle
    duration = max(rec.time_s[-1] for rec in records)
    frames = min(max_frames, int(duration * fps) + 1)
    step_s = duration / max(frames - 1, 1)
    fig, axes = plt.subplots(len(records), 1, figsize=(7, 2.2 * len(records)), squeeze=False)
    artists = []
    for ax, rec in zip(axes[:, 0], records, strict=True):
        x_lo = float(rec.hub_xy_m[:, 2, 0].min()) - 0.15
        x_hi = float(rec.hub_xy_m[:, 0, 0].max()) + 0.15
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(-0.02, max(0.3, ob.height_m + 0.25))
        ax.set_aspect("equal")
        ax.axhline(0.0, color="k", lw=1)
        poly = ob.polygon()
        if poly:
            ax.add_patch(Polygon(poly, closed=True, color="0.7"))
        wheels = [ax.add_patch(Circle((0, 0), r, fill=False, lw=1.5)) for _ in range(3)]
        spokes = [ax.plot([], [], color="k", lw=1)[0] for _ in range(3)]
        links = ax.plot([], [], color="tab:blue", lw=3)[0]
        label = ax.text(0.01, 0.92, "", transform=ax.transAxes, fontsize=8, va="top")
        ax.set_yticks([])
        artists.append((rec, wheels, spokes, links, label))
    # Integrate wheel spin for the spokes (world-frame angle, pymunk sign).
    spins = []
    for rec in records:
        dt = rec.world.control_period_s
        spins.append(-(rec.omega_abs_rad_s.cumsum(axis=0) * dt))

    def draw(frame: int) -> list[object]:
        t = frame * step_s
        changed: list[object] = []
        for (rec, wheels, spokes, links, label), spin in zip(artists, spins, strict=True):
            k = min(int(t / rec.world.control_period_s), rec.ticks - 1)
            hubs = rec.hub_xy_m[k]
            for i in range(3):
                wheels[i].center = (hubs[i, 0], hubs[i, 1])
                a = spin[k, i]
                spokes[i].set_data(
                    [hubs[i, 0], hubs[i, 0] + r * math.cos(a)],
                    [hubs[i, 1], hubs[i, 1] + r * math.sin(a)],
                )
            links.set_data(
                [hubs[2, 0], hubs[1, 0], hubs[0, 0]], [hubs[2, 1], hubs[1, 1], hubs[0, 1]]
            )
            state = "climbed" if rec.success and t >= rec.success_time_s else ""
            if rec.stalled and k == rec.ticks - 1:
                state = "stalled"
            label.set_text(
                f"{rec.controller}  t = {rec.time_s[k]:.1f} s  c = {rec.c[k]:.2f}  {state}"
            )
            changed += [*wheels, *spokes, links, label]
        return changed

    fig.suptitle(ob.describe(), fontsize=9)
    fig.tight_layout()
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=70)
    plt.close(fig)
