"""The practitioners' position loops as configurations: INDI, which reads the IMU
(:class:`~drake_mlmpc.systems.indi.IndiPositionController`), and L1 adaptive augmentation
(:class:`~drake_mlmpc.systems.l1.L1PositionController`), each flying the reference itself
(``indi``, ``l1``: as they are flown on a trajectory planned offline) or the nominal
planner's plan (``indi-mpc``)."""

from __future__ import annotations

from typing import Optional

from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..planner.problem import MpcProblem
from ..scenario.scenario import Scenario
from ..model.params import IndiParams, L1Params
from ..systems.indi import IndiPositionController, ReferenceFeedForward
from ..systems.l1 import L1PositionController
from ..systems.mpc import NominalMpc
from .wiring import (BuiltDiagram, DisturbanceFactory, add_loggers, add_reference,
                     add_scenario_vehicle, add_visualization, check_scenario, rotor_thrust,
                     vehicle_imu)


def build_indi(scenario: Scenario, meshcat: Optional[Meshcat] = None,
               disturbance: Optional[DisturbanceFactory] = None,
               params: IndiParams = IndiParams(), planner: bool = True) -> BuiltDiagram:
    """The INDI loop (named "indi") on the nominal plan or the reference
    (:func:`build_position_loop`); it reads the vehicle's IMU ("imu"; on the ideal vehicle,
    which has none, an IMU of ``scenario.vehicle.imu`` is added, reading the commanded
    thrust as applied)."""
    return build_position_loop(
        scenario, "indi", IndiPositionController(scenario.quadrotor, params,
                                                 scenario.vehicle.imu.rate),
        True, meshcat, disturbance, planner)


def build_l1(scenario: Scenario, meshcat: Optional[Meshcat] = None,
             disturbance: Optional[DisturbanceFactory] = None,
             params: L1Params = L1Params(), planner: bool = True) -> BuiltDiagram:
    """The L1-augmented loop (named "l1") on the nominal plan or the reference
    (:func:`build_position_loop`)."""
    return build_position_loop(scenario, "l1", L1PositionController(scenario.quadrotor, params),
                               False, meshcat, disturbance, planner)


def build_position_loop(scenario: Scenario, name: str, loop, needs_imu: bool,
                        meshcat: Optional[Meshcat] = None,
                        disturbance: Optional[DisturbanceFactory] = None,
                        planner: bool = True) -> BuiltDiagram:
    """reference -> NominalMpc -> ``loop`` -> geometric attitude loop -> plant, or with
    ``planner=False`` reference -> ``loop`` (the reference's state and its acceleration as
    the plan, :class:`~drake_mlmpc.systems.indi.ReferenceFeedForward`); without a planner, a
    course with obstacles is refused (the reference crosses them).

    ``loop`` is a position loop with inputs state, desired_state, desired_input, applied
    (and imu, with ``needs_imu``) and the output attitude_command. The applied thrust is the
    rotors' on a realistic vehicle (their measured thrust), the attitude loop's command on
    the ideal one. Obstacles are kept out of the plan as the nominal configuration keeps
    them."""
    check_scenario(scenario)
    obstacles = scenario.obstacles
    if obstacles and not planner:
        raise ValueError(f"scenario {scenario.name!r} has obstacles, which the reference "
                         f"crosses: {name} on the reference cannot fly it (fly it on the "
                         f"nominal planner's plan)")
    builder = DiagramBuilder()
    reference = add_reference(builder, scenario)
    if planner:
        planner = builder.AddSystem(NominalMpc(
            scenario.quadrotor, scenario.mpc,
            MpcProblem(scenario.quadrotor, scenario.mpc, None, obstacles) if obstacles
            else None, scenario.faults))
        planner.set_name("planner")
        desired_state = planner.GetOutputPort("desired_state")
        desired_input = planner.GetOutputPort("desired_input")
    else:
        planner = None
        feed = builder.AddSystem(ReferenceFeedForward(scenario.quadrotor))
        feed.set_name("feed_forward")
        builder.Connect(reference.GetOutputPort("acceleration"), feed.GetInputPort("acceleration"))
        desired_state = reference.GetOutputPort("reference")
        desired_input = feed.GetOutputPort("desired_input")
    surface = reference.GetOutputPort("surface_state") if scenario.is_landing else None
    vehicle = add_scenario_vehicle(builder, scenario, surface, disturbance)
    applied = rotor_thrust(vehicle)
    imu = vehicle_imu(builder, scenario, vehicle) if needs_imu else None
    loop = builder.AddSystem(loop)
    loop.set_name(name)
    builder.Connect(vehicle.measured, loop.GetInputPort("state"))
    builder.Connect(desired_state, loop.GetInputPort("desired_state"))
    builder.Connect(desired_input, loop.GetInputPort("desired_input"))
    if needs_imu:
        builder.Connect(imu.GetOutputPort("imu"), loop.GetInputPort("imu"))
    # INDI pairs the thrust with the IMU (both of now); L1's predictor pairs it with the
    # state it reads (both as late).
    builder.Connect(applied if needs_imu else vehicle.applied, loop.GetInputPort("applied"))
    builder.Connect(loop.GetOutputPort("attitude_command"),
                    vehicle.attitude.GetInputPort("attitude_command"))
    if planner is not None:
        builder.Connect(vehicle.measured, planner.GetInputPort("state"))
        builder.Connect(reference.GetOutputPort("reference_horizon"),
                        planner.GetInputPort("reference_horizon"))
    loggers = add_loggers(builder, scenario, vehicle, reference, planner)
    desired = LogVectorOutput(desired_state, builder, scenario.log_period)
    desired.set_name("desired_state_logger")
    if meshcat is not None:
        add_visualization(builder, scenario, meshcat, vehicle.plant, planner, reference)
    diagram = builder.Build()
    diagram.set_name(f"{name}:{scenario.name}")
    return BuiltDiagram(diagram, scenario, *loggers, loggers={"desired_state": desired})
