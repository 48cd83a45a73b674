"""Scenarios as data: everything a simulation run needs, in one frozen dataclass."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Dict, Optional, Union

import numpy as np

from ..model.params import (AeroParams, AttitudeGains, CbacParams, EstimatorParams, FaultParams,
                            GroundEffectParams, IntegratorParams, MpcParams, QuadrotorParams,
                            TrackingGains, TruthModel, VehicleModel, WindProfile, check_vector,
                            STATE_DELAY_STEP)
from ..model.obstacles import Obstacle
from ..model.trajectories import Figure8, PlatformMotion, Transit


@dataclass(frozen=True)
class Scenario:
    """A simulation run.

    Fields:
        name: label used in reports and file names.
        duration: simulated time [s].
        quadrotor: the vehicle as every controller, planner and estimator believes
            it to be.
        true_quadrotor: the vehicle that is simulated (the plant and the
            disturbance source), e.g. heavier than believed; None: ``quadrotor``.
        aero, ground_effect, wind: the built-in disturbances.
        truth: which law the built-in disturbance source simulates (in-class, the
            law of D_meta; aero-shift; Dryden turbulence).
        reference: a :class:`Figure8` or a :class:`PlatformMotion` (landing).
        mpc, tracking, attitude: planner and controller settings.
        estimator: the online adaptation law's settings.
        cbac: the contraction-based adaptive controller's settings.
        obstacles: :class:`~drake_mlmpc.model.obstacles.Obstacle` s the planners keep out of.
        faults: injected faults (sensor noise, planner delay, failed solves).
        initial_state: full 12-state at t = 0, or None to start on the
            reference (its position, velocity and attitude, at rest in rotation).
        log_period: state logging period [s].
        integrator: how the plant's state is integrated (:class:`IntegratorParams`).
        vehicle: what of a real vehicle is simulated beyond the rigid body
            (:class:`~drake_mlmpc.model.params.VehicleModel`: ``ideal``, or ``realistic``
            with its rotors, IMU and state delay).
    """

    name: str = "figure8"
    duration: float = 16.0
    quadrotor: QuadrotorParams = field(default_factory=QuadrotorParams)
    true_quadrotor: Optional[QuadrotorParams] = None
    aero: AeroParams = field(default_factory=AeroParams)
    ground_effect: GroundEffectParams = field(default_factory=GroundEffectParams)
    wind: WindProfile = field(default_factory=WindProfile)
    truth: TruthModel = field(default_factory=TruthModel)
    reference: Union[Figure8, PlatformMotion, Transit] = field(default_factory=Figure8)
    mpc: MpcParams = field(default_factory=MpcParams)
    tracking: TrackingGains = field(default_factory=TrackingGains)
    attitude: AttitudeGains = field(default_factory=AttitudeGains)
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    cbac: CbacParams = field(default_factory=CbacParams)
    obstacles: tuple = ()
    faults: FaultParams = field(default_factory=FaultParams)
    initial_state: Optional[tuple] = None
    log_period: float = 0.01
    integrator: IntegratorParams = field(default_factory=IntegratorParams)
    vehicle: VehicleModel = field(default_factory=VehicleModel)

    def __post_init__(self):
        if not self.duration > 0:
            raise ValueError(f"duration must be positive, got {self.duration!r}")
        if not self.log_period > 0:
            raise ValueError(f"log_period must be positive, got {self.log_period!r}")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        for o in self.obstacles:
            if not isinstance(o, Obstacle):
                raise TypeError(f"obstacles must be Obstacle instances, got {o!r}")
        if self.initial_state is not None:
            x0 = check_vector("initial_state", self.initial_state, 12)
            object.__setattr__(self, "initial_state", tuple(float(v) for v in x0))
        if self.true_quadrotor is not None:
            if not isinstance(self.true_quadrotor, QuadrotorParams):
                raise TypeError(f"true_quadrotor must be QuadrotorParams or None, got "
                                f"{type(self.true_quadrotor).__name__}")
            if self.true_quadrotor.gravity != self.quadrotor.gravity:
                raise ValueError(
                    f"true_quadrotor gravity ({self.true_quadrotor.gravity!r} m/s^2) differs "
                    f"from the believed vehicle's ({self.quadrotor.gravity!r} m/s^2)")
        if self.reference.gravity != self.quadrotor.gravity:
            raise ValueError(
                f"reference gravity ({self.reference.gravity!r} m/s^2) differs from the "
                f"vehicle's ({self.quadrotor.gravity!r} m/s^2)")
        if self.vehicle.realistic and self.integrator.fixed_step:
            # The rotors' lag is integrated with the plant: in fixed steps longer than its
            # time constant the explicit scheme is inaccurate, and past twice it unstable.
            step = min(self.integrator.max_step, 1.0 / self.vehicle.imu.rate,
                       STATE_DELAY_STEP if self.vehicle.state_delay else math.inf)
            lag = min(self.vehicle.rotors.time_constant_up, self.vehicle.rotors.time_constant_down)
            if step > lag:
                raise ValueError(
                    f"the rotors' time constant {lag:g} s is shorter than the integrator's "
                    f"step {step:g} s: set integrator.max_step to at most {lag:g} s")
        if isinstance(self.reference, PlatformMotion) and \
                self.ground_effect.surface_radius != self.reference.radius:
            object.__setattr__(self, "ground_effect",
                               replace(self.ground_effect, surface_radius=self.reference.radius))

    @property
    def simulated_quadrotor(self) -> QuadrotorParams:
        """The vehicle the plant and the disturbance source simulate: ``true_quadrotor``,
        else ``quadrotor``."""
        return self.quadrotor if self.true_quadrotor is None else self.true_quadrotor

    @property
    def is_landing(self) -> bool:
        return isinstance(self.reference, PlatformMotion)

    def start_state(self) -> np.ndarray:
        """The full initial state."""
        if self.initial_state is not None:
            return np.array(self.initial_state)
        x = np.zeros(12)
        x[:9] = self.reference.sample(0.0)[0]
        return x


def figure8(wind_speed: float = 0.0, duration: float = 16.0, **kwargs) -> Scenario:
    """The paper's figure-8 with a constant crosswind along +y (perpendicular to the figure's plane)."""
    name = f"figure8_wind{wind_speed:g}"
    return Scenario(name=name, duration=duration,
                    wind=WindProfile(kind="constant", speed=wind_speed, direction=(0.0, 1.0, 0.0)),
                    **kwargs)


def landing_on(surface: str = "ground", wind_speed: float = 0.0, duration: float = 8.0,
               **kwargs) -> Scenario:
    """Soft landing (Fig. 4 of the paper): descend from 1 m to touch the surface (final
    height 0) at 0.25 m/s, on the ground or on a platform moving at 0.3 m/s. The planner
    keeps its final knot in the terminal set X_goal: within 5 cm and 0.1 m/s of the
    reference there (eq. ocp_goal)."""
    moving = surface == "platform"
    if surface not in ("ground", "platform"):
        raise ValueError(f"surface must be 'ground' or 'platform', got {surface!r}")
    motion = PlatformMotion(velocity=(0.3, 0.0, 0.0) if moving else (0.0, 0.0, 0.0),
                            start_height=1.0, descent_rate=0.25, final_height=0.0,
                            radius=0.6 if moving else 100.0)
    # The paper's terminal set X_goal (eq. ocp_goal) around the reference's final state.
    kwargs.setdefault("mpc", MpcParams(terminal_position_tolerance=0.05,
                                       terminal_velocity_tolerance=0.1))
    return Scenario(name=f"landing_{surface}", duration=duration, reference=motion,
                    wind=WindProfile(kind="constant", speed=wind_speed, direction=(0.0, 1.0, 0.0)),
                    **kwargs)


def obstacle_course(wind_speed: float = 12.0, duration: float = 12.0, **kwargs) -> Scenario:
    """A rest-to-rest transit at 1 m height in a crosswind along +y, past a vertical
    cylinder just downwind of the straight line (a planner that ignores the wind drifts
    into it) and a sphere upwind of it.

    The estimator's process noise is lowered to 0.05 (a steady wind), on either
    measurement (``process_noise`` and ``imu_process_noise``): its force covariance, and
    so the tube that inflates the obstacles, shrinks with it. Ipopt may take up to 150
    iterations.
    """
    obstacles = (Obstacle((0.0, 0.35, 1.0), 0.2, "cylinder"),
                 Obstacle((1.5, -1.6, 1.0), 0.25, "sphere"))
    return _transit_past(f"obstacles_wind{wind_speed:g}", obstacles, wind_speed, duration,
                         **kwargs)


def _transit_past(name: str, obstacles, wind_speed: float, duration: float, **kwargs):
    """The 5 m rest-to-rest transit at 1 m height in 10 s past ``obstacles``, with the
    crosswind along +y, the estimator's process noise 0.05 and Ipopt's cap at 150."""
    kwargs.setdefault("estimator", EstimatorParams(process_noise=0.05, imu_process_noise=0.05))
    # Obstacles make the problem non-convex: Ipopt needs more than the default 40 iterations.
    kwargs.setdefault("mpc", MpcParams(max_iterations=150))
    return Scenario(name=name, duration=duration,
                    reference=Transit((-2.5, 0.0, 1.0), (2.5, 0.0, 1.0), 10.0),
                    wind=WindProfile(kind="constant", speed=wind_speed, direction=(0.0, 1.0, 0.0)),
                    obstacles=obstacles, **kwargs)


def obstacle_gap(wind_speed: float = 8.0, duration: float = 12.0, **kwargs) -> Scenario:
    """The obstacle course's transit through a 0.6 m gap between two vertical cylinders
    (radius 0.4 m, centres 1.4 m apart), with the crosswind along +y, across the gap: a
    tube wider than 0.3 m where the plan crosses the gap closes it, and the plan must go
    round both cylinders (|y| > 1.1 m plus the tube).

    The estimator's process noise is 0.05 and Ipopt may take up to 150 iterations, as in
    :func:`obstacle_course`.
    """
    obstacles = (Obstacle((0.0, 0.7, 1.0), 0.4, "cylinder"),
                 Obstacle((0.0, -0.7, 1.0), 0.4, "cylinder"))
    return _transit_past(f"gap_wind{wind_speed:g}", obstacles, wind_speed, duration, **kwargs)


def obstacle_pillar(wind_speed: float = 8.0, duration: float = 12.0, **kwargs) -> Scenario:
    """The obstacle course's transit with a pillar standing on the straight path: a
    vertical cylinder of radius 0.2 m whose axis lies 5 cm off the line (so that the plan
    need not choose a side at a saddle), with the crosswind along +y. Every plan must
    pass it, and the inflated constraint binds on every flight.

    The estimator's process noise is 0.05 and Ipopt may take up to 150 iterations, as in
    :func:`obstacle_course`.
    """
    obstacles = (Obstacle((0.0, 0.05, 1.0), 0.2, "cylinder"),)
    return _transit_past(f"pillar_wind{wind_speed:g}", obstacles, wind_speed, duration,
                         **kwargs)


#: The narrow passage's free width between its cylinders [m]: the default body (0.58 m
#: across) with 6 cm to spare on each side, for the tube.
PASSAGE_WIDTH = 0.70


def obstacle_passage(wind_speed: float = 8.0, duration: float = 12.0, **kwargs) -> Scenario:
    """The obstacle course's transit through a narrow passage: two vertical cylinders of
    radius 0.3 m on either side of the straight path, :data:`PASSAGE_WIDTH` apart, so that
    the default body inflated by a tube of up to 6 cm just fits (a wider tube closes the
    passage and the plan must go round, 1.3 m off the line). The crosswind is along +y.

    The estimator's process noise is 0.05 and Ipopt may take up to 150 iterations, as in
    :func:`obstacle_course`.
    """
    y = 0.3 + PASSAGE_WIDTH / 2
    obstacles = (Obstacle((0.0, y, 1.0), 0.3, "cylinder"),
                 Obstacle((0.0, -y, 1.0), 0.3, "cylinder"))
    return _transit_past(f"passage_wind{wind_speed:g}", obstacles, wind_speed, duration,
                         **kwargs)


def _direction_words(direction) -> str:
    d = np.asarray(direction, dtype=float)
    for i, axis in enumerate("xyz"):
        if abs(abs(d[i]) - 1.0) < 1e-9:
            return f"{'+' if d[i] > 0 else '-'}{axis}"
    return "(" + ", ".join(f"{v:.2f}" for v in d) + ")"


def disturbance_summary(scenario: Scenario, source: Optional[str] = None) -> str:
    """One line on what pushes the vehicle in ``scenario``: its wind, its truth, the ground
    effect and a true vehicle that differs from the believed one, e.g. "constant wind
    12 m/s towards +y, in-class drag, ground effect". ``source``: the class name of the
    disturbance system flown, when it is not the built-in WindGroundEffectSource (a source
    of one's own: it is named in place of the truth and the ground effect)."""
    w = scenario.wind
    towards = _direction_words(w.unit_direction)
    if w.kind == "constant":
        wind = f"constant wind {w.speed:g} m/s" if w.speed > 0 else "no wind"
    elif w.kind == "step":
        wind = f"wind stepping {w.speed_before:g} -> {w.speed:g} m/s at {w.start_time:g} s"
    elif w.kind == "gust":
        wind = (f"wind {w.speed_before:g} m/s with a gust to {w.speed:g} m/s at "
                f"{w.start_time:g} s")
    else:
        wind = f"wind {w.speed:g} +- {w.amplitude:g} m/s at {w.frequency:g} Hz"
    parts = [wind + (f" towards {towards}" if wind != "no wind" else "")]
    truth = scenario.truth
    own_source = source not in (None, "", "WindGroundEffectSource")
    if own_source:
        parts.append(f"disturbance source {source}")
    elif truth.kind == "dryden":
        parts.append(f"in-class drag with {truth.turbulence} Dryden turbulence")
    elif truth.kind == "in-class":
        parts.append("in-class drag")
    else:
        parts.append(f"truth {truth.kind}")
    if scenario.ground_effect.enabled and not own_source:
        parts.append("ground effect")
    if scenario.true_quadrotor is not None and scenario.true_quadrotor != scenario.quadrotor:
        parts.append(f"true mass {scenario.true_quadrotor.mass:g} kg (believed "
                     f"{scenario.quadrotor.mass:g} kg)")
    return ", ".join(parts)


#: The named scenarios: the starting points of scenario files (``preset: NAME``) and of the
#: paper's experiments (:data:`~drake_mlmpc.scenario.experiments.EXPERIMENTS`).
PRESETS: Dict[str, Callable[[], Scenario]] = {
    "figure8": lambda: figure8(12.0),
    "landing_ground": lambda: landing_on("ground"),
    "landing_platform": lambda: landing_on("platform"),
    "obstacles": lambda: obstacle_course(12.0),
    "gap": lambda: obstacle_gap(8.0),
    "pillar": lambda: obstacle_pillar(8.0),
    "passage": lambda: obstacle_passage(8.0),
}


def preset(name: str) -> Scenario:
    """The scenario of preset ``name``; a ValueError naming it and the choices otherwise."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; expected one of {sorted(PRESETS)}")
    return PRESETS[name]()
