# Type stubs of the native module slipctl._slipctl. tests/test_stubs.py checks
# that every public name here exists in the module and the other way round.
from os import PathLike

import numpy as np
import numpy.typing as npt

__version__: str
NUM_WHEELS: int

STATUS_NONFINITE_INPUT: int
STATUS_KINEMATICS_SATURATED: int
STATUS_TOO_FEW_ACTIVE: int
STATUS_TORQUE_LIMITED: int
STATUS_SLIP_DETECTED: int
STATUS_NONPOSITIVE_MEAN: int
STATUS_TORQUE_SCALED: int

class ConfigError(ValueError):
    """A configuration value that cannot be used; the message names the field."""

class ControllerConfig:
    """The controller's configuration; defaults are the paper's vehicle.

    Frozen: ``replace(**fields)`` returns a validated copy. Values are stored as
    f32, as the MCU would hold them.
    """

    period_s: float  # control period [s]
    wheel_radius_m: float  # r [m], Table I
    gear_ratio: float  # motor turns per wheel turn (the paper's 1/k)
    r1_m: float  # yaw arm of the lateral wheels [m]
    r2_m: float  # yaw arm of the front and rear pairs [m]
    kp: float  # [N·m/(rad/s)]
    ki: float  # [N·m/rad]
    kd: float  # [N·m·s/rad]
    d_filter_s: float  # derivative filter time constant [s]
    tau_limit_nm: float  # |τ| limit at the wheel [N·m]
    tracking_time_s: float  # back-calculation time constant when integrator_sees_c [s]
    active_min_rad_s: float  # a wheel is compared when |ω_ref| ≥ this [rad/s]
    c_floor: float  # lower bound of every c_i
    cos_floor: float  # floor of the Jacobian's denominators
    integrator_sees_c: bool
    slip_mode: str  # "proposed" | "standard"
    kinematics_mode: str  # "body" | "fixed"
    def __init__(self, **fields: float | bool | str) -> None: ...
    @staticmethod
    def from_dict(fields: dict[str, float | bool | str]) -> ControllerConfig: ...
    @staticmethod
    def from_toml(path: str | PathLike[str]) -> ControllerConfig: ...
    @staticmethod
    def keys() -> list[str]: ...
    def replace(self, **fields: float | bool | str) -> ControllerConfig: ...
    def to_dict(self) -> dict[str, float | bool | str]: ...

class StepResult:
    """One step's outputs; arrays have shape (7,), wheel order 1..7."""

    @property
    def omega_ref_rad_s(self) -> npt.NDArray[np.float64]: ...
    @property
    def p_nm(self) -> npt.NDArray[np.float64]: ...
    @property
    def i_nm(self) -> npt.NDArray[np.float64]: ...
    @property
    def d_nm(self) -> npt.NDArray[np.float64]: ...
    @property
    def tau_nm(self) -> npt.NDArray[np.float64]: ...
    @property
    def tau_out_nm(self) -> npt.NDArray[np.float64]: ...
    @property
    def c_i(self) -> npt.NDArray[np.float64]: ...
    @property
    def slipping(self) -> npt.NDArray[np.bool_]: ...
    @property
    def active(self) -> npt.NDArray[np.bool_]: ...
    @property
    def c(self) -> float: ...
    @property
    def status(self) -> int: ...
    @property
    def status_names(self) -> list[str]: ...

class Controller:
    """The plural-wheel traction controller of the paper's seven-wheel vehicle."""

    def __init__(self, config: ControllerConfig | None = None) -> None: ...
    def step(
        self,
        omega_rad_s: npt.ArrayLike,
        vx_m_s: float,
        vy_m_s: float = 0.0,
        yaw_rate_rad_s: float = 0.0,
        theta_a_rad: float = 0.0,
        theta_b_rad: float = 0.0,
        alpha_rad: float = 0.0,
    ) -> StepResult: ...
    def reset(self) -> None: ...
    @property
    def config(self) -> ControllerConfig: ...

def jacobian(
    theta_a: float, theta_b: float, alpha: float, *, r1: float, r2: float
) -> npt.NDArray[np.float64]: ...
def slip_coefficients(
    omega_ref: npt.ArrayLike,
    omega: npt.ArrayLike,
    tau: npt.ArrayLike,
    *,
    active_min: float = 1e-3,
    c_floor: float = 0.0,
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64], float]: ...

# --- protocol (slipctl-proto) ---
