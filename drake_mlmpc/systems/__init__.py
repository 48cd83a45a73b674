"""The project's LeafSystems. Each lists its ports in its docstring."""

from .attitude import ATTITUDE_COMMAND_SIZE, GeometricAttitudeController, attitude_control_torque
from .disturbance import WindGroundEffectSource
from .mpc import SOLVER_STATS, NominalMpc, PlannerState
from .plant import QuadrotorPlant
from .references import Figure8Reference, MovingPlatform, ReferenceSource
from .tracking import TrackingController, thrust_attitude_from_acceleration
from .visualization import PlanVisualizer, QuadrotorGeometry

__all__ = [
    "ATTITUDE_COMMAND_SIZE", "GeometricAttitudeController", "attitude_control_torque",
    "WindGroundEffectSource", "SOLVER_STATS", "NominalMpc", "PlannerState", "QuadrotorPlant",
    "Figure8Reference", "MovingPlatform", "ReferenceSource", "TrackingController",
    "thrust_attitude_from_acceleration", "PlanVisualizer", "QuadrotorGeometry",
]
