"""The full method in a wind that swings: 12 +- 6 m/s at 0.5 Hz against a steady 12 m/s,
on one lap of the figure-8 with the campaigns' sensor noise, RTI at 50 Hz, with the paper's
random-walk adaptation law and with the first-order model of a_dot (EstimatorParams).

    python benchmarks/varying_wind.py [--tau 0.5] [--rate-noise 50]
"""

import argparse
from dataclasses import replace

from drake_mlmpc.params import EstimatorParams, FaultParams, WindProfile
from drake_mlmpc.artefacts import load_artefacts
from drake_mlmpc.runner import fly
from drake_mlmpc.scenarios import figure8


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tau", type=float, default=0.5, help="time constant of a_dot [s]")
    parser.add_argument("--rate-noise", type=float, default=50.0,
                        help="spectral density of the noise driving a_dot [1/s^3]")
    parser.add_argument("--configurations", nargs="+", default=["ml-mpc"])
    args = parser.parse_args(argv)
    basis, metric = load_artefacts()
    noise = FaultParams(position_noise=0.005, velocity_noise=0.02, attitude_noise=0.003,
                        rate_noise=0.02, seed=1)
    winds = (("12 +- 6 m/s at 0.5 Hz", WindProfile(kind="sinusoid", speed=12.0, amplitude=6.0,
                                                   frequency=0.5)),
             ("steady 12 m/s", WindProfile(speed=12.0)))
    laws = (("random walk (the paper's)", EstimatorParams()),
            (f"a_dot model, tau {args.tau:g} s", EstimatorParams(
                rate_time_constant=args.tau, rate_process_noise=args.rate_noise)))
    print(f"{'configuration':<14}{'adaptation law':<30}" + "".join(f"{w:>24}" for w, _ in winds))
    for config in args.configurations:
        for label, est in laws:
            cells = []
            for _, wind in winds:
                sc = replace(figure8(12.0, duration=8.0), wind=wind, faults=noise, estimator=est)
                sc = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02))
                cells.append(fly(config, sc, basis, metric).metrics["rmse"])
            print(f"{config:<14}{label:<30}" + "".join(f"{c:>22.4f} m" for c in cells), flush=True)


if __name__ == "__main__":
    main()
