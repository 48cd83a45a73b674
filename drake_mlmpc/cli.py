"""The ``drake-mlmpc`` command."""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-mlmpc", description="drake-mlmpc: "
                                     "disturbance-aware quadrotor planning and control")
    sub = parser.add_subparsers(dest="command", required=True)
    fig = sub.add_parser("figure8", help="the figure-8 comparison (nominal MPC, with/without wind)")
    fig.add_argument("--out", default="out")
    fig.add_argument("--duration", type=float, default=16.0)
    fig.add_argument("--wind", type=float, nargs="+", default=[0.0, 12.0])
    fig.add_argument("--no-record", action="store_true")
    fig.add_argument("--configurations", nargs="+", default=["nominal", "ml_cbac", "ml_mpc"],
                     choices=["nominal", "ml_cbac", "ml_mpc"])
    bench = sub.add_parser("benchmark", help="planner solve times and closed-loop real-time factor")
    bench.add_argument("--duration", type=float, default=16.0)
    train = sub.add_parser("train", help="generate D_meta, train phi with DAIML, save the model")
    train.add_argument("--output", default="out/disturbance_model.npz",
                       help="model file (drake_mlmpc/data/disturbance_model.npz regenerates "
                            "the shipped one)")
    train.add_argument("--dataset", default=None, help="load D_meta from this .npz")
    train.add_argument("--save-dataset", default=None, help="also save the generated D_meta")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--steps", type=int, default=None)
    train.add_argument("--no-discriminator", action="store_true")
    ccm = sub.add_parser("ccm", help="synthesize and verify the contraction metric (Problem 1)")
    ccm.add_argument("--output", default="out/contraction_metric.npz",
                     help="metric file (drake_mlmpc/data/contraction_metric.npz regenerates "
                          "the shipped one)")
    ccm.add_argument("--nu-max", type=float, default=None)
    ccm.add_argument("--alphas", type=float, nargs="+", default=None)
    run = sub.add_parser("run", help="the paper's experiments: figure8, landing, obstacles")
    run.add_argument("experiment", choices=["figure8", "landing", "obstacles"])
    run.add_argument("--config", default="all", choices=["nominal", "ml-cbac", "ml-mpc", "all"])
    run.add_argument("--backend", default=None, choices=["ipopt", "sqp", "rti"],
                     help="planner back end (default: ipopt; with --scenario, the file's)")
    run.add_argument("--scenario", default=None,
                     help="fly this scenario file (YAML, see drake_mlmpc.config) instead of "
                          "the experiment's scenarios; the experiment names the outputs")
    run.add_argument("--json", default=None, help="write the results as JSON here")
    run.add_argument("--html", default=None, help="write a Meshcat replay (last configuration)")
    run.add_argument("--plots", default=None, help="folder for the PNG plots")
    run.add_argument("--duration", type=float, default=None, help="override the flight time [s]")
    camp = sub.add_parser("campaign", help="a Monte-Carlo campaign from a YAML spec "
                          "(scenarios x winds x seeds x configurations)")
    camp.add_argument("spec", help="campaign spec (YAML)")
    camp.add_argument("--output", default=None,
                      help="results table (CSV; default: the spec's 'output', else "
                           "out/<name>.csv); runs already in it are not rerun")
    camp.add_argument("--workers", type=int, default=None,
                      help="local worker processes (default: one per CPU)")
    camp.add_argument("--scheduler", default=None,
                      help="run on a Dask distributed cluster at tcp://HOST:PORT instead")
    camp.add_argument("--limit", type=int, default=None, help="run at most this many new runs")
    args = parser.parse_args(argv)
    if args.command == "campaign":
        from .campaign import (DaskExecutor, LocalExecutor, format_summary, load_campaign,
                               run_campaign, summarize)
        spec = load_campaign(args.spec)
        output = args.output or spec.get("output") or \
            f"out/{spec.get('name', 'campaign')}.csv"
        executor = DaskExecutor(args.scheduler) if args.scheduler else \
            LocalExecutor(args.workers)
        try:
            rows = run_campaign(spec, output, executor, limit=args.limit)
        finally:
            if isinstance(executor, DaskExecutor):
                executor.close()
        print(format_summary(summarize(rows)))
        print(f"wrote {output} ({len(rows)} runs)")
        return 0
    if args.command == "run":
        from .runner import CONFIGS, format_table, run_experiment, write_json
        configs = CONFIGS if args.config == "all" else (args.config,)
        scenarios = None
        backend = args.backend or "ipopt"
        if args.scenario is not None:
            from .config import load_scenario
            scenarios = [load_scenario(args.scenario)]
            backend = args.backend or scenarios[0].mpc.backend
        runs = run_experiment(args.experiment, configs, backend, args.html, args.plots,
                              duration=args.duration, scenarios=scenarios)
        print(format_table(runs))
        if args.json:
            write_json(runs, args.json, args.experiment, backend)
            print(f"wrote {args.json}")
        if args.html:
            print(f"wrote {args.html}")
        if args.plots:
            print(f"wrote plots to {args.plots}")
        return 0
    if args.command == "figure8":
        from .experiments import format_results, run_figure8_comparison
        out = run_figure8_comparison(args.wind, args.duration, args.out, not args.no_record,
                                     configurations=tuple(args.configurations))
        print(format_results(out.results))
        for path in out.html_files + ([out.plot_file] if out.plot_file else []):
            print(f"wrote {path}")
    elif args.command == "train":
        from .learning.dataset import DatasetConfig
        from .learning.pipeline import report, train_model
        from .learning.training import TrainingConfig
        kwargs = {"seed": args.seed, "discriminator": not args.no_discriminator}
        if args.steps is not None:
            kwargs["steps"] = args.steps
        out = train_model(args.output, DatasetConfig(seed=args.seed), TrainingConfig(**kwargs),
                          dataset_path=args.dataset, save_dataset=args.save_dataset)
        print(report(out))
    elif args.command == "ccm":
        from .ccm.command import synthesize_and_report
        from .ccm.synthesis import SynthesisConfig
        kwargs = {}
        if args.nu_max is not None:
            kwargs["nu_max"] = args.nu_max
        if args.alphas is not None:
            kwargs["alphas"] = tuple(args.alphas)
        _, lines = synthesize_and_report(args.output, SynthesisConfig(**kwargs))
        print("\n".join(lines))
    elif args.command == "benchmark":
        from .benchmarking import print_planner_benchmark
        print_planner_benchmark(duration=args.duration)
    return 0


if __name__ == "__main__":
    sys.exit(main())
