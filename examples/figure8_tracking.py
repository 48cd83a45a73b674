"""The paper's figure-8 comparison, with and without a 12 m/s crosswind.

Flies each configuration built so far (nominal MPC with position PD; nominal
MPC with the ML-CBAC below it), prints the position RMSE to the reference,
writes a standalone Meshcat HTML recording of each run and a PNG plot into --out.

    python examples/figure8_tracking.py --out out --duration 16
"""

import argparse

from drake_mlmpc.experiments import CONFIGURATIONS, format_results, run_figure8_comparison


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="folder for the HTML recordings and the plot")
    parser.add_argument("--duration", type=float, default=16.0, help="simulated time per run [s]")
    parser.add_argument("--wind", type=float, nargs="+", default=[0.0, 12.0],
                        help="crosswind speeds to compare [m/s]")
    parser.add_argument("--no-record", action="store_true", help="skip the Meshcat recordings")
    parser.add_argument("--configurations", nargs="+", default=list(CONFIGURATIONS),
                        choices=list(CONFIGURATIONS))
    args = parser.parse_args(argv)
    output = run_figure8_comparison(args.wind, args.duration, args.out, not args.no_record,
                                    configurations=tuple(args.configurations))
    print(format_results(output.results))
    for path in output.html_files:
        print(f"wrote {path}")
    if output.plot_file:
        print(f"wrote {output.plot_file}")


if __name__ == "__main__":
    main()
