"""Static figures: the paper's Fig. 10 per wheel, the robustness heatmap, the step limit."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from slipctl.sim.closed_loop import Record  # noqa: E402
from slipctl.sim.experiments import grid_of  # noqa: E402
from slipctl.sim.metrics import AXLE_NAMES, CONTACT_MIN_N, RIM_SPEED_MIN_M_S  # noqa: E402

COLORS = ("tab:red", "tab:green", "tab:blue")


def _slip_ratio(rec: Record) -> np.ndarray:
    rim = rec.vehicle.wheel_radius_m * rec.omega_abs_rad_s
    ok = (rec.normal_n > CONTACT_MIN_N) & (np.abs(rim) > RIM_SPEED_MIN_M_S)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip((rim - rec.hub_speed_m_s) / rim, -1.0, 1.0)
    return np.where(ok, s, np.nan)


def _smooth(x: np.ndarray, ticks: int = 50) -> np.ndarray:
    """Moving mean over ``ticks`` control periods, for readability (NaN-aware)."""
    ok = np.isfinite(x)
    kernel = np.ones(ticks)
    num = np.convolve(np.where(ok, x, 0.0), kernel, "same")
    den = np.convolve(ok.astype(float), kernel, "same")
    with np.errstate(invalid="ignore"):
        return np.where(den > ticks / 2, num / den, np.nan)


def fig10(standard: Record, proposed: Record, path: Path, title: str, dpi: int = 90) -> None:
    """Slip ratio, output traction and drive traction per wheel, standard vs proposed."""
    fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex="col", sharey="row")
    r = standard.vehicle.wheel_radius_m
    for col, rec in enumerate((standard, proposed)):
        slip = _slip_ratio(rec)
        for i, name in enumerate(AXLE_NAMES):
            t = rec.time_s
            axes[0, col].plot(t, 100 * _smooth(slip[:, i]), color=COLORS[i], lw=1, label=name)
            axes[1, col].plot(
                t, _smooth(rec.tau_axle_nm[:, i] / r), color=COLORS[i], lw=1, label=name
            )
            axes[2, col].plot(t, _smooth(rec.tangential_n[:, i]), color=COLORS[i], lw=1, label=name)
        axes[0, col].set_title(f"{rec.controller}")
        axes[2, col].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("slip ratio [%]")
    axes[1, 0].set_ylabel("output traction τ/r [N]")
    axes[2, 0].set_ylabel("drive traction F_t [N]")
    axes[0, 0].legend(loc="upper left", fontsize=8)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title} (50 ms moving mean)")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def robustness_heatmap(
    rows: list[dict[str, Any]], controllers: tuple[str, ...], path: Path
) -> None:
    """Climb success and mean slip over friction × step height."""
    fig, axes = plt.subplots(2, len(controllers), figsize=(4.5 * len(controllers), 7))
    axes = np.atleast_2d(axes)
    for col, ctl in enumerate(controllers):
        mus, heights, success = grid_of(rows, ctl, "success")
        _, _, slip = grid_of(rows, ctl, "slip_ratio_avg")
        for row, (data, label, cmap, vmax) in enumerate(
            ((success, "climbed", "RdYlGn", 1.0), (100 * slip, "mean slip ratio [%]", "magma", 100))
        ):
            ax = axes[row, col]
            im = ax.imshow(
                data,
                origin="lower",
                aspect="auto",
                cmap=cmap,
                vmin=0.0,
                vmax=vmax,
                interpolation="nearest",
            )
            # Categorical axes: the μ grid is not evenly spaced.
            ax.set_xticks(range(len(heights))[::2], [f"{1000 * h:.0f}" for h in heights[::2]])
            ax.set_yticks(range(len(mus)), [f"{m:.1f}" for m in mus])
            ax.set_title(f"{ctl}: {label}")
            ax.set_xlabel("step height [mm]")
            ax.set_ylabel("static friction μ_s")
            fig.colorbar(im, ax=ax)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def step_limit_plot(
    simulated: dict[str, list[tuple[float, float]]],
    quasi_static: list[tuple[float, float]],
    path: Path,
    dpi: int = 80,
) -> None:
    """Highest vertical step climbed against friction, beside the quasi-static bound."""
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for ctl, pts in simulated.items():
        mus, hs = zip(*sorted(pts), strict=True)
        ax.plot(mus, 1000 * np.array(hs), marker="o", label=f"simulated, {ctl}")
    mus, hs = zip(*sorted(quasi_static), strict=True)
    hs_mm = 1000 * np.array(hs)
    finite = np.isfinite(hs_mm)
    ax.plot(np.array(mus)[finite], hs_mm[finite], "k--", label="quasi-static friction bound")
    for mu in np.array(mus)[~finite]:
        # Unbounded by friction: the wheel can climb the step face.
        ax.annotate("", (mu, 95), (mu, 70), arrowprops={"arrowstyle": "->", "color": "k"})
    if (~finite).any():
        ax.text(float(np.array(mus)[~finite][0]), 97, "no friction bound", fontsize=7)
    ax.axhline(66, color="gray", lw=0.8, ls=":")
    ax.text(mus[0], 68, "wheel radius", fontsize=7, color="gray")
    ax.set_ylim(0.0, 110.0)
    ax.set_xlabel("static friction μ_s (μ_d = 0.75 μ_s)")
    ax.set_ylabel("highest step climbed [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
