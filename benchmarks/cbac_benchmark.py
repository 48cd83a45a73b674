"""Time of one 100 Hz step of the CBAC control law and of the adaptive estimator.

    python benchmarks/cbac_benchmark.py
"""

from drake_mlmpc.report.timing import print_cbac_benchmark

if __name__ == "__main__":
    print_cbac_benchmark()
