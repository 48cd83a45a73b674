"""The closed loop against a peer's plain one, side by side in one run.

    python benchmarks/peer_loop.py [--duration 16] [--repeats 3]

The peer is RotorPy 3.0.0 (the `bench` extra; the package never imports it): its
`simulate()` loop (`Environment.run`) with its SE3 geometric controller on a figure-8
(Lissajous) trajectory, a 10 ms step, no wind, no planner, no estimator, no learned model.
The full method here is `ml-mpc` with RTI at 50 Hz on the 16 s figure-8 in the 12 m/s
crosswind (the estimator, phi, the CBAC and the attitude loop at 100 Hz). Each is flown
``--repeats`` times, alternating, and the table gives each one's real-time factor
(simulated / wall time), the best and the median run, and their ratios to the peer's:
absolute times move between runs and machines, ratios measured in one run do not.
"""

import argparse
import statistics
import time

import numpy as np


def rotorpy_loop(duration: float, tracking: bool = False):
    """Wall time [s] of RotorPy's SE3 loop flying ``duration`` seconds of a figure-8 (with
    ``tracking``: also its RMSE [m] to the trajectory, that the peer's loop did its work)."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.lissajous_traj import TwoDLissajous
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor
    trajectory = TwoDLissajous(A=1.0, B=1.0, a=1, b=2, height=1.0)
    start = trajectory.update(0.0)  # start on the trajectory, at its speed
    state = {"x": np.array(start["x"], dtype=float), "v": np.array(start["x_dot"], dtype=float),
             "q": np.array([0, 0, 0, 1.0]), "w": np.zeros(3), "wind": np.zeros(3),
             "rotor_speeds": np.full(4, 1788.53)}
    env = Environment(vehicle=Multirotor(quad_params, initial_state=state),
                      controller=SE3Control(quad_params), trajectory=trajectory, sim_rate=100)
    tic = time.perf_counter()
    result = env.run(t_final=duration, use_mocap=False, terminate=False, plot=False,
                     animate_bool=False, verbose=False)
    wall = time.perf_counter() - tic
    if not tracking:
        return wall
    error = result["state"]["x"] - result["flat"]["x"]
    return wall, float(np.sqrt(np.mean(np.sum(error * error, axis=1))))


def full_method_loop(duration: float, basis, metric, qp: str = "osqp") -> float:
    """Wall time [s] of ml-mpc (RTI at 50 Hz, its QP by ``qp``) flying ``duration`` seconds of
    the figure-8 in the 12 m/s crosswind (the diagram built outside the timing)."""
    from dataclasses import replace

    from drake_mlmpc.flight.runner import build
    from drake_mlmpc.scenario.scenario import figure8
    from drake_mlmpc.flight.simulation import simulate
    from drake_mlmpc.model.params import IDEAL_VEHICLE
    sc = figure8(12.0, duration=duration)
    # The ideal vehicle: RotorPy's SE3 loop here flies no rotor dynamics or IMU either.
    sc = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02, qp=qp),
                 vehicle=IDEAL_VEHICLE)
    built = build("ml-mpc", sc, basis=basis, metric=metric)
    tic = time.perf_counter()
    simulate(built, duration)
    return time.perf_counter() - tic


def peer_table(duration: float = 16.0, repeats: int = 5) -> str:
    from drake_mlmpc.flight.artefacts import load_artefacts
    basis, metric = load_artefacts()
    rotorpy_loop(min(duration, 1.0))          # imports and first-call costs, untimed
    full_method_loop(min(duration, 1.0), basis, metric)
    full_method_loop(min(duration, 1.0), basis, metric, "condensed")
    rtf = {"peer": [], "full": [], "condensed": []}
    for _ in range(repeats):
        rtf["peer"].append(duration / rotorpy_loop(duration))
        rtf["full"].append(duration / full_method_loop(duration, basis, metric))
        rtf["condensed"].append(duration / full_method_loop(duration, basis, metric,
                                                            "condensed"))
    lines = [f"Closed loop against RotorPy's SE3 loop, {duration:g} s each, {repeats} runs "
             "alternating: real-time factor (simulated / wall time)",
             f"{'loop':<54}{'runs':>24}{'best':>7}{'ratio':>7}{'median':>8}{'ratio':>7}"]
    names = {"peer": "RotorPy 3.0.0 simulate(), SE3 control, 10 ms",
             "full": "ml-mpc, RTI 50 Hz, 12 m/s crosswind (this library)",
             "condensed": "the same, its QP condensed (qp=\"condensed\")"}
    peer_best, peer_median = max(rtf["peer"]), statistics.median(rtf["peer"])
    for key in ("peer", "full", "condensed"):
        runs = " ".join(f"{v:.2f}" for v in rtf[key])
        best, median = max(rtf[key]), statistics.median(rtf[key])
        lines.append(f"{names[key]:<54}{runs:>24}{best:>7.2f}{best / peer_best:>7.2f}"
                     f"{median:>8.2f}{median / peer_median:>7.2f}")
    lines.append("ratio: to the peer's (target for the full method: >= 2.0). On a shared "
                 "machine a run is only ever slowed down: the best run of each is the "
                 "steadier estimate.")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=16.0, help="flight length [s]")
    parser.add_argument("--repeats", type=int, default=5, help="runs of each, alternating")
    args = parser.parse_args(argv)
    print(peer_table(args.duration, args.repeats))


if __name__ == "__main__":
    main()
