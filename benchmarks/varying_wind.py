"""The full method in a wind that swings: 12 +- 6 m/s at 0.5 Hz against a steady 12 m/s,
on one lap of the figure-8 with the campaigns' sensor noise, RTI at 50 Hz, with the shipped
adaptation law and with the other one (the paper's random walk of a, or the first-order
model of a_dot of EstimatorParams), beside the configurations it is compared with.

    python benchmarks/varying_wind.py [--tau 0.5] [--rate-noise 50] [--configurations ...]
"""

import argparse
from dataclasses import replace

from drake_mlmpc.flight.artefacts import load_artefacts
from drake_mlmpc.model.params import EstimatorParams, FaultParams, WindProfile
from drake_mlmpc.flight.runner import fly
from drake_mlmpc.scenario.scenario import figure8


def laws(shipped: EstimatorParams, tau: float, rate_noise: float):
    """(label, EstimatorParams): the shipped law first, then the other one."""
    if shipped.models_rate:
        other = ("random walk (the paper's)",
                 replace(shipped, rate_time_constant=0.0, rate_process_noise=0.0))
        mine = f"shipped: a_dot model, tau {shipped.rate_time_constant:g} s"
    else:
        other = (f"a_dot model, tau {tau:g} s",
                 replace(shipped, rate_time_constant=tau, rate_process_noise=rate_noise))
        mine = "shipped: random walk (the paper's)"
    return ((mine, shipped), other)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tau", type=float, default=0.5,
                        help="time constant of a_dot where the shipped law has none [s]")
    parser.add_argument("--rate-noise", type=float, default=50.0,
                        help="spectral density of the noise driving a_dot there [1/s^3]")
    parser.add_argument("--configurations", nargs="+",
                        default=["ml-cbac", "ml-mpc-paper", "ml-mpc"])
    args = parser.parse_args(argv)
    basis, metric = load_artefacts()
    noise = FaultParams(position_noise=0.005, velocity_noise=0.02, attitude_noise=0.003,
                        rate_noise=0.02, seed=1)
    winds = (("12 +- 6 m/s at 0.5 Hz", WindProfile(kind="sinusoid", speed=12.0, amplitude=6.0,
                                                   frequency=0.5)),
             ("steady 12 m/s", WindProfile(speed=12.0)))
    base = figure8(12.0, duration=8.0)
    print(f"{'configuration':<14}{'adaptation law':<36}" + "".join(f"{w:>24}" for w, _ in winds))
    for config in args.configurations:
        for label, est in laws(base.estimator, args.tau, args.rate_noise):
            cells = []
            for _, wind in winds:
                sc = replace(base, wind=wind, faults=noise, estimator=est)
                sc = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02))
                cells.append(fly(config, sc, basis, metric).metrics["rmse"])
            print(f"{config:<14}{label[:35]:<36}" + "".join(f"{c:>22.4f} m" for c in cells),
                  flush=True)


if __name__ == "__main__":
    main()
