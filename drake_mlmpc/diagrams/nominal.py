"""The paper's "nominal MPC" configuration (configuration 1), wired as a Drake diagram."""

from __future__ import annotations

from typing import Optional

from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..planner.problem import MpcProblem
from ..scenario.scenario import Scenario
from ..systems.mpc import NominalMpc
from .wiring import (BuiltDiagram, DisturbanceFactory, add_estimator, add_loggers, add_reference,
                     add_scenario_vehicle, add_tracking, add_visualization, check_scenario)


def build_nominal_mpc(scenario: Scenario, meshcat: Optional[Meshcat] = None,
                      estimator_basis=None, obstacles=None,
                      disturbance: Optional[DisturbanceFactory] = None) -> BuiltDiagram:
    """Builds the nominal configuration: reference -> NominalMpc -> position PD ->
    geometric attitude loop -> plant, with the disturbance source acting on the plant;
    logs the plan's desired_state besides what every configuration logs.
    ``meshcat``: draw the vehicle, the reference and the plan.
    ``estimator_basis``: also run an AdaptiveEstimator with this learned basis
    (it observes only; the nominal controllers do not use its estimate).
    ``obstacles``: kept out of the plan without inflation (the nominal planner has no tube).
    ``disturbance``: a callable scenario -> LeafSystem in place of the built-in wind and
    ground-effect source (the port contract is :mod:`drake_mlmpc.systems.disturbance`'s)."""
    check_scenario(scenario)
    obstacles = scenario.obstacles if obstacles is None else tuple(obstacles)
    builder = DiagramBuilder()
    reference = add_reference(builder, scenario)
    planner = builder.AddSystem(NominalMpc(
        scenario.quadrotor, scenario.mpc,
        MpcProblem(scenario.quadrotor, scenario.mpc, None, obstacles) if obstacles else None,
        scenario.faults))
    planner.set_name("planner")
    surface = reference.GetOutputPort("surface_state") if scenario.is_landing else None
    vehicle = add_scenario_vehicle(builder, scenario, surface, disturbance)
    add_tracking(builder, vehicle, scenario.quadrotor, scenario.tracking,
                 planner.GetOutputPort("desired_state"), planner.GetOutputPort("desired_input"))
    if scenario.tracking.has_integral:
        builder.Connect(reference.GetOutputPort("reference"),
                        vehicle.tracking.GetInputPort("reference"))
    builder.Connect(vehicle.measured, planner.GetInputPort("state"))
    builder.Connect(reference.GetOutputPort("reference_horizon"),
                    planner.GetInputPort("reference_horizon"))
    loggers = add_loggers(builder, scenario, vehicle, reference, planner)
    desired = LogVectorOutput(planner.GetOutputPort("desired_state"), builder, scenario.log_period)
    desired.set_name("desired_state_logger")
    estimate_logger = None
    if estimator_basis is not None:
        _, estimate_logger = add_estimator(builder, scenario, estimator_basis, vehicle, reference)
    if meshcat is not None:
        add_visualization(builder, scenario, meshcat, vehicle.plant, planner, reference)
    diagram = builder.Build()
    diagram.set_name(f"nominal:{scenario.name}")
    return BuiltDiagram(diagram, scenario, *loggers, estimate_logger, {"desired_state": desired})
