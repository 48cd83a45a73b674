"""Actuator saturation and tracking of every configuration against sensor noise: the 100 Hz
samples in which the attitude loop clipped the thrust or a torque, and the RMSE, at 0, 1, 2
and 3 times the campaigns' noise (5 mm, 2 cm/s, 3 mrad, 0.02 rad/s), on one lap of the
figure-8 in an 18 m/s crosswind, RTI at 50 Hz.

    python benchmarks/noise_saturation.py [--metric FILE] [--seed 3]
"""

import argparse
from dataclasses import replace

from drake_mlmpc.flight.configurations import names
from drake_mlmpc.model.params import FaultParams
from drake_mlmpc.flight.artefacts import load_artefacts
from drake_mlmpc.flight.runner import fly
from drake_mlmpc.scenario.scenario import figure8

BASE_NOISE = dict(position_noise=0.005, velocity_noise=0.02, attitude_noise=0.003,
                  rate_noise=0.02)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--metric", default=None, help="contraction metric file (default: shipped)")
    parser.add_argument("--seed", type=int, default=3, help="seed of the noise")
    parser.add_argument("--levels", type=float, nargs="+", default=[0.0, 1.0, 2.0, 3.0])
    args = parser.parse_args(argv)
    basis, metric = load_artefacts(None, args.metric)
    configs = [c for c in names() if c != "ml-cbac-diff"]
    print(f"saturated samples of 800 (RMSE m); metric: {args.metric or 'shipped'}")
    print(f"{'noise':<7}" + "".join(f"{c:>19}" for c in configs))
    for k in args.levels:
        faults = FaultParams(seed=args.seed, **{n: k * v for n, v in BASE_NOISE.items()})
        sc = replace(figure8(18.0, duration=8.0), faults=faults)
        sc = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02))
        cells = [fly(c, sc, basis, metric).metrics for c in configs]
        print(f"{k:<7g}" + "".join(f"{str(m['saturated_samples']) + ' (' + format(m['rmse'], '.4f') + ')':>19}"
                                   for m in cells), flush=True)


if __name__ == "__main__":
    main()
