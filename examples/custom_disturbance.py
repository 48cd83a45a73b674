"""ml-mpc and nominal on the figure-8 against a disturbance of your own and a vehicle 10 %
heavier than every controller believes, through the public API only."""
import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mlmpc.model.dynamics import rotation
from drake_mlmpc.report.tables import format_table
from drake_mlmpc.flight.runner import fly
from drake_mlmpc.scenario.scenario import figure8


class RotorDrag(LeafSystem):
    """Rotor drag linear in the body-frame airspeed (Faessler et al. 2018), a law D_meta
    never saw: f = -R D R^T (v - w). Ports: state (12) -> disturbance_force (3) [N]."""

    def __init__(self, wind=(0.0, 10.0, 0.0), drag=(0.25, 0.25, 0.05)):  # m/s, kg/s
        super().__init__()
        self._wind, self._drag = np.array(wind), np.diag(drag)
        self._state = self.DeclareVectorInputPort("state", 12)
        self.DeclareVectorOutputPort("disturbance_force", 3, self._force)

    def _force(self, context, output):
        x = self._state.Eval(context)
        R = rotation(x[6:9])
        output.SetFromVector(-R @ self._drag @ R.T @ (x[3:6] - self._wind))


base = figure8(duration=8.0)
heavy = dataclasses.replace(base.quadrotor, mass=1.1)  # the controllers still believe 1.0 kg
scenario = dataclasses.replace(base, name="rotor_drag_1.1kg", true_quadrotor=heavy)
runs = [fly(c, scenario, disturbance=lambda s: RotorDrag()) for c in ("nominal", "ml-mpc")]
print(format_table(runs))
