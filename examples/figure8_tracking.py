"""Every registered configuration on the paper's figure-8, calm and in a 12 m/s crosswind:
the library's API in a dozen lines (``drake-mlmpc run figure8`` is the full command).

    python examples/figure8_tracking.py [--duration 8]
"""

import argparse

from drake_mlmpc.flight.configurations import names
from drake_mlmpc.flight.artefacts import load_artefacts
from drake_mlmpc.report.tables import format_table
from drake_mlmpc.flight.runner import fly
from drake_mlmpc.scenario.scenario import figure8


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="simulated time per run [s]")
    args = parser.parse_args(argv)
    basis, metric = load_artefacts()  # the shipped model and metric
    runs = [fly(config, figure8(wind, duration=args.duration), basis, metric)
            for wind in (0.0, 12.0) for config in names()]
    print(format_table(runs))


if __name__ == "__main__":
    main()
