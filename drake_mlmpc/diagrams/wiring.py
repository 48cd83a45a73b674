"""The wiring every configuration shares: reference, vehicle (plant, disturbance source,
attitude loop, optional noisy sensor), estimator, loggers and Meshcat.

The builders of :mod:`~drake_mlmpc.diagrams.nominal` and
:mod:`~drake_mlmpc.diagrams.adaptive` put a planner and a position controller on top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
from pydrake.geometry import (Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba,
                              SceneGraph)
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from ..model.params import (IDEAL_VEHICLE, STATE_DELAY_STEP, FaultParams, QuadrotorParams,
                            VehicleModel)
from ..systems.actuators import Imu, RotorActuators, StateDelay, StatePredictor
from ..scenario.scenario import Scenario
from ..systems.attitude import GeometricAttitudeController
from ..systems.disturbance import WindGroundEffectSource, check_disturbance_source
from ..systems.faults import SampleCounter, StateSensor
from ..systems.plant import QuadrotorPlant
from ..systems.references import Figure8Reference, MovingPlatform, ReferenceSource
from ..systems.tracking import TrackingController
from ..systems.visualization import PlanVisualizer, QuadrotorGeometry
from ..scenario.truths import make_source
from ..core.moved import module_getattr as _module_getattr

#: A builder's ``disturbance`` argument: a callable scenario -> LeafSystem meeting the port
#: contract of :mod:`drake_mlmpc.systems.disturbance`.
DisturbanceFactory = Callable[[Scenario], LeafSystem]


@dataclass
class BuiltDiagram:
    """A built diagram and the handles a caller needs.

    Fields:
        diagram: the Diagram; its systems are named "plant", "disturbance",
            "reference", "planner", "attitude", "state_logger", "reference_logger",
            "stats_logger", "force_logger" (and "tracking" or "cbac", "estimator",
            "sensor" with sensor noise, "geometry", "plan_visualizer" with Meshcat).
        scenario: the scenario it was built from.
        state_logger, reference_logger: VectorLogSinks of the plant state and the
            reference x_r(t).
        stats_logger: a VectorLogSink of the planner's solver_stats (None: the diagram
            has no planner, and the run reports no solve).
        force_logger: the true disturbance force (the "disturbance" system's output).
        estimate_logger: with an estimator, its disturbance_estimate phi a_hat.
        loggers: further named VectorLogSinks (e.g. "desired_state", "adaptation",
            "covariance"); :func:`~drake_mlmpc.flight.simulation.simulate` returns their data.
        tube: the position tube the planner claims, a callable (offsets [s], a_hat, P)
            -> e_bar [m] (None: the planner claims none).
        tubes: {name: tube} scored on the run besides the flown one (e.g. "heuristic"
            and "calibrated" for the ML-MPC), see :func:`~drake_mlmpc.flight.runner.run_metrics`.
    """

    diagram: Diagram
    scenario: Scenario
    state_logger: VectorLogSink
    reference_logger: VectorLogSink
    stats_logger: Optional[VectorLogSink]
    force_logger: Optional[VectorLogSink] = None
    estimate_logger: Optional[VectorLogSink] = None
    loggers: dict = field(default_factory=dict)
    tube: Optional[Callable] = None
    tubes: dict = field(default_factory=dict)

    def system(self, name: str):
        return self.diagram.GetSubsystemByName(name)


def add_reference(builder: DiagramBuilder, scenario: Scenario) -> ReferenceSource:
    if scenario.is_landing:
        ref = builder.AddSystem(MovingPlatform(scenario.reference, scenario.mpc))
    else:
        ref = builder.AddSystem(Figure8Reference(scenario.reference, scenario.mpc))
    ref.set_name("reference")
    return ref


def make_disturbance(scenario: Scenario, disturbance: Optional[DisturbanceFactory] = None):
    """The disturbance source for ``scenario``: ``disturbance(scenario)``, or with None the
    source of the scenario's truth (:func:`~drake_mlmpc.scenario.truths.make_source`); checked
    against the port contract either way."""
    if disturbance is None:
        return make_source(scenario)
    if not callable(disturbance):
        raise TypeError(f"disturbance must be a callable scenario -> LeafSystem, got "
                        f"{type(disturbance).__name__}: {disturbance!r}")
    system = disturbance(scenario)
    check_disturbance_source(system)
    return system


@dataclass(frozen=True)
class Viewer:
    """Where and how a diagram is drawn in Meshcat.

    Fields:
        meshcat: the Meshcat instance.
        label: the name its vehicle, plan and paths are drawn under
            (``visualizer/<label>``, ``/drake/mlmpc/<label>``), e.g. the configuration's.
        colour: the vehicle's hub and arms, as "#rrggbb" (e.g. the configuration's
            colour in the plots).
    """

    meshcat: Meshcat
    label: str = "vehicle"
    colour: str = "#26262e"

    def __post_init__(self):
        if not (isinstance(self.colour, str) and len(self.colour) == 7
                and self.colour.startswith("#")):
            raise ValueError(f"colour must be '#rrggbb', got {self.colour!r}")

    @property
    def rgba(self) -> Rgba:
        return Rgba(*[int(self.colour[i:i + 2], 16) / 255 for i in (1, 3, 5)], 1.0)


def as_viewer(meshcat) -> Optional[Viewer]:
    """``meshcat`` as a :class:`Viewer`: a Viewer as it is, a bare Meshcat with the default
    label and colour, None as None."""
    if meshcat is None or isinstance(meshcat, Viewer):
        return meshcat
    return Viewer(meshcat)


@dataclass
class Vehicle:
    """The flying part of every configuration: plant, disturbance source, position
    feedback and attitude loop, wired together. ``measured`` is the output port the
    controllers read the state from: the plant's, or a noisy "sensor"'s (delayed on a
    realistic vehicle), and ``applied`` the thrust and torque in step with it (the attitude
    loop's command on the ideal vehicle; the rotors' thrust, delayed as the state is, on a
    realistic one); a realistic vehicle also has its ``rotors`` (output ``thrust_torque``:
    what they give, ``rotor_thrusts``) and its ``imu`` (output ``imu``)."""

    plant: QuadrotorPlant
    disturbance: LeafSystem
    tracking: Optional[TrackingController]
    attitude: GeometricAttitudeController
    measured: object = None
    rotors: Optional[LeafSystem] = None
    imu: Optional[LeafSystem] = None
    applied: object = None


def add_plant_loop(builder: DiagramBuilder, believed: QuadrotorParams, disturbance: LeafSystem,
                   attitude_gains, surface_state=None, faults: FaultParams = FaultParams(),
                   simulated: Optional[QuadrotorParams] = None,
                   vehicle: VehicleModel = IDEAL_VEHICLE, start_state=None) -> Vehicle:
    """Adds the plant ("plant", simulating ``simulated``, default ``believed``), the
    ``disturbance`` source ("disturbance", wired by the contract of
    :mod:`drake_mlmpc.systems.disturbance`), the attitude loop ("attitude", tuned for
    ``believed``) and the count of samples at which it saturated ("saturation_counter",
    100 Hz); with a noisy ``faults``, a StateSensor ("sensor") between the plant and every
    controller. The attitude loop's ``attitude_command`` input is left for the caller's
    position controller (``Vehicle.tracking`` is None). ``vehicle`` defaults to the ideal
    one (D_meta's; :func:`add_scenario_vehicle` passes the scenario's). A ``realistic`` one puts its
    rotors ("rotors": the mixer, each rotor's lag and limits) between the attitude loop and
    the plant, adds its IMU ("imu") and delays the state the position controllers read
    ("state_delay"; the attitude loop reads it at once, as a rate loop reads its gyro), and
    the rotors' thrust with it ("applied_delay", ``Vehicle.applied``); the delays start
    holding ``start_state`` (default: at rest at the origin) and hover thrust."""
    plant = builder.AddSystem(QuadrotorPlant(believed if simulated is None else simulated))
    plant.set_name("plant")
    measured = plant.get_output_port()
    if faults.noisy:
        sensor = builder.AddSystem(StateSensor(faults))
        sensor.set_name("sensor")
        builder.Connect(plant.get_output_port(), sensor.GetInputPort("state"))
        measured = sensor.GetOutputPort("measured_state")
    dist = builder.AddSystem(disturbance)
    dist.set_name("disturbance")
    attitude = builder.AddSystem(GeometricAttitudeController(believed, attitude_gains))
    attitude.set_name("attitude")
    builder.Connect(plant.get_output_port(), dist.GetInputPort("state"))
    builder.Connect(dist.GetOutputPort("disturbance_force"), plant.GetInputPort("disturbance_force"))
    if surface_state is not None and dist.HasInputPort("surface_state"):
        builder.Connect(surface_state, dist.GetInputPort("surface_state"))
    applied, rotors, imu = attitude.GetOutputPort("thrust_torque"), None, None
    if vehicle.realistic:
        simulated = believed if simulated is None else simulated
        rotors = builder.AddSystem(RotorActuators(simulated, vehicle.rotors))
        rotors.set_name("rotors")
        builder.Connect(applied, rotors.GetInputPort("command"))
        applied = rotors.GetOutputPort("thrust_torque")
        imu = add_imu(builder, simulated, vehicle.imu, faults.seed, plant, dist, applied)
    # The attitude loop reads its state at once (a flight stack's rate loop runs on the gyro);
    # the position controllers read it late on a realistic vehicle (the estimator's output).
    builder.Connect(measured, attitude.GetInputPort("state"))
    # What the position controllers read as applied is in step with the state they read: on
    # a realistic vehicle the rotors' thrust, delayed as the state is.
    in_step = applied
    if vehicle.realistic:
        steps = int(round(vehicle.state_delay / STATE_DELAY_STEP))
        if steps:
            delay = builder.AddSystem(StateDelay(STATE_DELAY_STEP, steps, 12, start_state))
            delay.set_name("state_delay")
            builder.Connect(measured, delay.get_input_port())
            measured = delay.get_output_port()
            if vehicle.state_prediction:  # the late state carried to now, with the IMU
                if not math.isclose(1.0 / vehicle.imu.rate, STATE_DELAY_STEP):
                    raise ValueError(f"state_prediction needs the IMU at {1 / STATE_DELAY_STEP:g}"
                                     f" Hz (the state delay's step), got {vehicle.imu.rate:g} Hz")
                predictor = builder.AddSystem(StatePredictor(STATE_DELAY_STEP, steps,
                                                             believed.gravity))
                predictor.set_name("state_predictor")
                builder.Connect(measured, predictor.GetInputPort("delayed_state"))
                builder.Connect(imu.GetOutputPort("imu"), predictor.GetInputPort("imu"))
                measured = predictor.GetOutputPort("predicted_state")
            else:
                hover = np.array([simulated.mass * simulated.gravity, 0.0, 0.0, 0.0])
                delay = builder.AddSystem(StateDelay(STATE_DELAY_STEP, steps, 4, hover))
                delay.set_name("applied_delay")
                builder.Connect(applied, delay.get_input_port())
                in_step = delay.get_output_port()
    builder.Connect(applied, plant.GetInputPort("thrust_torque"))
    if dist.HasInputPort("thrust_torque"):
        builder.Connect(applied, dist.GetInputPort("thrust_torque"))
    counter = builder.AddSystem(SampleCounter(0.01))
    counter.set_name("saturation_counter")
    builder.Connect(attitude.GetOutputPort("saturated"), counter.GetInputPort("flag"))
    return Vehicle(plant, dist, None, attitude, measured, rotors, imu, in_step)


def add_imu(builder: DiagramBuilder, simulated: QuadrotorParams, imu_params, seed: int, plant,
            disturbance, applied) -> Imu:
    """Adds an IMU ("imu") of ``imu_params`` on the vehicle ``simulated``: it reads the
    ``plant``'s state, the ``applied`` thrust and torque (an output port) and the
    ``disturbance`` source's force."""
    imu = builder.AddSystem(Imu(simulated, imu_params, seed))
    imu.set_name("imu")
    builder.Connect(plant.get_output_port(), imu.GetInputPort("state"))
    builder.Connect(applied, imu.GetInputPort("thrust_torque"))
    builder.Connect(disturbance.GetOutputPort("disturbance_force"),
                    imu.GetInputPort("disturbance_force"))
    return imu


def rotor_thrust(vehicle: Vehicle):
    """The output port of the thrust and torque acting now: the rotors' on a realistic
    vehicle, the attitude loop's command on the ideal one (not delayed with the state)."""
    return (vehicle.rotors.GetOutputPort("thrust_torque") if vehicle.rotors is not None
            else vehicle.attitude.GetOutputPort("thrust_torque"))


def vehicle_imu(builder: DiagramBuilder, scenario: Scenario, vehicle: Vehicle) -> Imu:
    """The vehicle's IMU; on a vehicle without one (the ideal one), an IMU of
    ``scenario.vehicle.imu`` is added (and kept as ``vehicle.imu``), reading the commanded
    thrust as applied."""
    if vehicle.imu is None:
        vehicle.imu = add_imu(builder, scenario.simulated_quadrotor, scenario.vehicle.imu,
                              scenario.faults.seed, vehicle.plant, vehicle.disturbance,
                              rotor_thrust(vehicle))
    return vehicle.imu


def add_tracking(builder: DiagramBuilder, vehicle: Vehicle, believed: QuadrotorParams,
                 tracking_gains, desired_state, desired_input) -> Vehicle:
    """Adds the nominal configuration's position feedback ("tracking") on ``vehicle``,
    driven by the output ports ``desired_state`` and ``desired_input``."""
    tracking = builder.AddSystem(TrackingController(believed, tracking_gains))
    tracking.set_name("tracking")
    builder.Connect(vehicle.measured, tracking.GetInputPort("state"))
    builder.Connect(desired_state, tracking.GetInputPort("desired_state"))
    builder.Connect(desired_input, tracking.GetInputPort("desired_input"))
    builder.Connect(tracking.get_output_port(), vehicle.attitude.GetInputPort("attitude_command"))
    vehicle.tracking = tracking
    return vehicle


def add_vehicle(builder: DiagramBuilder, params, wind, aero, ground_effect, tracking_gains,
                attitude_gains, desired_state, desired_input, surface_state=None,
                faults: FaultParams = FaultParams()) -> Vehicle:
    """:func:`add_plant_loop` with the built-in wind and ground-effect source, plus the
    position feedback of :func:`add_tracking`: the stack that flies D_meta's segments
    (one vehicle, believed and simulated alike). ``surface_state``: the output port of the
    surface under the vehicle (None: ground)."""
    vehicle = add_plant_loop(builder, params,
                             WindGroundEffectSource(params, wind, aero, ground_effect),
                             attitude_gains, surface_state, faults)
    return add_tracking(builder, vehicle, params, tracking_gains, desired_state, desired_input)


def add_scenario_vehicle(builder: DiagramBuilder, scenario: Scenario, surface_state=None,
                         disturbance: Optional[DisturbanceFactory] = None) -> Vehicle:
    """:func:`add_plant_loop` for ``scenario``: its believed and true vehicle, its faults,
    :func:`make_disturbance`'s source and its vehicle model (``scenario.vehicle``)."""
    return add_plant_loop(builder, scenario.quadrotor, make_disturbance(scenario, disturbance),
                          scenario.attitude, surface_state, scenario.faults,
                          scenario.simulated_quadrotor, scenario.vehicle,
                          scenario.start_state())


def add_visualization(builder: DiagramBuilder, scenario: Scenario, meshcat, plant,
                      planner=None, reference=None) -> None:
    """Draws the vehicle, the reference, the plan (and its tube; none without a
    ``planner``) and the static scene in ``meshcat`` (a :class:`Viewer`, or a bare Meshcat:
    label "vehicle"). ``reference``: the reference system, whose ``surface_state`` a
    landing's platform is drawn from."""
    viewer = as_viewer(meshcat)
    meshcat, label = viewer.meshcat, viewer.label
    scene_graph = builder.AddSystem(SceneGraph())
    scene_graph.set_name("scene_graph")
    # A landing surface wider than the ground drawn (8 m) is the ground itself.
    platform = (scenario.reference.radius
                if scenario.is_landing and scenario.reference.radius < GROUND_HALF_WIDTH else None)
    geometry = builder.AddSystem(QuadrotorGeometry(scene_graph, scenario.simulated_quadrotor,
                                                   platform, viewer.rgba))
    geometry.set_name("geometry")
    builder.Connect(plant.get_output_port(), geometry.GetInputPort("state"))
    if scenario.is_landing:
        builder.Connect(reference.GetOutputPort("surface_state"),
                        geometry.GetInputPort("surface_state"))
    builder.Connect(geometry.get_output_port(), scene_graph.get_source_pose_port(geometry.source_id))
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                   MeshcatVisualizerParams(publish_period=0.04,
                                                           prefix=f"visualizer/{label}"))
    meshcat.SetCameraPose(*camera_pose(scenario))
    times = np.linspace(0.0, scenario.duration, 400)
    points = scenario.reference.sample(times)[:, 0:3].T
    draw_static_scene(meshcat, scenario)
    if planner is None:  # the reference alone, drawn once as PlanVisualizer draws it
        meshcat.SetLine(f"/drake/mlmpc/{label}/reference", points, 2.0, Rgba(0.1, 0.6, 0.1, 1.0))
        return
    vis = builder.AddSystem(PlanVisualizer(meshcat, scenario.mpc.horizon, scenario.mpc.period,
                                           points, prefix=f"/drake/mlmpc/{label}"))
    vis.set_name("plan_visualizer")
    builder.Connect(planner.GetOutputPort("plan"), vis.GetInputPort("plan"))
    if planner.HasOutputPort("tube_margins"):
        builder.Connect(planner.GetOutputPort("tube_margins"), vis.GetInputPort("tube_margins"))


#: Half the side of the ground drawn in Meshcat [m] (QuadrotorGeometry's 8 m square).
GROUND_HALF_WIDTH = 4.0


def camera_pose(scenario: Scenario):
    """(camera position, target) [m] of the replay's opening view: oblique, from the side
    the wind comes from and above, so that the crosswind's drift, an obstacle course's
    detour and the wind arrow are across the line of sight, not along it."""
    times = np.linspace(0.0, scenario.duration, 50)
    points = scenario.reference.sample(times)[:, 0:3]
    target = 0.5 * (points.min(axis=0) + points.max(axis=0))
    span = max(float(np.ptp(points, axis=0).max()), 2.0)
    from ..model.forces import wind_velocity
    w = wind_velocity(scenario.wind, scenario.duration)
    upwind = -w[0:2] / np.linalg.norm(w[0:2]) if np.linalg.norm(w[0:2]) > 0 else np.array(
        [0.0, -1.0])
    side = np.array([upwind[1], -upwind[0]])  # across the wind
    offset = 1.4 * span * (0.8 * upwind + 0.6 * side)
    camera = target + np.array([offset[0], offset[1], 0.9 * span])
    return camera, target


def draw_static_scene(meshcat: Meshcat, scenario: Scenario) -> None:
    """Obstacles (red, translucent), each with the shell of the body's collision radius
    around it (faint: where the vehicle's centre may not go), and a wind arrow (blue,
    0.1 m per m/s) in Meshcat, the arrow ending beside the vehicle's start so that it
    reads as the wind it flies in."""
    from pydrake.geometry import Cylinder, Rgba, Sphere
    from pydrake.math import RigidTransform
    from ..model.forces import wind_velocity
    for i, o in enumerate(scenario.obstacles):
        shape = Sphere(o.radius) if o.kind == "sphere" else Cylinder(o.radius, 3.0)
        centre = np.array(o.centre) if o.kind == "sphere" else np.array([*o.centre[:2], 1.5])
        path = f"/drake/mlmpc/obstacles/{i}"
        meshcat.SetObject(path, shape, Rgba(0.85, 0.2, 0.2, 0.5))
        meshcat.SetTransform(path, RigidTransform(centre))
        grown = o.grown_radius(scenario.simulated_quadrotor.body_radius)
        if grown > o.radius:
            shell = Sphere(grown) if o.kind == "sphere" else Cylinder(grown, 3.0)
            meshcat.SetObject(f"{path}/grown_by_body", shell, Rgba(0.85, 0.2, 0.2, 0.12))
    w = wind_velocity(scenario.wind, scenario.duration)
    if np.linalg.norm(w) > 0:
        start = np.asarray(scenario.start_state()[0:3], dtype=float)
        head = start + np.array([0.0, 0.0, 0.4])
        tail = head - 0.1 * w
        blue = Rgba(0.1, 0.3, 0.9, 1.0)
        meshcat.SetLine("/drake/mlmpc/wind", np.column_stack([tail, head]), 6.0, blue)
        meshcat.SetObject("/drake/mlmpc/wind_head", Sphere(0.05), blue)
        meshcat.SetTransform("/drake/mlmpc/wind_head", RigidTransform(head))


def add_loggers(builder: DiagramBuilder, scenario: Scenario, vehicle: Vehicle, reference,
                planner=None):
    """Loggers of the plant state, the reference, the planner's solver_stats and the true
    disturbance force; returns them in :class:`BuiltDiagram`'s order (the stats logger None
    for a diagram without a ``planner``)."""
    loggers = []
    for name, port, period in (
            ("state_logger", vehicle.plant.get_output_port(), scenario.log_period),
            ("reference_logger", reference.GetOutputPort("reference"), scenario.log_period),
            ("stats_logger", None if planner is None else planner.GetOutputPort("solver_stats"),
             scenario.mpc.period),
            ("force_logger", vehicle.disturbance.GetOutputPort("disturbance_force"),
             scenario.log_period)):
        if port is None:
            loggers.append(None)
            continue
        logger = LogVectorOutput(port, builder, period)
        logger.set_name(name)
        loggers.append(logger)
    return loggers


def add_estimator(builder: DiagramBuilder, scenario: Scenario, basis, vehicle: Vehicle,
                  reference, desired=None, metric=None):
    """Adds an AdaptiveEstimator ("estimator", believing ``scenario.quadrotor``) fed by the
    vehicle's measured state, the applied input and the surface (and ``desired``, an x_d
    output port, for the tracking term with ``metric``); where ``scenario.estimator``
    reads the IMU (:meth:`~drake_mlmpc.model.params.EstimatorParams.reads_imu`), its y is
    an ImuForceMeasurement's ("force_measurement") of the vehicle's IMU and its rotors'
    thrust (on a vehicle without an IMU, one is added that reads the commanded thrust).
    Returns the estimator with a logger of its estimate."""
    from ..systems.estimator import AdaptiveEstimator, ImuForceMeasurement
    est = builder.AddSystem(AdaptiveEstimator(basis, scenario.quadrotor, scenario.estimator,
                                              metric=metric))
    est.set_name("estimator")
    builder.Connect(vehicle.measured, est.GetInputPort("state"))
    builder.Connect(vehicle.applied, est.GetInputPort("thrust_torque"))
    if scenario.estimator.reads_imu(vehicle.imu is not None):
        imu = vehicle_imu(builder, scenario, vehicle)
        force = builder.AddSystem(ImuForceMeasurement(
            scenario.quadrotor, scenario.estimator.imu_cutoff, scenario.vehicle.imu.rate))
        force.set_name("force_measurement")
        builder.Connect(imu.GetOutputPort("imu"), force.GetInputPort("imu"))
        builder.Connect(rotor_thrust(vehicle), force.GetInputPort("applied"))
        builder.Connect(vehicle.measured, force.GetInputPort("state"))
        builder.Connect(force.GetOutputPort("measured_force"), est.GetInputPort("measured_force"))
    if scenario.is_landing:
        builder.Connect(reference.GetOutputPort("surface_state"), est.GetInputPort("surface_state"))
    if desired is not None:
        builder.Connect(desired, est.GetInputPort("desired_state"))
    estimate_logger = LogVectorOutput(est.GetOutputPort("disturbance_estimate"), builder,
                                      scenario.log_period)
    estimate_logger.set_name("estimate_logger")
    return est, estimate_logger


def check_scenario(scenario) -> None:
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")


# Names this module held before 0.10 (or 0.5) import from their new places, with a warning.
__getattr__ = _module_getattr(__name__)
