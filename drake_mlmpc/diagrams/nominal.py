"""The paper's "nominal MPC" configuration, wired as a Drake diagram."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from ..params import FaultParams
from ..planning import MpcProblem
from ..scenarios import Scenario
from ..systems.attitude import GeometricAttitudeController
from ..systems.disturbance import WindGroundEffectSource
from ..systems.faults import SampleCounter, StateSensor
from ..systems.mpc import NominalMpc
from ..systems.plant import QuadrotorPlant
from ..systems.references import Figure8Reference, MovingPlatform, ReferenceSource
from ..systems.tracking import TrackingController
from ..systems.visualization import PlanVisualizer, QuadrotorGeometry


@dataclass
class BuiltDiagram:
    """A built diagram and the handles a caller needs.

    Fields:
        diagram: the Diagram; its systems are named "plant", "disturbance",
            "reference", "planner", "tracking", "attitude", "state_logger",
            "reference_logger", "stats_logger" (and "geometry", "plan_visualizer"
            with Meshcat).
        scenario: the scenario it was built from.
        state_logger, reference_logger, stats_logger: VectorLogSinks of the
            plant state, the reference x_r(t) and the planner's solver_stats.
        force_logger, estimate_logger: with an estimator, the true disturbance
            force and the estimator's disturbance_estimate.
        loggers: further named VectorLogSinks (e.g. "desired_state", "adaptation",
            "covariance"); :func:`~drake_mlmpc.simulation.simulate` returns their data.
    """

    diagram: Diagram
    scenario: Scenario
    state_logger: VectorLogSink
    reference_logger: VectorLogSink
    stats_logger: VectorLogSink
    force_logger: Optional[VectorLogSink] = None
    estimate_logger: Optional[VectorLogSink] = None
    loggers: dict = field(default_factory=dict)

    def system(self, name: str):
        return self.diagram.GetSubsystemByName(name)


def add_reference(builder: DiagramBuilder, scenario: Scenario) -> ReferenceSource:
    if scenario.is_landing:
        ref = builder.AddSystem(MovingPlatform(scenario.reference, scenario.mpc))
    else:
        ref = builder.AddSystem(Figure8Reference(scenario.reference, scenario.mpc))
    ref.set_name("reference")
    return ref


@dataclass
class Vehicle:
    """The flying part of every configuration: plant, disturbance source, position
    feedback and attitude loop, wired together. ``measured`` is the output port the
    controllers read the state from: the plant's, or a noisy "sensor"'s."""

    plant: QuadrotorPlant
    disturbance: WindGroundEffectSource
    tracking: TrackingController
    attitude: GeometricAttitudeController
    measured: object = None


def add_plant_loop(builder: DiagramBuilder, params, wind, aero, ground_effect, attitude_gains,
                   surface_state=None, faults: FaultParams = FaultParams()) -> Vehicle:
    """Adds plant ("plant"), wind and ground-effect source ("disturbance"), attitude loop
    ("attitude") and the count of samples at which it saturated ("saturation_counter",
    100 Hz); with a noisy ``faults``, a StateSensor ("sensor") between the plant and every
    controller. The attitude loop's ``attitude_command`` input is left for the caller's
    position controller (``Vehicle.tracking`` is None)."""
    plant = builder.AddSystem(QuadrotorPlant(params))
    plant.set_name("plant")
    measured = plant.get_output_port()
    if faults.noisy:
        sensor = builder.AddSystem(StateSensor(faults))
        sensor.set_name("sensor")
        builder.Connect(plant.get_output_port(), sensor.GetInputPort("state"))
        measured = sensor.GetOutputPort("measured_state")
    dist = builder.AddSystem(WindGroundEffectSource(params, wind, aero, ground_effect))
    dist.set_name("disturbance")
    attitude = builder.AddSystem(GeometricAttitudeController(params, attitude_gains))
    attitude.set_name("attitude")
    builder.Connect(plant.get_output_port(), dist.GetInputPort("state"))
    builder.Connect(dist.GetOutputPort("disturbance_force"), plant.GetInputPort("disturbance_force"))
    if surface_state is not None:
        builder.Connect(surface_state, dist.GetInputPort("surface_state"))
    builder.Connect(measured, attitude.GetInputPort("state"))
    builder.Connect(attitude.GetOutputPort("thrust_torque"), plant.GetInputPort("thrust_torque"))
    builder.Connect(attitude.GetOutputPort("thrust_torque"), dist.GetInputPort("thrust_torque"))
    counter = builder.AddSystem(SampleCounter(0.01))
    counter.set_name("saturation_counter")
    builder.Connect(attitude.GetOutputPort("saturated"), counter.GetInputPort("flag"))
    return Vehicle(plant, dist, None, attitude, measured)


def add_vehicle(builder: DiagramBuilder, params, wind, aero, ground_effect, tracking_gains,
                attitude_gains, desired_state, desired_input, surface_state=None,
                faults: FaultParams = FaultParams()) -> Vehicle:
    """:func:`add_plant_loop` plus the position feedback ("tracking") of the nominal
    configuration, driven by the output ports ``desired_state`` and ``desired_input``;
    ``surface_state``: the output port of the surface under the vehicle (None: ground)."""
    vehicle = add_plant_loop(builder, params, wind, aero, ground_effect, attitude_gains,
                             surface_state, faults)
    tracking = builder.AddSystem(TrackingController(params, tracking_gains))
    tracking.set_name("tracking")
    builder.Connect(vehicle.measured, tracking.GetInputPort("state"))
    builder.Connect(desired_state, tracking.GetInputPort("desired_state"))
    builder.Connect(desired_input, tracking.GetInputPort("desired_input"))
    builder.Connect(tracking.get_output_port(), vehicle.attitude.GetInputPort("attitude_command"))
    vehicle.tracking = tracking
    return vehicle


def add_visualization(builder: DiagramBuilder, scenario: Scenario, meshcat: Meshcat,
                      plant, planner, reference) -> None:
    scene_graph = builder.AddSystem(SceneGraph())
    scene_graph.set_name("scene_graph")
    geometry = builder.AddSystem(QuadrotorGeometry(
        scene_graph, scenario.quadrotor,
        scenario.reference.radius if scenario.is_landing else None))
    geometry.set_name("geometry")
    builder.Connect(plant.get_output_port(), geometry.GetInputPort("state"))
    if scenario.is_landing:
        builder.Connect(reference.GetOutputPort("surface_state"),
                        geometry.GetInputPort("surface_state"))
    builder.Connect(geometry.get_output_port(), scene_graph.get_source_pose_port(geometry.source_id))
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                   MeshcatVisualizerParams(publish_period=0.04))
    times = np.linspace(0.0, scenario.duration, 400)
    points = scenario.reference.sample(times)[:, 0:3].T
    vis = builder.AddSystem(PlanVisualizer(meshcat, scenario.mpc.horizon, scenario.mpc.period,
                                           points))
    vis.set_name("plan_visualizer")
    draw_static_scene(meshcat, scenario)
    builder.Connect(planner.GetOutputPort("plan"), vis.GetInputPort("plan"))


def draw_static_scene(meshcat: Meshcat, scenario: Scenario) -> None:
    """Obstacles (red, translucent) and a wind arrow (blue line, 0.1 m per m/s) in Meshcat."""
    from pydrake.geometry import Cylinder, Rgba, Sphere
    from pydrake.math import RigidTransform
    from ..disturbances import wind_velocity
    for i, o in enumerate(scenario.obstacles):
        shape = Sphere(o.radius) if o.kind == "sphere" else Cylinder(o.radius, 3.0)
        centre = np.array(o.centre) if o.kind == "sphere" else np.array([*o.centre[:2], 1.5])
        path = f"/drake/mlmpc/obstacles/{i}"
        meshcat.SetObject(path, shape, Rgba(0.85, 0.2, 0.2, 0.5))
        meshcat.SetTransform(path, RigidTransform(centre))
    w = wind_velocity(scenario.wind, scenario.duration)
    if np.linalg.norm(w) > 0:
        tail = np.array([0.0, -1.5, 1.8])
        meshcat.SetLine("/drake/mlmpc/wind", np.column_stack([tail, tail + 0.1 * w]), 4.0,
                        Rgba(0.1, 0.3, 0.9, 1.0))


def add_loggers(builder: DiagramBuilder, scenario: Scenario, plant, reference, planner):
    state_logger = LogVectorOutput(plant.get_output_port(), builder, scenario.log_period)
    state_logger.set_name("state_logger")
    reference_logger = LogVectorOutput(reference.GetOutputPort("reference"), builder,
                                       scenario.log_period)
    reference_logger.set_name("reference_logger")
    stats_logger = LogVectorOutput(planner.GetOutputPort("solver_stats"), builder,
                                   scenario.mpc.period)
    stats_logger.set_name("stats_logger")
    return state_logger, reference_logger, stats_logger


def add_estimator(builder: DiagramBuilder, scenario: Scenario, basis, measured, attitude,
                  reference, dist, desired=None, metric=None):
    """Adds an AdaptiveEstimator ("estimator") fed by the ``measured`` state (an output
    port), the applied input and the surface (and ``desired``, an x_d output port, for the
    tracking term with ``metric``); returns it with loggers of the true force and of its
    estimate."""
    from ..systems.estimator import AdaptiveEstimator
    est = builder.AddSystem(AdaptiveEstimator(basis, scenario.quadrotor, scenario.estimator,
                                              metric=metric))
    est.set_name("estimator")
    builder.Connect(measured, est.GetInputPort("state"))
    builder.Connect(attitude.GetOutputPort("thrust_torque"), est.GetInputPort("thrust_torque"))
    if scenario.is_landing:
        builder.Connect(reference.GetOutputPort("surface_state"), est.GetInputPort("surface_state"))
    if desired is not None:
        builder.Connect(desired, est.GetInputPort("desired_state"))
    force_logger = LogVectorOutput(dist.GetOutputPort("disturbance_force"), builder,
                                   scenario.log_period)
    force_logger.set_name("force_logger")
    estimate_logger = LogVectorOutput(est.GetOutputPort("disturbance_estimate"), builder,
                                      scenario.log_period)
    estimate_logger.set_name("estimate_logger")
    return est, force_logger, estimate_logger


def build_nominal_mpc(scenario: Scenario, meshcat: Optional[Meshcat] = None,
                      estimator_basis=None, obstacles=None) -> BuiltDiagram:
    """Builds the nominal configuration: reference -> NominalMpc -> position PD ->
    geometric attitude loop -> plant, with the wind and ground-effect source
    acting on the plant. ``meshcat``: draw the vehicle, the reference and the plan.
    ``estimator_basis``: also run an AdaptiveEstimator with this learned basis
    (it observes only; the nominal controllers do not use its estimate).
    ``obstacles``: kept out of the plan without inflation (the nominal planner has no tube)."""
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    obstacles = scenario.obstacles if obstacles is None else tuple(obstacles)
    builder = DiagramBuilder()
    reference = add_reference(builder, scenario)
    planner = builder.AddSystem(NominalMpc(
        scenario.quadrotor, scenario.mpc,
        MpcProblem(scenario.quadrotor, scenario.mpc, None, obstacles) if obstacles else None,
        scenario.faults))
    planner.set_name("planner")
    vehicle = add_vehicle(
        builder, scenario.quadrotor, scenario.wind, scenario.aero, scenario.ground_effect,
        scenario.tracking, scenario.attitude, planner.GetOutputPort("desired_state"),
        planner.GetOutputPort("desired_input"),
        reference.GetOutputPort("surface_state") if scenario.is_landing else None,
        scenario.faults)
    plant, dist, attitude = vehicle.plant, vehicle.disturbance, vehicle.attitude
    builder.Connect(vehicle.measured, planner.GetInputPort("state"))
    builder.Connect(reference.GetOutputPort("reference_horizon"),
                    planner.GetInputPort("reference_horizon"))
    loggers = add_loggers(builder, scenario, plant, reference, planner)
    extra = (None, None)
    if estimator_basis is not None:
        _, *extra = add_estimator(builder, scenario, estimator_basis, vehicle.measured, attitude,
                                  reference, dist)
    if meshcat is not None:
        add_visualization(builder, scenario, meshcat, plant, planner, reference)
    diagram = builder.Build()
    diagram.set_name(f"nominal_mpc:{scenario.name}")
    return BuiltDiagram(diagram, scenario, *loggers, *extra)
