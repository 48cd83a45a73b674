"""Generates the meta data set, trains the disturbance basis phi with DAIML and saves it.

    python examples/train_disturbance_model.py --output out/disturbance_model.npz
    python examples/train_disturbance_model.py --output drake_mlmpc/data/disturbance_model.npz
        (regenerates the model shipped in the package)
"""

import argparse

from drake_mlmpc.learning.dataset import DatasetConfig
from drake_mlmpc.learning.pipeline import report, train_model
from drake_mlmpc.learning.training import TrainingConfig


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="out/disturbance_model.npz")
    parser.add_argument("--dataset", default=None, help="load D_meta from this .npz instead of flying")
    parser.add_argument("--save-dataset", default=None, help="also save the generated D_meta here")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=TrainingConfig.steps)
    parser.add_argument("--no-discriminator", action="store_true")
    args = parser.parse_args(argv)
    out = train_model(args.output, DatasetConfig(seed=args.seed),
                      TrainingConfig(steps=args.steps, seed=args.seed,
                                     discriminator=not args.no_discriminator),
                      dataset_path=args.dataset, save_dataset=args.save_dataset)
    print(report(out))


if __name__ == "__main__":
    main()
