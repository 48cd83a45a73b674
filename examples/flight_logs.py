"""The flight-log round trip, with the project's own commands:

1. ``dataset simulate``: D_meta's conditions (the shipped model's: seed 0) flown in
   simulation and written as PX4 ULogs, three times: without sensor noise, with D_meta's
   own noise and with the campaigns' noise (each with the estimator's 10 ms lag);
2. ``dataset ulog``: each set read back into D_meta (the shipped split: 4.5 and 10.5 m/s
   held out), its residual y against the simulator's known force. ``--trim 0``: a
   simulated log's land detector flips exactly where a segment starts and ends, and the
   vehicle never touches down in D_meta, so nothing needs cutting (the default 0.5 s, for
   real touch-downs, would cut the platform descents' last half second, the nearest the
   surface; ``docs/flight-logs.md`` measures what that costs);
3. beside each, the simulator's own D_meta flown with the same noise (no logs, no lag):
   the residual's floor that the finite difference leaves, printed in one table;
4. ``train --dataset --restarts 3``: phi trained on the logs with D_meta's noise three times
   (training seeds 0, 1, 2), the one with the lowest held-out MSE against the measured y
   kept in ``OUT/model.npz``, which ``examples/campaigns/flight-logs.yaml`` flies against
   the shipped model and offset-free;
5. the spread that training alone leaves: phi trained once with training seeds 0 and 1 on
   the logs, and with seeds 0, 1, 2 on the simulator's own D_meta (``OUT/D-own.npz``, the
   shipped model's data; seed 0 is today's ``make model``), flown in the same campaign.

    python examples/flight_logs.py [--out out/flight-logs]
"""

import argparse
import glob
import os
import re

from dataclasses import replace

from drake_mlmpc.cli import main
from drake_mlmpc.flight.datagen import LOG_NOISE, generate_dataset
from drake_mlmpc.flightlogs.report import residual_rmse
from drake_mlmpc.learning.dataset import DatasetConfig, MetaDataset

NOISES = ("none", "dataset", "campaign")


def logs_of(folder):
    """The logs ``dataset simulate`` wrote, in condition order, with their labels."""
    paths = sorted(glob.glob(os.path.join(folder, "condition-*.ulg")),
                   key=lambda p: int(re.search(r"condition-(\d+)-", p).group(1)))
    return paths, [re.search(r"condition-\d+-(.*)\.ulg", p).group(1) for p in paths]


def run(argv):
    print("$ drake-mlmpc " + " ".join(argv), flush=True)
    rc = main(["--quiet"] + argv)
    if rc != 0:
        raise SystemExit(rc)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/flight-logs")
    args = parser.parse_args()
    table = []
    for noise in NOISES:
        folder = os.path.join(args.out, f"logs-{noise}")
        run(["dataset", "simulate", "--output", folder, "--noise", noise])
        paths, labels = logs_of(folder)
        out = os.path.join(args.out, f"D-{noise}.npz")
        run(["dataset", "ulog", *paths, "--condition", *labels,
             "--held-out", "wind-4.5", "wind-10.5", "--trim", "0", "--output", out])
        logs = MetaDataset.load(out)
        levels = LOG_NOISE[noise]
        config = DatasetConfig() if levels is None else replace(
            DatasetConfig(), position_noise=levels[0], velocity_noise=levels[1],
            attitude_noise=levels[2], rate_noise=levels[3])
        own = generate_dataset(config, progress=False)
        table.append((noise, logs, own))
    print("\nresidual y against the simulator's known force, RMSE [N]")
    print(f"{'noise':<10}{'from the logs':>15}{'ground':>9}{'platform':>10}"
          f"{'own D_meta':>12}")
    for noise, logs, own in table:
        ground = logs.segment == 0  # each condition's first airborne segment: the ground pass
        print(f"{noise:<10}{residual_rmse(logs):>15.4f}{residual_rmse(logs, ground):>9.4f}"
              f"{residual_rmse(logs, ~ground):>10.4f}{residual_rmse(own):>12.4f}")
    print("own D_meta: the simulator's data set flown with the same noise (no log, no lag, no "
          "resampling)")
    logs = os.path.join(args.out, "D-dataset.npz")
    own = os.path.join(args.out, "D-own.npz")
    run(["train", "--dataset", logs, "--restarts", "3",
         "--output", os.path.join(args.out, "model.npz")])
    run(["train", "--save-dataset", own,
         "--output", os.path.join(args.out, "model-own-seed0.npz")])
    for seed in ("0", "1"):
        run(["train", "--dataset", logs, "--seed", seed,
             "--output", os.path.join(args.out, f"model-logs-seed{seed}.npz")])
    for seed in ("1", "2"):
        run(["train", "--dataset", own, "--seed", seed,
             "--output", os.path.join(args.out, f"model-own-seed{seed}.npz")])
