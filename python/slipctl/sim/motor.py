"""The DC motor's speed–torque limit at the wheel shaft.

A voltage-driven DC motor gives τ = τ_stall·(u − ω/ω₀) for a duty u ∈ [−1, 1]:
its torque range at speed ω is [−τ_stall·(1 + ω/ω₀), τ_stall·(1 − ω/ω₀)]. It
delivers full stall torque at rest, nothing forwards at the no-load speed, and
more than stall torque when braking against its own motion (plugging). The
driver's current limit (taken at the stall current) caps that at ±τ_stall.
"""

from __future__ import annotations

from slipctl.sim.params import MotorParams


def limited_torque_nm(tau_cmd_nm: float, omega_rad_s: float, motor: MotorParams) -> float:
    """The torque a motor turning at ``omega_rad_s`` actually gives for a command."""
    stall = motor.stall_torque_nm
    back_emf = omega_rad_s / motor.no_load_speed_rad_s
    high = min(stall * (1.0 - back_emf), stall)
    low = max(-stall * (1.0 + back_emf), -stall)
    return min(max(tau_cmd_nm, low), high)
