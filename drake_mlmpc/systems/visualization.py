"""The vehicle's own geometry for SceneGraph, and Meshcat drawings of the reference and the plan.

No model is downloaded: the airframe is built from boxes and cylinders sized by
:class:`~drake_mlmpc.model.params.QuadrotorParams`.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (Box, Cylinder, FramePoseVector, GeometryFrame, GeometryInstance,
                              MakePhongIllustrationProperties, Meshcat, Rgba, SceneGraph, Sphere)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from ..model.dynamics import rotation
from ..model.params import QuadrotorParams
from ..planner.problem import Plan


def _add(scene_graph: SceneGraph, source_id, frame_id, name: str, shape, X, rgba) -> None:
    gid = scene_graph.RegisterGeometry(source_id, frame_id, GeometryInstance(X, shape, name))
    scene_graph.AssignRole(source_id, gid, MakePhongIllustrationProperties(rgba.rgba))


class QuadrotorGeometry(LeafSystem):
    """Registers the airframe (and the landing surface) with SceneGraph and poses them.

    .. pydrake_system::

        name: QuadrotorGeometry
        input_ports:
        - state
        - surface_state (optional)
        output_ports:
        - geometry_pose

    Ports:
        state (12): the vehicle's state.
        surface_state (6): landing platform position and velocity; unconnected:
            the platform (if any) stays at the origin.
        geometry_pose (FramePoseVector): poses for SceneGraph's source pose port.

    Args:
        scene_graph: the SceneGraph to register with.
        params: the vehicle, for the arm length and rotor radius.
        surface_radius: radius of a moving landing platform to draw, or None
            for the ground plane only.
        hub_rgba: the colour of the hub and the arms (e.g. its configuration's); None:
            dark grey.
    """

    def __init__(self, scene_graph: SceneGraph, params: QuadrotorParams = QuadrotorParams(),
                 surface_radius: Optional[float] = None, hub_rgba: Optional[Rgba] = None):
        super().__init__()
        self._source_id = scene_graph.RegisterSource("quadrotor_geometry")
        sid = self._source_id
        self._body_frame = scene_graph.RegisterFrame(sid, GeometryFrame("quadrotor"))
        L, r = params.arm_length, params.rotor_radius
        body = self._body_frame
        # The hub, the arms and a beacon above the rotors carry the vehicle's colour (its
        # configuration's in a replay of several), to tell the vehicles apart from any side.
        colour = hub_rgba if hub_rgba is not None else Rgba(0.15, 0.15, 0.18, 1.0)
        _add(scene_graph, sid, body, "hub", Box(0.16, 0.16, 0.07), RigidTransform(), colour)
        _add(scene_graph, sid, body, "beacon", Sphere(0.06), RigidTransform([0, 0, 0.1]), colour)
        for i, angle in enumerate((math.pi / 4, 3 * math.pi / 4)):
            X = RigidTransform(RotationMatrix.MakeZRotation(angle), [0, 0, 0])
            _add(scene_graph, sid, body, f"arm{i}", Box(2 * L, 0.04, 0.025), X, colour)
        colors = (Rgba(0.9, 0.2, 0.2, 0.6), Rgba(0.9, 0.2, 0.2, 0.6),
                  Rgba(0.2, 0.4, 0.9, 0.6), Rgba(0.2, 0.4, 0.9, 0.6))
        for i, angle in enumerate((math.pi / 4, -math.pi / 4, 3 * math.pi / 4, -3 * math.pi / 4)):
            position = [L * math.cos(angle), L * math.sin(angle), 0.03]
            _add(scene_graph, sid, body, f"rotor{i}", Cylinder(r, 0.008),
                 RigidTransform(position), colors[i])
        ground = scene_graph.RegisterAnchoredGeometry(
            sid, GeometryInstance(RigidTransform([0, 0, -0.005]), Box(8.0, 8.0, 0.01), "ground"))
        scene_graph.AssignRole(sid, ground, MakePhongIllustrationProperties(np.array([0.6, 0.65, 0.6, 1.0])))
        self._surface_frame = None
        if surface_radius is not None:
            self._surface_frame = scene_graph.RegisterFrame(sid, GeometryFrame("platform"))
            _add(scene_graph, sid, self._surface_frame, "platform",
                 Cylinder(surface_radius, 0.03), RigidTransform([0, 0, -0.015]),
                 Rgba(0.85, 0.6, 0.1, 1.0))
        self._state = self.DeclareVectorInputPort("state", 12)
        self._surface = self.DeclareVectorInputPort("surface_state", 6)
        self.DeclareAbstractOutputPort(
            "geometry_pose", lambda: AbstractValue.Make(FramePoseVector()), self._calc_pose)

    @property
    def source_id(self):
        return self._source_id

    def _calc_pose(self, context, output) -> None:
        x = self._state.Eval(context)
        poses = output.get_mutable_value()
        poses.clear()
        poses.set_value(self._body_frame,
                        RigidTransform(RotationMatrix(rotation(x[6:9])), x[0:3]))
        if self._surface_frame is not None:
            s = self._surface.Eval(context) if self._surface.HasValue(context) else np.zeros(6)
            poses.set_value(self._surface_frame, RigidTransform(s[0:3]))


class PlanVisualizer(LeafSystem):
    """Draws the planner's current plan in Meshcat (a line, and knot markers that a recording keeps).

    Publishes only: it changes nothing in the context.

    .. pydrake_system::

        name: PlanVisualizer
        input_ports:
        - plan
        - tube_margins (optional)

    Ports:
        plan (abstract :class:`~drake_mlmpc.planner.problem.Plan`): from the planner.
        tube_margins (N): the planner's tube e_bar_k [m] at knots 1..N, drawn as
            translucent spheres of that radius around the knots (recorded); unconnected
            or zero: no tube drawn.

    Args:
        meshcat: the Meshcat instance.
        horizon: number of plan steps N (N + 1 markers).
        period: publish period [s] (the planner's period).
        reference_points: optional (3, K) points of the reference, drawn once as a
            static line.
        prefix: Meshcat path prefix.
    """

    def __init__(self, meshcat: Meshcat, horizon: int, period: float,
                 reference_points: Optional[np.ndarray] = None, prefix: str = "/drake/mlmpc"):
        super().__init__()
        self._meshcat, self._prefix, self._count = meshcat, prefix, horizon + 1
        self._plan = self.DeclareAbstractInputPort("plan", AbstractValue.Make(
            Plan(0.0, 0.1, np.zeros((horizon + 1, 9)), np.zeros((horizon, 4)))))
        if reference_points is not None:
            meshcat.SetLine(f"{prefix}/reference", np.asarray(reference_points, dtype=float),
                            2.0, Rgba(0.1, 0.6, 0.1, 1.0))
        for k in range(self._count):
            meshcat.SetObject(f"{prefix}/plan_knots/{k}", Sphere(0.015), Rgba(0.9, 0.4, 0.0, 0.9))
        self._tube = self.DeclareVectorInputPort("tube_margins", horizon)
        for k in range(1, self._count):  # the tube's spheres, unit radius, scaled per plan
            meshcat.SetObject(f"{prefix}/tube/{k}", Sphere(1.0), Rgba(0.9, 0.4, 0.0, 0.12))
            meshcat.SetProperty(f"{prefix}/tube/{k}", "scale", [1e-6] * 3)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)

    def _publish(self, context) -> None:
        plan: Plan = self._plan.Eval(context)
        points = plan.states[:, 0:3].T.copy()
        self._meshcat.SetLine(f"{self._prefix}/plan", points, 3.0, Rgba(0.9, 0.4, 0.0, 1.0))
        t = context.get_time()
        for k in range(min(self._count, points.shape[1])):
            self._meshcat.SetTransform(f"{self._prefix}/plan_knots/{k}",
                                       RigidTransform(points[:, k]), time_in_recording=t)
        if self._tube.HasValue(context):
            margins = np.asarray(self._tube.Eval(context), dtype=float)
            for k in range(1, min(self._count, points.shape[1])):
                path = f"{self._prefix}/tube/{k}"
                radius = max(float(margins[k - 1]), 1e-6)
                self._meshcat.SetTransform(path, RigidTransform(points[:, k]),
                                           time_in_recording=t)
                self._meshcat.SetProperty(path, "scale", [radius] * 3, time_in_recording=t)
