"""Timing of the learned basis in the loop (phi and its Jacobian over a horizon) and of training.

    python benchmarks/learning_benchmark.py [--horizon 20] [--train]
"""

import argparse

from drake_mlmpc.report.timing import print_learning_benchmark


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--horizon", type=int, default=20)
    parser.add_argument("--train", action="store_true",
                        help="also time the default data set and DAIML training")
    args = parser.parse_args(argv)
    print_learning_benchmark(args.horizon, train=args.train)


if __name__ == "__main__":
    main()
