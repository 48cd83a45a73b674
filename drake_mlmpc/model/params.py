"""Parameters of the vehicle, the disturbances and the controllers.

Every parameter set is a frozen dataclass whose docstring states the unit of
each field. Values are validated in ``__post_init__`` so that a bad value is
reported at construction time, naming the offending field and value.

Defaults describe a ~1 kg quadrotor with 10-inch propellers (rotor radius
0.12 m), the class of vehicle the paper's simulations use.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Optional, Tuple

import numpy as np

Vector3 = Tuple[float, float, float]


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


# -- the checks every parameter class (and the references) validates its fields with ----------

def check_finite(name: str, value) -> np.ndarray:
    """``value`` as a float array; raises naming ``name`` unless every entry is finite."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def check_positive(name: str, value: float) -> None:
    """Raises naming ``name`` unless ``value`` is finite and > 0."""
    check_finite(name, value)
    if not value > 0:
        raise ValueError(f"{name} must be positive, got {value!r}")


def check_nonnegative(name: str, value: float) -> None:
    """Raises naming ``name`` unless ``value`` is finite and >= 0."""
    check_finite(name, value)
    if not value >= 0:
        raise ValueError(f"{name} must be non-negative, got {value!r}")


def check_integer(name: str, value, minimum: int) -> None:
    """``value`` must be an integer >= ``minimum`` (0: non-negative, 1: positive)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        kind = "positive" if minimum == 1 else "non-negative"
        raise ValueError(f"{name} must be a {kind} integer, got {value!r}")


def as_tuple(name: str, value, size: int) -> tuple:
    """``value`` as a tuple of ``size`` finite floats (any shape with that many entries)."""
    arr = check_finite(name, value).reshape(-1)
    if arr.size != size:
        raise ValueError(f"{name} must have {size} entries, got {value!r}")
    return tuple(float(v) for v in arr)


def check_vector(name: str, value, size: int) -> np.ndarray:
    """Returns ``value`` as a float vector of ``size``; raises naming it otherwise."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(
            f"{name} must be a vector of size {size}, got shape {arr.shape}: {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


@dataclass(frozen=True)
class QuadrotorParams:
    """Rigid-body and actuator parameters of the quadrotor.

    Fields:
        mass: vehicle mass [kg].
        inertia: body inertia about the centre of mass [kg m^2]; three diagonal
            entries or a 3x3 symmetric positive-definite matrix (stored 3x3).
        gravity: gravitational acceleration [m/s^2].
        arm_length: distance from the centre to each rotor hub [m].
        rotor_radius: propeller radius r used by the ground-effect model [m].
        min_thrust: smallest collective thrust the rotors can produce [N].
        max_thrust: largest collective thrust [N].
        max_torque: largest body torque magnitude about x, y, z [N m].
        collision_radius: radius of the sphere about the centre of mass that holds the
            whole body, arms and rotors [m]; None: arm_length + rotor_radius (0.29 m by
            default). The planner keeps this body clear of obstacles and every clearance
            is measured for it (:attr:`body_radius`); 0 treats the vehicle as a point.
    """

    mass: float = 1.0
    inertia: tuple = (0.0082, 0.0082, 0.0149)
    gravity: float = 9.81
    arm_length: float = 0.17
    rotor_radius: float = 0.12
    min_thrust: float = 0.5
    max_thrust: float = 25.0
    max_torque: Vector3 = (1.0, 1.0, 0.2)
    collision_radius: Optional[float] = None

    def __post_init__(self):
        check_positive("mass", self.mass)
        if self.collision_radius is not None:
            check_nonnegative("collision_radius", self.collision_radius)
        check_positive("gravity", self.gravity)
        check_positive("arm_length", self.arm_length)
        check_positive("rotor_radius", self.rotor_radius)
        check_nonnegative("min_thrust", self.min_thrust)
        check_positive("max_thrust", self.max_thrust)
        if not self.max_thrust > self.min_thrust:
            raise ValueError(
                f"max_thrust ({self.max_thrust!r}) must exceed min_thrust ({self.min_thrust!r})")
        if not self.max_thrust > self.mass * self.gravity:
            raise ValueError(
                f"max_thrust ({self.max_thrust!r} N) cannot hold the vehicle's weight "
                f"({self.mass * self.gravity:.3f} N)")
        torque = as_tuple("max_torque", self.max_torque, 3)
        if min(torque) <= 0:
            raise ValueError(f"max_torque entries must be positive, got {self.max_torque!r}")
        object.__setattr__(self, "max_torque", torque)
        J = check_finite("inertia", self.inertia)
        if J.shape == (3,):
            J = np.diag(J)
        if J.shape != (3, 3):
            raise ValueError(f"inertia must be 3 diagonal entries or a 3x3 matrix, got {self.inertia!r}")
        if not np.allclose(J, J.T, rtol=0, atol=1e-12 * max(1.0, np.abs(J).max())):
            raise ValueError(f"inertia must be symmetric, got {self.inertia!r}")
        eig = np.linalg.eigvalsh(J)
        if eig.min() <= 0:
            raise ValueError(
                f"inertia must be positive definite, got {self.inertia!r} "
                f"(eigenvalues {eig.tolist()})")
        object.__setattr__(self, "inertia", tuple(tuple(float(v) for v in row) for row in J))

    @property
    def body_radius(self) -> float:
        """The body's collision radius [m]: ``collision_radius``, or arm + rotor radius."""
        if self.collision_radius is not None:
            return float(self.collision_radius)
        return float(self.arm_length + self.rotor_radius)

    @functools.cached_property
    def inertia_matrix(self) -> np.ndarray:
        """The 3x3 inertia matrix J [kg m^2] (read-only, computed once)."""
        return _read_only(np.array(self.inertia))

    @functools.cached_property
    def inertia_inverse(self) -> np.ndarray:
        """J^-1 [1/(kg m^2)] (read-only, computed once)."""
        return _read_only(np.linalg.inv(self.inertia_matrix))

    @property
    def hover_thrust(self) -> float:
        """Collective thrust that balances gravity, m g [N]."""
        return self.mass * self.gravity


@dataclass(frozen=True)
class AeroParams:
    """Crosswind drag model coefficients.

    The drag force on the vehicle for the air-relative velocity v_a = v - w is
    ``-parasitic_drag * |v_a| v_a - rotor_drag * (I - b3 b3^T) v_a``
    (a quadratic parasitic term plus the rotor-drag term linear in the
    body-horizontal airspeed, as in RotorS and RotorPy).

    Fields:
        parasitic_drag: 0.5 rho C_D A of the airframe [kg/m]. Default 0.0083
            (C_D A ~ 0.0136 m^2 at rho = 1.225 kg/m^3): 1.2 N at 12 m/s.
        rotor_drag: rotor (induced) drag coefficient [kg/s]. Default 0.07:
            0.84 N at 12 m/s of body-horizontal airspeed.

    With the defaults a 12 m/s crosswind pushes the level 1 kg vehicle with
    about 2.0 N, the 1-3 N order reported for this vehicle class.
    """

    parasitic_drag: float = 0.0083
    rotor_drag: float = 0.07

    def __post_init__(self):
        check_nonnegative("parasitic_drag", self.parasitic_drag)
        check_nonnegative("rotor_drag", self.rotor_drag)


@dataclass(frozen=True)
class GroundEffectParams:
    """Cheeseman-Bennett ground-effect model.

    Fields:
        min_height: the rotor height above the surface is clipped from below at
            this value [m], because T_IGE/T_OGE = 1/(1-(r/4h)^2) diverges at
            h = r/4. Default 0.06 m (ratio 4/3 for r = 0.12 m).
        surface_radius: horizontal radius of the surface under the vehicle [m];
            ground effect acts only while the vehicle is above it. ``inf`` for
            the ground plane.
        enabled: turn the ground effect off entirely.
    """

    min_height: float = 0.06
    surface_radius: float = math.inf
    enabled: bool = True

    def __post_init__(self):
        check_positive("min_height", self.min_height)
        if not (self.surface_radius > 0):
            raise ValueError(f"surface_radius must be positive, got {self.surface_radius!r}")


WIND_KINDS = ("constant", "step", "gust", "sinusoid")


#: The declared range of wind speeds [m/s]: the aerodynamic model's coefficients are
#: meant for winds up to about a strong gale on a small vehicle (D_meta spans 0-14 m/s).
MAX_WIND_SPEED = 30.0


@dataclass(frozen=True)
class WindProfile:
    """Inertial wind velocity w(t) as data.

    ``w(t) = s(t) * direction / |direction|`` with the speed ``s(t)``:
        constant: ``speed``.
        step: ``speed_before`` before ``start_time``, ``speed`` after.
        gust: ``speed_before`` plus a (1 - cos) gust that rises to ``speed``
            and returns within ``duration`` starting at ``start_time``.
        sinusoid: ``speed + amplitude * sin(2 pi frequency t)``.

    Fields:
        kind: one of "constant", "step", "gust", "sinusoid".
        speed: main wind speed [m/s].
        direction: wind direction (normalised internally) [-].
        speed_before: speed before a step or outside a gust [m/s].
        start_time: time of a step or start of a gust [s].
        duration: gust duration [s].
        amplitude: sinusoid amplitude [m/s].
        frequency: sinusoid frequency [Hz].
    """

    kind: str = "constant"
    speed: float = 0.0
    direction: Vector3 = (0.0, 1.0, 0.0)
    speed_before: float = 0.0
    start_time: float = 0.0
    duration: float = 1.0
    amplitude: float = 0.0
    frequency: float = 0.1

    def __post_init__(self):
        if self.kind not in WIND_KINDS:
            raise ValueError(f"wind kind must be one of {WIND_KINDS}, got {self.kind!r}")
        for name in ("speed", "speed_before", "start_time", "amplitude"):
            check_finite(name, getattr(self, name))
        for name in ("speed", "speed_before"):
            value = getattr(self, name)
            if not 0.0 <= value <= MAX_WIND_SPEED:
                raise ValueError(f"wind {name} must lie in [0, {MAX_WIND_SPEED:g}] m/s, "
                                 f"got {value!r}")
        check_nonnegative("amplitude", self.amplitude)
        if self.kind == "sinusoid" and not (0.0 <= self.speed - self.amplitude and
                                            self.speed + self.amplitude <= MAX_WIND_SPEED):
            raise ValueError(f"wind speed +- amplitude must stay in [0, {MAX_WIND_SPEED:g}] m/s, "
                             f"got speed={self.speed!r}, amplitude={self.amplitude!r}")
        check_positive("duration", self.duration)
        check_nonnegative("frequency", self.frequency)
        d = as_tuple("direction", self.direction, 3)
        if np.linalg.norm(d) == 0:
            raise ValueError(f"wind direction must be non-zero, got {self.direction!r}")
        object.__setattr__(self, "direction", d)

    @functools.cached_property
    def unit_direction(self) -> np.ndarray:
        """direction / |direction| (read-only, computed once)."""
        d = np.array(self.direction)
        return _read_only(d / math.sqrt(float(d @ d)))

    @staticmethod
    def calm() -> "WindProfile":
        return WindProfile(kind="constant", speed=0.0)


TURBULENCE_INTENSITIES = ("light", "moderate", "severe")


@dataclass(frozen=True)
class TruthModel:
    """Which truth the disturbance source simulates, and the parameters of the built-in ones.

    kind: a name of the truth registry :mod:`drake_mlmpc.scenario.truths` (``drake-mlmpc run
    --truth list`` prints them), or a user's disturbance factory by import path,
    ``"package.module:function"`` (a callable scenario -> LeafSystem meeting the port
    contract of :mod:`drake_mlmpc.systems.disturbance`). The built-in ones:
        "in-class": the crosswind drag of :class:`AeroParams` (the law that generated
            D_meta) and the ground effect.
        "aero-shift": another aerodynamic structure: the rotor drag of Faessler et al.
            (2018), -R D R^T v_a, linear in the body-frame airspeed, plus translational
            lift c |v_a in the rotor plane| f_u b3; the ground effect as in-class.
        "dryden": in-class drag in the mean wind plus Dryden turbulence
            (:class:`~drake_mlmpc.model.turbulence.DrydenGusts`).
    The name is checked against the registry (an import path: imported) where the
    diagram is built and where scenario files and campaign specs are read.

    Fields:
        kind: a truth's name or ``"module:function"``.
        rotor_drag: D = (d_x, d_y, d_z) of aero-shift [kg/s]. Default: 2.0 N from a
            12 m/s crosswind on the level vehicle, as in-class gives.
        translational_lift: c of aero-shift [s/m]. Default 0.004: +4.8 % thrust at
            12 m/s of in-plane airspeed.
        turbulence: "light", "moderate" or "severe" (W20 = 15, 30, 45 kt). The
            intensity is the standard's category, not derived from the mean wind: a
            calm mean wind with "moderate" gusts is a 3 m/s-sigma field convected at the
            1 m/s airspeed floor, nearly a slow drift. The realisation covers the
            scenario's duration plus 1 s and holds its last sample after that.
        turbulence_altitude: height for the scale lengths [m] (at least 10 ft is used).
        turbulence_seed: seeds the realisation [-].
        turbulence_period: the realisation's time grid [s].
    """

    kind: str = "in-class"
    rotor_drag: Vector3 = (0.167, 0.167, 0.05)
    translational_lift: float = 0.004
    turbulence: str = "light"
    turbulence_altitude: float = 3.048
    turbulence_seed: int = 0
    turbulence_period: float = 0.01

    def __post_init__(self):
        if not (isinstance(self.kind, str) and self.kind.strip() == self.kind and self.kind
                and self.kind.count(":") <= 1):
            raise ValueError(f"truth kind must be a truth's name or 'module:function', got "
                             f"{self.kind!r}")
        d = as_tuple("rotor_drag", self.rotor_drag, 3)
        if min(d) < 0:
            raise ValueError(f"rotor_drag entries must be non-negative, got {self.rotor_drag!r}")
        object.__setattr__(self, "rotor_drag", d)
        check_nonnegative("translational_lift", self.translational_lift)
        if self.turbulence not in TURBULENCE_INTENSITIES:
            raise ValueError(f"turbulence must be one of {TURBULENCE_INTENSITIES}, got "
                             f"{self.turbulence!r}")
        check_nonnegative("turbulence_altitude", self.turbulence_altitude)
        check_integer("turbulence_seed", self.turbulence_seed, 0)
        check_positive("turbulence_period", self.turbulence_period)


@dataclass(frozen=True)
class AttitudeGains:
    """Gains of the geometric SO(3) attitude controller (Lee et al. 2010).

    Fields:
        k_rotation: attitude error gain k_R per body axis [N m/rad].
        k_rate: angular-velocity error gain k_Omega per body axis [N m s/rad].

    Defaults give a ~20 rad/s, critically damped attitude loop for the default
    inertia (k_R = J w^2, k_Omega = 2 zeta w J).
    """

    k_rotation: Vector3 = (3.3, 3.3, 1.5)
    k_rate: Vector3 = (0.30, 0.30, 0.25)

    def __post_init__(self):
        for name in ("k_rotation", "k_rate"):
            v = as_tuple(name, getattr(self, name), 3)
            if min(v) <= 0:
                raise ValueError(f"{name} entries must be positive, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)


@dataclass(frozen=True)
class TrackingGains:
    """Position PD (or PID) feedback around the planner's desired trajectory.

    Fields:
        k_position: position gain per inertial axis [1/s^2].
        k_velocity: velocity gain per inertial axis [1/s].
        max_tilt: largest commanded tilt of the thrust axis [rad].
        k_integral: integral gain per inertial axis on the integrated position error
            to the reference [1/s^3]; all zero (the default): a PD with no integral state.
        max_integral_acceleration: anti-windup: the integrator is clamped so that
            its term commands at most this acceleration per axis [m/s^2]. Default 5:
            above the 4.3 N of an 18 m/s crosswind on the 1 kg vehicle.
        integral_period: the integrator's update period [s].

    Defaults: 4 rad/s, damping 0.9 per axis, no integral action.
    """

    k_position: Vector3 = (16.0, 16.0, 16.0)
    k_velocity: Vector3 = (7.2, 7.2, 7.2)
    max_tilt: float = math.radians(45.0)
    k_integral: Vector3 = (0.0, 0.0, 0.0)
    max_integral_acceleration: float = 5.0
    integral_period: float = 0.01

    def __post_init__(self):
        for name in ("k_position", "k_velocity", "k_integral"):
            v = as_tuple(name, getattr(self, name), 3)
            if min(v) < 0:
                raise ValueError(f"{name} entries must be non-negative, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        if not 0 < self.max_tilt < math.pi / 2:
            raise ValueError(f"max_tilt must lie in (0, pi/2) rad, got {self.max_tilt!r}")
        check_positive("max_integral_acceleration", self.max_integral_acceleration)
        check_positive("integral_period", self.integral_period)

    @property
    def has_integral(self) -> bool:
        """Whether the loop integrates its position error (any k_integral > 0)."""
        return max(self.k_integral) > 0


#: The ways the "sqp" and "rti" back ends solve their QP (:attr:`MpcParams.qp`).
QP_INTERFACES = ("osqp", "drake", "condensed")


@dataclass(frozen=True)
class MpcParams:
    """Settings of the model-predictive planner (Problem 2 of the paper).

    Fields:
        horizon: number of steps N [-].
        time_step: planner discretization dt [s].
        period: re-planning period T_mpc [s] (paper: 0.2 s, 5 Hz).
        position_weight, velocity_weight, attitude_weight: diagonal of the
            stage weight Q_m on p [1/m^2], v [s^2/m^2], eta [1/rad^2]. The defaults of
            these and of the input weights are the tuning search's
            (``benchmarks/tuning.py``, tuning seeds only; docs/evaluation.md): every
            stiffer planner lost the vehicle with weak actuators.
        terminal_scale: Q_m at step N is ``terminal_scale * Q_m`` [-].
        thrust_weight: weight on (f_u - m g)^2 [1/N^2]; the input cost
            penalises the deviation from hover thrust so that it does not bias
            the plan towards falling.
        rate_weight: weight on the commanded Euler rates [s^2/rad^2].
        max_tilt: bound on planned roll and pitch [rad].
        max_euler_rate: bound on the planned Euler rates [rad/s].
        attitude_authority: the share of the vehicle's roll, pitch and yaw torque the
            plan's own angular motion may take [-], in (0, 1]; the rest is left to the
            attitude loop's feedback. The planned Euler rates change by at most
            dt * share * tau / J per step and the collective thrust is bounded to leave the
            rotors the thrust differences that torque takes
            (:func:`~drake_mlmpc.planner.problem.attitude_authority_bounds`). None: neither
            bound (every release's planner up to 0.11).
        max_iterations: Ipopt iteration cap.
        tolerance: Ipopt ``tol``.
        max_solve_time: a solve longer than this [s] is discarded and counted as
            a failure (``inf``: never).
        accept_tolerance: an iterate that stopped at the iteration cap is still
            used when its dynamics defect is below this [-].
        ipopt_options: extra (name, value) Ipopt options, applied after the
            project's defaults (``drake_mlmpc.planner.problem.ipopt_options``).
        backend: the planner's back end, a name of :mod:`drake_mlmpc.planner.backends` (the one
            list of them): "ipopt" (the paper's), "sqp" (Gauss-Newton SQP with OSQP) or
            "rti" (its real-time iteration: one QP per period). The name is checked
            against that registry where the planner is built and where scenario files
            and campaign specs are read.
        sqp_iterations: QP iterations per solve of the "sqp" back end.
        qp: how the "sqp" and "rti" back ends solve their QP: "condensed" (the default:
            the states eliminated, a dense QP in the inputs solved by DAQP's dual active
            set: the exact solution, in about half OSQP's time;
            ``benchmarks/qp_solvers.py``), "osqp" (set up once in OSQP's own form and
            updated in place; the default up to 0.12, which polished only some QPs on the
            obstacle courses) or "drake" (a MathematicalProgram solved by Drake's
            OsqpSolver; OSQP's QPs, slower).
        tube: the tube that inflates obstacles (eq. ch6_p_2): "auto" (the calibrated
            tube where ``tube_file`` was calibrated for this configuration and back end,
            else the heuristic one), "heuristic" (the
            Corollary 2-shaped :func:`~drake_mlmpc.tube.heuristic.planning_tube`),
            "calibrated" (a split-conformal tube from ``tube_file``,
            :mod:`drake_mlmpc.tube.calibrated`) or "none" (obstacles not inflated).
        tube_file: the calibrated tube's file (None: the shipped one, calibrated on
            the obstacle course).
        terminal_position_tolerance: half-width of the terminal box on the planned final
            position, |p_d(N) - p_r(N)|_inf <= this (eq. ocp_goal, X_goal) [m]
            (``inf``: no terminal set, the default except for the landings).
        terminal_velocity_tolerance: the same on the final velocity [m/s].
    """

    horizon: int = 20
    time_step: float = 0.1
    period: float = 0.2
    position_weight: Vector3 = (20.0, 20.0, 20.0)
    velocity_weight: Vector3 = (1.0, 1.0, 1.0)
    attitude_weight: Vector3 = (0.5, 0.5, 0.5)
    terminal_scale: float = 5.0
    thrust_weight: float = 0.01
    rate_weight: float = 0.2
    max_tilt: float = math.radians(40.0)
    max_euler_rate: float = 3.0
    attitude_authority: Optional[float] = 0.5
    max_iterations: int = 40
    tolerance: float = 1e-4
    max_solve_time: float = math.inf
    accept_tolerance: float = 1e-3
    ipopt_options: tuple = ()
    backend: str = "ipopt"
    sqp_iterations: int = 5
    qp: str = "condensed"
    tube: str = "auto"
    tube_file: Optional[str] = None
    terminal_position_tolerance: float = math.inf
    terminal_velocity_tolerance: float = math.inf

    def __post_init__(self):
        if not (isinstance(self.backend, str) and self.backend):
            raise ValueError(f"backend must be a back end's name, got {self.backend!r}")
        if self.tube not in ("auto", "heuristic", "calibrated", "none"):
            raise ValueError(f"tube must be 'auto', 'heuristic', 'calibrated' or 'none', "
                             f"got {self.tube!r}")
        if self.tube_file is not None and not (isinstance(self.tube_file, str)
                                               and self.tube_file):
            raise ValueError(f"tube_file must be a file path or None, got {self.tube_file!r}")
        for name in ("terminal_position_tolerance", "terminal_velocity_tolerance"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                    and value > 0):
                raise ValueError(f"{name} must be positive (inf: no terminal set) [m, m/s], "
                                 f"got {value!r}")
        check_integer("sqp_iterations", self.sqp_iterations, 1)
        if self.qp not in QP_INTERFACES:
            raise ValueError(f"qp must be one of {list(QP_INTERFACES)}, got {self.qp!r}")
        for item in self.ipopt_options:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str)):
                raise ValueError(f"ipopt_options must be (name, value) pairs, got {item!r}")
        check_integer("horizon", self.horizon, 1)
        check_positive("time_step", self.time_step)
        check_positive("period", self.period)
        for name in ("position_weight", "velocity_weight", "attitude_weight"):
            v = as_tuple(name, getattr(self, name), 3)
            if min(v) < 0:
                raise ValueError(f"{name} entries must be non-negative, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        check_nonnegative("terminal_scale", self.terminal_scale)
        check_positive("thrust_weight", self.thrust_weight)
        check_positive("rate_weight", self.rate_weight)
        if not 0 < self.max_tilt < math.pi / 2:
            raise ValueError(f"max_tilt must lie in (0, pi/2) rad, got {self.max_tilt!r}")
        check_positive("max_euler_rate", self.max_euler_rate)
        if self.attitude_authority is not None and not (
                isinstance(self.attitude_authority, (int, float))
                and not isinstance(self.attitude_authority, bool)
                and 0 < self.attitude_authority <= 1):
            raise ValueError(f"attitude_authority must lie in (0, 1] (None: no bound), got "
                             f"{self.attitude_authority!r}")
        check_integer("max_iterations", self.max_iterations, 1)
        check_positive("tolerance", self.tolerance)
        if not self.max_solve_time > 0:
            raise ValueError(f"max_solve_time must be positive, got {self.max_solve_time!r}")
        check_positive("accept_tolerance", self.accept_tolerance)

    @property
    def stage_weight(self) -> np.ndarray:
        """Diagonal Q_m over the reduced state [p, v, eta]."""
        return np.diag(self.position_weight + self.velocity_weight + self.attitude_weight)

    @property
    def input_weight(self) -> np.ndarray:
        """Diagonal R_m over u = [f_u, eta_u]."""
        return np.diag([self.thrust_weight] + [self.rate_weight] * 3)


#: Where the estimator's measurement y comes from (EstimatorParams.measurement).
ESTIMATOR_MEASUREMENTS = ("auto", "velocity", "imu")


@dataclass(frozen=True)
class EstimatorParams:
    """The online adaptation law (Theorem 1) run as a two-step Kalman filter.

    Fields:
        period: update period dt [s] (paper: 100 Hz).
        sigma: damping sigma of eqs. (adapt_law, dotP) [1/s].
        process_noise: Q = process_noise * I, how fast a(w) may drift [1/s]
            (units of a squared per second).
        measurement_noise: R = measurement_noise * I, spectral density of the
            residual's noise [N^2 s]; 0.02 matches velocity noise of 0.01 m/s
            differenced at 100 Hz on a 1 kg vehicle.
        rate_time_constant: tau of a first-order model of a_dot [s]: the filter then
            also estimates a_dot, itself an Ornstein-Uhlenbeck process (a_dot' =
            -a_dot / tau + noise), so that a drifting a is tracked without a lag and the
            ML-MPC predicts a(t + s) = a + a_dot tau (1 - exp(-s / tau)) over its horizon.
            0 (the default, as the tuning search chose): a is a random walk, the paper's
            law.
        rate_process_noise: spectral density of the noise driving a_dot [1/s^3]
            (with rate_time_constant > 0; a_dot's stationary variance is this times
            tau / 2).
        prior: a_hat(0): "trained" (the model's a_init, the mean over D_meta's conditions)
            or "zero" (no learned force until the filter has seen one).
        initial_covariance_scale: P(0) is this times the model's p_init (the spread of
            a over D_meta's conditions) [-]: above 1 the filter trusts its prior less and
            converges faster at start-up.
        measurement: where y comes from: "velocity" (the measured velocity differenced over
            each period, the paper's eq. D_i_dataset on the state), "imu" (the IMU's
            specific force and the rotors' thrust, y = m a_IMU - f, Neural-Fly's
            measurement; on a vehicle without an IMU one reading the commanded thrust is
            added) or "auto" (the default: "imu" on a vehicle that has one, the realistic
            vehicle, else "velocity").
        imu_cutoff: the IMU measurement's low-pass (second-order Butterworth, at the IMU's
            rate) [Hz], below the frame's vibration.
        imu_process_noise: Q on the IMU measurement [1/s] (process_noise's units). 5: on
            the tuning seeds (ml-mpc, the realistic campaign's cells) 5, 50, 500 and 5000
            gave 0.0165, 0.0159, 0.0158 and 0.0158 m against the differenced velocity's
            0.0201; 500 lost the vehicle in strong swinging winds when the plan was held
            for 0.2 s (Ipopt's rate), 5 did not.
        imu_measurement_noise: R on the IMU measurement [N^2 s] (measurement_noise's units).
    """

    period: float = 0.01
    sigma: float = 0.01
    process_noise: float = 0.5
    measurement_noise: float = 0.02
    rate_time_constant: float = 0.0
    rate_process_noise: float = 0.0
    prior: str = "trained"
    initial_covariance_scale: float = 1.0
    measurement: str = "auto"
    imu_cutoff: float = 30.0
    imu_process_noise: float = 5.0
    imu_measurement_noise: float = 0.02

    def reads_imu(self, vehicle_has_imu: bool) -> bool:
        """Whether y comes from the IMU (``measurement`` "imu", or "auto" on a vehicle that
        has one)."""
        return self.measurement == "imu" or (self.measurement == "auto" and vehicle_has_imu)

    @property
    def models_rate(self) -> bool:
        """Whether the filter estimates a_dot (rate_time_constant > 0)."""
        return self.rate_time_constant > 0

    def __post_init__(self):
        check_positive("period", self.period)
        check_nonnegative("sigma", self.sigma)
        if self.sigma * self.period >= 1.0:
            raise ValueError(f"sigma * period must be < 1, got sigma={self.sigma!r}, "
                             f"period={self.period!r}")
        check_positive("process_noise", self.process_noise)
        check_positive("measurement_noise", self.measurement_noise)
        check_nonnegative("rate_time_constant", self.rate_time_constant)
        check_nonnegative("rate_process_noise", self.rate_process_noise)
        if self.prior not in ("trained", "zero"):
            raise ValueError(f"prior must be 'trained' or 'zero', got {self.prior!r}")
        check_positive("initial_covariance_scale", self.initial_covariance_scale)
        if self.measurement not in ESTIMATOR_MEASUREMENTS:
            raise ValueError(f"measurement must be one of {ESTIMATOR_MEASUREMENTS}, got "
                             f"{self.measurement!r}")
        check_positive("imu_cutoff", self.imu_cutoff)
        check_positive("imu_process_noise", self.imu_process_noise)
        check_positive("imu_measurement_noise", self.imu_measurement_noise)
        if self.models_rate and not self.rate_time_constant > self.period:
            raise ValueError(f"rate_time_constant must exceed the period ({self.period!r} s), "
                             f"got {self.rate_time_constant!r}")
        if self.models_rate and not self.rate_process_noise > 0:
            raise ValueError("rate_process_noise must be positive with a rate_time_constant, "
                             f"got {self.rate_process_noise!r}")


#: What the CBAC cancels: Theorem 1's difference, the whole learned force, or what the plan
#: did not predict.
CANCELLATIONS = ("difference", "whole", "residual")
#: How a cancelled force reaches the vehicle (CbacParams.through).
CANCELLATION_ROUTES = ("pseudoinverse", "thrust")


@dataclass(frozen=True)
class CbacParams:
    """The contraction-based adaptive controller (Theorem 1) run at 100 Hz.

    Fields:
        period: control period [s].
        attitude_lead: the commanded attitude is eta + attitude_lead * eta_u, with
            eta_u as the rate feed-forward: the geometric loop then realises the
            commanded Euler rate, which is the reduced model's input [s]. Default 0,
            a pure rate command: with the synthesised gains a lead of 0.05 s drove a
            small limit cycle through the torque limits (measured).
        max_euler_rate: clip of the commanded Euler rates [rad/s].
        cancellation: which learned force the controller cancels. "difference"
            (Theorem 1, below a plan that already predicts phi(x_d) a_hat): the matched
            part of (phi(x) - phi(x_d)) a_hat. "whole" (Neural-Fly-like, below a
            disturbance-unaware plan): all of phi(x) a_hat, taken out of the plan's
            thrust vector and realised as thrust and attitude
            (:func:`~drake_mlmpc.systems.cbac.compensated_plan`). "residual" (below an
            ML-MPC): what the plan did not predict, phi(x) a_hat(t) - phi(x_d) a_plan,
            with a_plan the coefficients the plan was solved with (the planner's
            ``plan_adaptation``); through the thrust vector, as "whole".
        through: how the cancelled force reaches the vehicle: "pseudoinverse" (Theorem 1's
            B^dagger(x), the thrust axis only) or "thrust" (the plan's thrust vector
            minus the force, :func:`~drake_mlmpc.systems.cbac.compensated_plan`, which
            also tilts); None: the cancellation's own ("difference": pseudoinverse,
            "whole" and "residual": thrust). The other pairings are ablations.
    """

    period: float = 0.01
    attitude_lead: float = 0.0
    max_euler_rate: float = 6.0
    cancellation: str = "difference"
    through: Optional[str] = None

    @property
    def route(self) -> str:
        """How the cancelled force reaches the vehicle: ``through``, or the cancellation's own."""
        if self.through is not None:
            return self.through
        return "pseudoinverse" if self.cancellation == "difference" else "thrust"

    def __post_init__(self):
        check_positive("period", self.period)
        check_nonnegative("attitude_lead", self.attitude_lead)
        check_positive("max_euler_rate", self.max_euler_rate)
        if self.cancellation not in CANCELLATIONS:
            raise ValueError(f"cancellation must be one of {CANCELLATIONS}, got "
                             f"{self.cancellation!r}")
        if self.through is not None and self.through not in CANCELLATION_ROUTES:
            raise ValueError(f"through must be one of {CANCELLATION_ROUTES} or None, got "
                             f"{self.through!r}")


@dataclass(frozen=True)
class FaultParams:
    """Faults injected into a simulation; the defaults inject none.

    Wind faults (steps 0 -> 12 m/s, gusts, winds stronger than any in D_meta) are
    :class:`WindProfile` s, and actuator saturation comes from the limits of
    :class:`QuadrotorParams`; both are counted whatever these fields are.

    Fields:
        position_noise: standard deviation of zero-mean Gaussian noise on the
            measured position [m].
        velocity_noise: ... on the measured velocity [m/s].
        attitude_noise: ... on the measured Euler angles [rad].
        rate_noise: ... on the measured body rates [rad/s].
        noise_period: the noise is redrawn every noise_period and held [s].
        seed: seed of the noise (the sample at step k is drawn from (seed, k)) [-].
        planner_delay: modelled computation time of a solve [s]: a plan solved at t
            takes effect at the first re-planning instant at or after t +
            planner_delay; re-planning instants that fall while a solve is in flight
            are skipped and counted as overruns.
        fail_every: every fail_every-th solve is discarded as if the solver had
            failed (0: never) [-].
    """

    position_noise: float = 0.0
    velocity_noise: float = 0.0
    attitude_noise: float = 0.0
    rate_noise: float = 0.0
    noise_period: float = 0.01
    seed: int = 0
    planner_delay: float = 0.0
    fail_every: int = 0

    def __post_init__(self):
        for name in ("position_noise", "velocity_noise", "attitude_noise", "rate_noise",
                     "planner_delay"):
            check_nonnegative(name, getattr(self, name))
        check_positive("noise_period", self.noise_period)
        check_integer("seed", self.seed, 0)
        check_integer("fail_every", self.fail_every, 0)

    @property
    def noisy(self) -> bool:
        """Whether the measured state carries noise."""
        return max(self.position_noise, self.velocity_noise, self.attitude_noise,
                   self.rate_noise) > 0

    def noise_std(self) -> np.ndarray:
        """Per-component standard deviation over the 12-state [p, v, eta, omega]."""
        return np.repeat([self.position_noise, self.velocity_noise, self.attitude_noise,
                          self.rate_noise], 3)


#: Drake's integration schemes that :class:`IntegratorParams` accepts.
INTEGRATION_SCHEMES = ("runge_kutta2", "runge_kutta3", "runge_kutta5", "bogacki_shampine3",
                       "radau3")


@dataclass(frozen=True)
class IntegratorParams:
    """How the simulator integrates the plant's continuous state.

    The default is Drake's second-order Runge-Kutta in fixed steps of 10 ms: every step
    ends on a 100 Hz event of the controllers (the CBAC, the estimator, the logs), so
    it takes two evaluations of the plant, the attitude loop and the disturbance per
    step. Against Drake's error-controlled third-order scheme at 1e-4 accuracy (the
    former default, about three times the evaluations) the 16 s figure-8 differs by
    under 1e-4 m in position (``benchmarks/closed_loop.py --integration``).

    Fields:
        scheme: a Drake integration scheme (see :data:`INTEGRATION_SCHEMES`).
        max_step: the step [s] (fixed_step), or the largest step (error-controlled).
        fixed_step: integrate in steps of ``max_step`` without error control.
        accuracy: target accuracy of an error-controlled scheme [-].
    """

    scheme: str = "runge_kutta2"
    max_step: float = 0.01
    fixed_step: bool = True
    accuracy: float = 1e-4

    def __post_init__(self):
        if self.scheme not in INTEGRATION_SCHEMES:
            raise ValueError(f"integrator scheme must be one of {INTEGRATION_SCHEMES}, got "
                             f"{self.scheme!r}")
        check_positive("max_step", self.max_step)
        check_positive("accuracy", self.accuracy)
        if not isinstance(self.fixed_step, bool):
            raise ValueError(f"fixed_step must be true or false, got {self.fixed_step!r}")
        if self.scheme == "runge_kutta2" and not self.fixed_step:
            raise ValueError("integrator scheme 'runge_kutta2' has no error estimate: it needs "
                             "fixed_step true (or choose an error-controlled scheme, e.g. "
                             "'runge_kutta3')")


@dataclass(frozen=True)
class RotorParams:
    """The rotors of the ``realistic`` vehicle: four in an X, each a first-order lag on its
    own thrust, with limits, mixed from the collective thrust and the body torques.

    Defaults are PX4's x500 Gazebo model's motor constants (``models/x500/model.sdf`` of
    PX4-gazebo-models: timeConstantUp 0.0125 s, timeConstantDown 0.025 s, momentConstant
    0.016 m), with the thrust limit of this vehicle shared by its four rotors.

    Fields:
        time_constant_up: the lag while a rotor's thrust rises [s].
        time_constant_down: the lag while it falls [s].
        min_rotor_thrust: the least thrust of one rotor [N].
        max_rotor_thrust: the most thrust of one rotor [N] (None: the vehicle's
            max_thrust / 4).
        torque_coefficient: yaw torque per newton of a rotor's thrust, kappa [m]; rotors 0
            and 1 (front right, rear left) spin one way, 2 and 3 the other.
    """

    time_constant_up: float = 0.0125
    time_constant_down: float = 0.025
    min_rotor_thrust: float = 0.0
    max_rotor_thrust: Optional[float] = None
    torque_coefficient: float = 0.016

    def __post_init__(self):
        check_positive("time_constant_up", self.time_constant_up)
        check_positive("time_constant_down", self.time_constant_down)
        check_nonnegative("min_rotor_thrust", self.min_rotor_thrust)
        if self.max_rotor_thrust is not None and not self.max_rotor_thrust > self.min_rotor_thrust:
            raise ValueError(f"max_rotor_thrust ({self.max_rotor_thrust!r}) must exceed "
                             f"min_rotor_thrust ({self.min_rotor_thrust!r})")
        check_positive("torque_coefficient", self.torque_coefficient)

    def rotor_limit(self, params: "QuadrotorParams") -> float:
        """The most thrust of one rotor [N] for the vehicle ``params``."""
        return params.max_thrust / 4.0 if self.max_rotor_thrust is None else self.max_rotor_thrust


@dataclass(frozen=True)
class ImuParams:
    """The IMU of the ``realistic`` vehicle: an accelerometer (specific force, body frame) and
    a gyroscope, sampled at ``rate``, each with white noise, a bias random walk and (the
    accelerometer) the frame's vibration.

    Noise defaults are the ADIS16448 values RotorS and PX4's Gazebo IMU plugin use (the
    datasheet's densities doubled): accelerometer 2 * 2.0e-3 m/s^2/sqrt(Hz) and bias walk
    2 * 3.0e-3 m/s^3/sqrt(Hz); gyroscope 2 * 35 deg/h/sqrt(Hz) = 3.394e-4 rad/s/sqrt(Hz)
    and bias walk 2 * 4 deg/h/sqrt(s) = 3.879e-5 rad/s^2/sqrt(Hz). The vibration is an
    assumption (a rotor-frequency sinusoid of 0.5 m/s^2; measured values depend on the
    frame and its mounting).

    Fields:
        rate: samples per second [Hz].
        accel_noise_density: [m/s^2/sqrt(Hz)]; accel_random_walk: [m/s^3/sqrt(Hz)].
        gyro_noise_density: [rad/s/sqrt(Hz)]; gyro_random_walk: [rad/s^2/sqrt(Hz)].
        vibration_amplitude: [m/s^2], each axis; vibration_frequency: [Hz].
        seed: seed of the noise (sample k drawn from (seed, k)) [-].
    """

    rate: float = 200.0
    accel_noise_density: float = 2.0 * 2.0e-3
    accel_random_walk: float = 2.0 * 3.0e-3
    gyro_noise_density: float = 2.0 * 35.0 / 3600.0 / 180.0 * math.pi
    gyro_random_walk: float = 2.0 * 4.0 / 3600.0 / 180.0 * math.pi
    vibration_amplitude: float = 0.5
    vibration_frequency: float = 70.0
    seed: int = 0

    def __post_init__(self):
        check_positive("rate", self.rate)
        for name in ("accel_noise_density", "accel_random_walk", "gyro_noise_density",
                     "gyro_random_walk", "vibration_amplitude", "vibration_frequency"):
            check_nonnegative(name, getattr(self, name))
        check_integer("seed", self.seed, 0)


#: The vehicles a scenario may fly: ``ideal`` (thrust and torque act the instant they are
#: commanded; the controllers read the plant's state, with the scenario's sensor noise) and
#: ``realistic`` (rotors with their lag and limits through a mixer, an IMU, and the state
#: the controllers read delayed).
VEHICLE_KINDS = ("ideal", "realistic")


@dataclass(frozen=True)
class VehicleModel:
    """What of a real vehicle the simulation models beyond the rigid body.

    Fields:
        kind: one of :data:`VEHICLE_KINDS`; ``realistic`` (the default since 0.10), or
            ``ideal``: every release's vehicle up to 0.9, which flies as they did, bit for
            bit.
        rotors: the rotors of a ``realistic`` vehicle (:class:`RotorParams`).
        imu: its IMU (:class:`ImuParams`).
        state_delay: how late the state reaches the position controllers (planner,
            position loop, CBAC, estimator) on a ``realistic`` vehicle, a whole number of
            5 ms steps [s] (a flight stack's estimator output lags the vehicle; its attitude
            loop reads the state at once, as a rate loop reads its gyro).
        state_prediction: whether the flight stack carries that late state forward to the
            present with the IMU before the position controllers read it (PX4 EKF2's
            output predictor; :class:`~drake_mlmpc.systems.actuators.StatePredictor`),
            for every configuration alike; the applied thrust they read is then the
            rotors' of now. True, the default since 0.13: PX4 runs it, and every
            configuration tracked better with it on the tuning seeds (docs/evaluation.md).
            False: they read the late state (0.10-0.12's realistic vehicle).
    """

    kind: str = "realistic"
    rotors: RotorParams = field(default_factory=RotorParams)
    imu: ImuParams = field(default_factory=ImuParams)
    state_delay: float = 0.01
    state_prediction: bool = True

    def __post_init__(self):
        if self.kind not in VEHICLE_KINDS:
            raise ValueError(f"vehicle kind must be one of {VEHICLE_KINDS}, got {self.kind!r}")
        check_nonnegative("state_delay", self.state_delay)
        if not isinstance(self.state_prediction, (bool, np.bool_)):
            raise ValueError(f"state_prediction must be true or false, got "
                             f"{self.state_prediction!r}")
        steps = self.state_delay / STATE_DELAY_STEP
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(f"state_delay must be a whole number of {STATE_DELAY_STEP:g} s "
                             f"steps, got {self.state_delay!r}")

    @property
    def realistic(self) -> bool:
        return self.kind == "realistic"


#: The step of a realistic vehicle's state delay [s].
STATE_DELAY_STEP = 0.005

#: The ideal vehicle: what D_meta's flights fly (the shipped model and metric were made on it).
IDEAL_VEHICLE = VehicleModel(kind="ideal")


@dataclass(frozen=True)
class IndiParams:
    """The INDI position loop's parameters (:mod:`drake_mlmpc.systems.indi`).

    Fields:
        k_p: position gain [1/s^2]; k_d: velocity gain [1/s]. Tuned on the realistic
            vehicle (``benchmarks/tuning.py``, tuning seeds 1000-1005): 49 and 14 (a double
            pole at 7 rad/s); Tal & Karaman's textbook 64 and 16 lost the realistic vehicle
            with the campaigns' sensor noise, and 64 with 12 one landing.
        cutoff: the low-pass filter's cutoff on the measured acceleration and the applied
            thrust, the same on both [Hz] (second-order Butterworth; 10, 20 and 45 Hz were
            no better).
        increment: False flies the same loop without the increment (T_c = m (a_des + g e3),
            a PD with the plan's feed-forward): what INDI adds, measured.
    """

    k_p: float = 49.0
    k_d: float = 14.0
    cutoff: float = 30.0
    increment: bool = True

    def __post_init__(self):
        check_nonnegative("k_p", self.k_p)
        check_nonnegative("k_d", self.k_d)
        check_positive("cutoff", self.cutoff)


@dataclass(frozen=True)
class L1Params:
    """The L1 adaptive augmentation's parameters (:mod:`drake_mlmpc.systems.l1`).

    Tuned on the realistic vehicle (``benchmarks/tuning.py``, tuning seeds 1000-1005, with
    the campaigns' sensor noise): the law's gain m a e^(-a T_s) / (1 - e^(-a T_s)), about
    m / T_s, passes the velocity noise into sigma_hat, and every filter of 3 Hz or more lost
    the vehicle in some flights (at 5 Hz, every gain tried); 1 Hz, the grid's edge, was best.
    The search again on the mixer with yaw last (from 25, 10, 10, 1 Hz) chose K_p 36, K_d 12.

    Fields:
        k_p: position gain [1/s^2]; k_d: velocity gain [1/s] of the baseline loop: 36 and
            12 (a double pole at 6 rad/s; stiffer loops lost the vehicle in some landings).
        predictor_pole: a, the state predictor's error dynamics A_s = -a I [1/s].
        cutoff: the low-pass filter C(s) on the adapted force, first order [Hz].
        rate: the adaptation's sampling rate, T_s = 1 / rate [Hz].
        adaptation: False flies the baseline loop alone (no compensation): what L1 adds,
            measured.
    """

    k_p: float = 36.0
    k_d: float = 12.0
    predictor_pole: float = 10.0
    cutoff: float = 1.0
    rate: float = 200.0
    adaptation: bool = True

    def __post_init__(self):
        check_nonnegative("k_p", self.k_p)
        check_nonnegative("k_d", self.k_d)
        for name in ("predictor_pole", "cutoff", "rate"):
            check_positive(name, getattr(self, name))
