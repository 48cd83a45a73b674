"""Synthesizes the contraction metric of Problem 1 on the default grid, verifies it on
held-out points and saves it.

    python examples/synthesize_ccm.py --output out/contraction_metric.npz
    python examples/synthesize_ccm.py --output drake_mlmpc/data/contraction_metric.npz
        (regenerates the metric shipped in the package)
"""

import argparse

from drake_mlmpc.ccm.command import synthesize_and_report
from drake_mlmpc.ccm.synthesis import SynthesisConfig


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="out/contraction_metric.npz")
    parser.add_argument("--nu-max", type=float, default=SynthesisConfig.nu_max)
    args = parser.parse_args(argv)
    _, lines = synthesize_and_report(args.output, SynthesisConfig(nu_max=args.nu_max))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
