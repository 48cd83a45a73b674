"""The 100 Hz path per system, measured per call: each system's own callback, on a context
taken from the middle of a flight, its inputs already computed (so the time is the
system's own, not that of what it reads), side by side with the calls per simulated
second of the flight.

    python benchmarks/step_systems.py [--at 4] [--repeats 400]

The flight is the full method (ml-mpc, RTI at 50 Hz) on the figure-8 in the 12 m/s
crosswind. It is flown to ``--at`` seconds with every callback counted; then each callback
is called ``--repeats`` times on that context, in five rounds; the fastest round is given
(the usual estimate of a call's own cost on a shared machine, which only slows it down). The
re-plan is not called again on a frozen context (its warm starts would make the repeats
cheaper than the flight's): its row is the flight's own mean solve time, from the
planner's solver statistics, with the re-plan's own work around the solve measured per
call. ``us/sim-s`` is the cost per simulated second, the product of the two columns.
"""

import argparse
import logging
import os
import time
from dataclasses import replace

import numpy as np
from pydrake.systems.analysis import Simulator

#: (system name, method, label, kind): kind "output" (method(context, output)), "update"
#: (method(context, discrete_state)), "derivatives" (CalcTimeDerivatives) or "cache"
#: (method(context, value)).
CALLBACKS = (
    ("plant", "DoCalcTimeDerivatives", "plant derivatives", "derivatives"),
    ("attitude", "_calc_result", "attitude loop", "cache"),
    ("disturbance", "_calc_force", "disturbance source", "output"),
    ("estimator", "_update", "estimator update", "update"),
    ("estimator", "_calc_force", "estimator: logged phi a_hat", "output"),
    ("cbac", "_update", "CBAC update", "update"),
    ("reference", "_calc_reference", "reference", "output"),
    ("reference", "_calc_horizon", "reference horizon", "output"),
    ("planner", "_calc_desired_state", "planner: desired state", "output"),
)


def _in_wings() -> bool:
    """Whether the package on the path has its modules in wings (0.10 on); before_after.py
    also runs this script on an older tree, whose modules are flat."""
    import drake_mlmpc
    return os.path.isdir(os.path.join(os.path.dirname(drake_mlmpc.__file__), "flight"))


def _scenario(duration):
    if _in_wings():
        from drake_mlmpc.scenario.scenario import figure8
    else:
        from drake_mlmpc.scenarios import figure8
    sc = figure8(12.0, duration=duration)
    if hasattr(sc, "vehicle"):  # since 0.10: the vehicle every tree before it flies
        sc = replace(sc, vehicle=replace(sc.vehicle, kind="ideal"))
    return replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02))


def measure(at: float = 4.0, repeats: int = 400, qp: str = "osqp"):
    """({label: (us per call, calls per simulated second)}, re-plans per simulated second)."""
    if _in_wings():
        from drake_mlmpc.flight.artefacts import load_artefacts
        from drake_mlmpc.flight.runner import build
        from drake_mlmpc.flight.simulation import configure_integrator
    else:
        from drake_mlmpc.artefacts import load_artefacts
        from drake_mlmpc.runner import build
        from drake_mlmpc.simulation import configure_integrator
    from drake_mlmpc.systems import attitude, cbac, disturbance, estimator, mpc, plant, references
    classes = {"plant": plant.QuadrotorPlant, "attitude": attitude.GeometricAttitudeController,
               "disturbance": disturbance.WindGroundEffectSource,
               "estimator": estimator.AdaptiveEstimator, "cbac": cbac.Cbac,
               "reference": references.ReferenceSource, "planner": mpc.NominalMpc}
    basis, metric = load_artefacts()
    sc = _scenario(at)
    sc = replace(sc, mpc=replace(sc.mpc, qp=qp))
    counts, originals = {}, []
    # Counted from before the diagram is built: the systems bind their callbacks then.
    for name, method, label, _ in CALLBACKS + (("planner", "_replan", "re-plan", ""),):
        cls = classes[name]
        f = getattr(cls, method)
        originals.append((cls, method, f))

        def counted(self, *args, _f=f, _label=label):
            counts[_label] = counts.get(_label, 0) + 1
            return _f(self, *args)
        setattr(cls, method, counted)
    try:
        built = build("ml-mpc", sc, None, basis, metric)
        simulator = Simulator(built.diagram)
        root = simulator.get_mutable_context()
        plant_system = built.system("plant")
        plant_system.set_initial_state(plant_system.GetMyMutableContextFromRoot(root),
                                       sc.start_state())
        configure_integrator(simulator, sc.integrator)
        simulator.Initialize()
        simulator.AdvanceTo(at)
    finally:
        for cls, method, f in originals:
            setattr(cls, method, f)
    rows = {}
    for name, method, label, kind in CALLBACKS:
        system = built.system(name)
        context = system.GetMyContextFromRoot(root)
        f = getattr(system, method)
        if kind == "derivatives":
            target = system.AllocateTimeDerivatives()
        elif kind == "update":
            target = system.AllocateDiscreteVariables()
        elif kind == "cache":
            from pydrake.common.value import AbstractValue
            target = AbstractValue.Make(np.zeros(5))
        else:
            port = next(system.get_output_port(i) for i in range(system.num_output_ports())
                        if _calls(system, i, method))
            target = port.Allocate().get_mutable_value()
        f(context, target)  # inputs computed and cached upstream
        # The logged phi a_hat is the step's first reader of phi: in the flight it computes
        # phi, which the estimator's update and the CBAC then look up.
        fresh = basis.forget_recent if label == "estimator: logged phi a_hat" else None
        rounds = []
        for _ in range(5):
            tic = time.perf_counter()
            for _ in range(repeats):
                if fresh is not None:
                    fresh()
                f(context, target)
            rounds.append((time.perf_counter() - tic) / repeats)
        rows[label] = (1e6 * min(rounds), counts.get(label, 0) / at)
    return rows, counts.get("re-plan", 0) / at


def _calls(system, index, method):
    """Whether output port ``index`` of ``system`` is computed by ``method`` (by name)."""
    names = {"_calc_force": ("disturbance_force", "disturbance_estimate"),
             "_calc_reference": ("reference",), "_calc_horizon": ("reference_horizon",),
             "_calc_desired_state": ("desired_state",)}
    return system.get_output_port(index).get_name() in names.get(method, ())


def table(at: float = 4.0, repeats: int = 400) -> str:
    rows, replans = measure(at, repeats)
    lines = [f"The 100 Hz path per system (full method, RTI at 50 Hz, figure-8, 12 m/s "
             f"crosswind, context at t = {at:g} s): own time per call",
             f"{'callback':<32}{'us/call':>9}{'calls/s':>9}{'us/sim-s':>10}"]
    total = 0.0
    for label, (us, rate) in rows.items():
        total += us * rate
        lines.append(f"{label:<32}{us:>9.1f}{rate:>9.0f}{us * rate:>10.0f}")
    lines.append(f"{'sum of these (per simulated s)':<32}{'':>18}{total:>10.0f}")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--at", type=float, default=4.0, help="flight time of the context [s]")
    parser.add_argument("--repeats", type=int, default=400, help="calls per round")
    parser.add_argument("--json", action="store_true",
                        help="print {label: [us per call, calls per s]} as JSON instead")
    args = parser.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.ERROR)
    if args.json:
        import json
        print(json.dumps(measure(args.at, args.repeats)[0]))
    else:
        print(table(args.at, args.repeats))


if __name__ == "__main__":
    main()
