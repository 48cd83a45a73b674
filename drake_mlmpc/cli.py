"""The ``drake-mlmpc`` command."""

from __future__ import annotations

import argparse
import logging
import os
import sys

from . import __version__


def _parser() -> argparse.ArgumentParser:
    from .configurations import names
    parser = argparse.ArgumentParser(
        prog="drake-mlmpc", description="drake-mlmpc: disturbance-aware quadrotor planning "
        "and control (meta-learning augmented MPC on Drake)",
        epilog="'drake-mlmpc figure8 ...' is short for 'drake-mlmpc run figure8 ...'.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the full traceback of an error")
    loudness = parser.add_mutually_exclusive_group()
    loudness.add_argument("--quiet", action="store_true",
                          help="no progress bars and no warnings: results and errors only")
    loudness.add_argument("--verbose", action="store_true",
                          help="also the informational messages of Drake and its solvers")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="the paper's experiments: figure8, landing, obstacles")
    run.add_argument("experiment", choices=["figure8", "landing", "obstacles"])
    run.add_argument("--config", nargs="+", default=["all"], metavar="NAME",
                     help=f"configurations to fly: {', '.join(names())}, 'all' (default), or "
                          f"'list' to print their descriptions")
    run.add_argument("--backend", default=None, choices=["ipopt", "sqp", "rti"],
                     help="planner back end (default: ipopt; with --scenario, the file's)")
    run.add_argument("--scenario", default=None,
                     help="fly this scenario file (YAML, see drake_mlmpc.config) instead of "
                          "the experiment's scenarios; the experiment names the outputs")
    run.add_argument("--model", default=None, metavar="FILE",
                     help="learned disturbance model (.npz from 'drake-mlmpc train'; "
                          "default: the shipped one)")
    run.add_argument("--metric", default=None, metavar="FILE",
                     help="contraction metric (.npz from 'drake-mlmpc ccm'; default: the "
                          "shipped one)")
    run.add_argument("--json", default=None, metavar="FILE",
                     help="write the results as JSON here (layout drake-mlmpc/run/3)")
    run.add_argument("--html", default=None, metavar="FILE",
                     help="write a standalone Meshcat replay (the last configuration)")
    run.add_argument("--plots", default=None, metavar="DIR",
                     help="folder for the PNG plots (three per scenario)")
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
    camp.add_argument("--limit", type=int, default=None, metavar="N",
                      help="run at most this many new runs")
    camp.add_argument("--model", default=None, metavar="FILE",
                      help="learned disturbance model (overrides the spec's 'model')")
    camp.add_argument("--metric", default=None, metavar="FILE",
                      help="contraction metric (overrides the spec's 'metric')")

    tube = sub.add_parser("tube", help="calibrate the planner's tube by split conformal "
                          "prediction on a campaign, or test a tube's coverage on one")
    tube.add_argument("action", choices=["calibrate", "test"],
                      help="calibrate: fly the spec's campaign and write the tube; test: fly "
                           "it and report each --tube's held-out coverage")
    tube.add_argument("spec", help="campaign spec (YAML) with a 'tube' block: delta, "
                                   "shape_runs, output, normalisation (none | covariance)")
    tube.add_argument("--tube", nargs="+", default=[], metavar="FILE",
                      help="test: the tube files to score (default: the spec's tube.files)")
    tube.add_argument("--delta", type=float, default=None,
                      help="calibrate: the miscoverage 1 - coverage (overrides tube.delta)")
    tube.add_argument("--output", default=None, metavar="FILE",
                      help="calibrate: the tube file (.npz, with a .json beside it; "
                           "overrides tube.output)")
    tube.add_argument("--normalisation", choices=["none", "covariance"], default=None,
                      help="calibrate: divide the errors by the estimated force's standard "
                           "deviation sigma_F before scoring (overrides tube.normalisation)")
    tube.add_argument("--score", choices=["horizon", "within"], default=None,
                      help="calibrate: claim every knot's k-step error (horizon) or only the "
                           "error to the flown plan, one margin for every knot (within; "
                           "overrides tube.score)")
    tube.add_argument("--workers", type=int, default=None,
                      help="local worker processes (default: one per CPU)")
    tube.add_argument("--scheduler", default=None,
                      help="run on a Dask distributed cluster at tcp://HOST:PORT instead")

    summ = sub.add_parser("summary", help="summarise a campaign's results table again: per "
                          "scenario, truth and configuration, with 95 %% intervals")
    summ.add_argument("table", help="results table (CSV) written by 'drake-mlmpc campaign'")
    summ.add_argument("--reference", default="ml-mpc",
                      help="configuration the paired RMSE ratios are against ('' for none)")
    summ.add_argument("--pivot", nargs="*", default=[], choices=["rmse", "max_error", "ratio"],
                      help="also print a configuration x truth table per scenario of these")

    train = sub.add_parser("train", help="generate D_meta, train phi with DAIML, save the model")
    train.add_argument("--output", default="out/disturbance_model.npz",
                       help="model file (drake_mlmpc/data/disturbance_model.npz regenerates "
                            "the shipped one)")
    train.add_argument("--dataset", default=None, metavar="FILE",
                       help="load D_meta from this .npz instead of generating it")
    train.add_argument("--save-dataset", default=None, metavar="FILE",
                       help="also save the generated D_meta (.npz)")
    train.add_argument("--seed", type=int, default=0,
                       help="seed of D_meta's winds and trajectories and of training (default 0)")
    train.add_argument("--steps", type=int, default=None,
                       help="DAIML gradient steps (default: TrainingConfig's)")
    train.add_argument("--no-discriminator", action="store_true",
                       help="train without DAIML's adversarial condition discriminator")

    ccm = sub.add_parser("ccm", help="synthesize and verify the contraction metric (Problem 1)")
    ccm.add_argument("--output", default="out/contraction_metric.npz",
                     help="metric file (drake_mlmpc/data/contraction_metric.npz regenerates "
                          "the shipped one)")
    ccm.add_argument("--nu-max", type=float, default=None,
                     help="upper bound on the metric's scale nu [-] (default: SynthesisConfig's)")
    ccm.add_argument("--alphas", type=float, nargs="+", default=None, metavar="ALPHA",
                     help="contraction rates to search [1/s] (default: SynthesisConfig's)")

    bench = sub.add_parser("benchmark", help="planner solve times and closed-loop real-time factor")
    bench.add_argument("--duration", type=float, default=16.0,
                       help="figure-8 length [s] (default 16)")
    return parser


def main(argv=None) -> int:
    """Runs the command; a known error (a bad file, a bad value) prints ``error: ...`` and
    returns 1 (``--debug``: raises it with its traceback)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["figure8"]:
        argv = ["run"] + argv
    args = _parser().parse_args(argv)
    _configure_output(args.quiet, args.verbose)
    try:
        return _run(args)
    except (ValueError, OSError) as err:
        if args.debug:
            raise
        print(f"error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("\ninterrupted: rerun the same command to resume (campaigns keep every "
              "finished run)", file=sys.stderr)
        return 130


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever sys.stderr is when a record is emitted."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def _configure_output(quiet: bool, verbose: bool) -> None:
    """Warnings (the project's and Drake's) as one line each on stderr; --quiet: errors
    only and no progress bars; --verbose: informational messages too."""
    import pydrake.common  # noqa: F401  (pydrake sets the "drake" logger's level on import)
    from .progress import set_quiet
    level = logging.ERROR if quiet else logging.INFO if verbose else logging.WARNING
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
    logging.basicConfig(level=level, handlers=[handler], force=True)
    for name in ("drake", "drake_mlmpc"):
        logging.getLogger(name).setLevel(level)
    set_quiet(quiet)


def _fly_campaign(spec, output: str, args, limit=None):
    """run_campaign on the local pool (``--workers``) or Dask (``--scheduler``)."""
    from .campaign import DaskExecutor, LocalExecutor, run_campaign
    executor = DaskExecutor(args.scheduler) if args.scheduler else LocalExecutor(args.workers)
    try:
        return run_campaign(spec, output, executor, limit=limit)
    finally:
        if isinstance(executor, DaskExecutor):
            executor.close()


def _tube(args) -> int:
    import time
    from . import __version__
    from .campaign import expand_campaign, load_campaign
    from .conformal import calibrate_rows, coverage_lines, load_tube
    spec = load_campaign(args.spec)
    block = dict(spec.get("tube") or {})
    known = {"delta", "shape_runs", "output", "normalisation", "files", "score", "shape_from"}
    for key in block:
        if key not in known:
            raise ValueError(f"{args.spec}: tube: unknown key {key!r}; expected one of "
                             f"{sorted(known)}")
    runs = expand_campaign(spec)
    seeds = sorted({r.seed for r in runs})
    output = spec.get("output") or f"out/{spec.get('name', 'tube')}.csv"
    files = args.tube or list(block.get("files") or [])
    if args.action == "test":
        if not files:
            raise ValueError("tube test: name the tube files (--tube FILE or tube.files)")
        tubes = {f: load_tube(f) for f in files}  # a bad file fails before any run
    _check_outputs((output, "campaign table", False))
    if args.action == "calibrate":
        _check_outputs((args.output or block.get("output")
                        or f"out/{spec.get('name', 'tube')}.npz", "tube file", False))
    start = time.perf_counter()
    rows = _fly_campaign(spec, output, args)
    elapsed = time.perf_counter() - start
    print(f"{len(rows)} runs in {output} ({elapsed:.0f} s now, "
          f"{sum(float(r['wall_time']) for r in rows):.0f} s of runs in all)")
    if args.action == "test":
        from .campaign import row_truth
        groups = {}
        for row in rows:
            groups.setdefault((str(row["scenario"]), row_truth(row)), []).append(row)
        for (scenario, truth), group in groups.items():
            print(f"\n{scenario} / {truth}: {flight_line(group)}")
            print("\n".join(coverage_lines(group, tubes)))
        return 0
    delta = float(args.delta if args.delta is not None else block.get("delta", 0.05))
    target = args.output or block.get("output") or f"out/{spec.get('name', 'tube')}.npz"
    shape_runs = int(block.get("shape_runs", max(1, len(seeds) // 5)))
    from .campaign import run_scenario
    time_step = run_scenario(runs[0]).mpc.time_step
    meta = {"spec": spec, "spec_file": os.path.basename(args.spec), "version": __version__,
            "seeds": [seeds[0], seeds[-1]], "runs": len(rows),
            "wall_time_s": round(sum(float(r["wall_time"]) for r in rows), 1)}
    scale = None
    if block.get("shape_from"):  # recalibrate with an earlier tube's normalisation
        scale = load_tube(str(block["shape_from"])).scale
        shape_runs = 0
        meta["shape_from"] = str(block["shape_from"])
    tube = calibrate_rows(rows, seeds, delta, float(time_step), shape_runs,
                          str(args.normalisation or block.get("normalisation", "none")), meta,
                          str(args.score or block.get("score", "horizon")), scale)
    tube.save(target)
    print(f"n = {tube.n} calibration runs (+ {shape_runs} shape runs), delta = {delta:g}: "
          f"q = {tube.quantile:.3f}")
    print("margins e_k [m], k = 0..N: " + " ".join(f"{v:.3f}" for v in tube.margins))
    print("\n".join(coverage_lines([r for r in rows if int(r["seed"]) not in
                                    set(seeds[:shape_runs])], {"calibrated (in-sample)": tube})))
    print(f"wrote {target}")
    return 0


def flight_line(rows) -> str:
    """Contacts, closest approach, time to goal and the flown tube of a group of runs."""
    import numpy as np
    clear = np.array([float(r["min_clearance"]) for r in rows], dtype=float)
    goal = np.array([float(r.get("time_to_goal", "nan") or "nan") for r in rows], dtype=float)
    contacts = sum(int(float(r["obstacle_contacts"] or 0)) > 0 for r in rows)
    crashed = sum(int(float(r["crashed"] or 0)) for r in rows)
    flown = sorted({str(r.get("tube", "")) for r in rows})
    reached = np.isfinite(goal)
    return (f"{len(rows)} runs, flown tube {'/'.join(flown)}; crashed {crashed}, runs with a "
            f"contact {contacts}; closest approach min {np.nanmin(clear):.3f} m, mean "
            f"{np.nanmean(clear):.3f} m; reached the goal {int(reached.sum())}"
            + (f", time to goal mean {goal[reached].mean():.2f} s" if reached.any() else ""))


def _check_outputs(*outputs) -> None:
    """(path or None, label, is_folder) each: every output is writable before a run."""
    from .outputs import check_writable
    for path, label, folder in outputs:
        if path is not None:
            check_writable(path, label, folder)


def _run(args) -> int:
    if args.command == "campaign":
        from .campaign import campaign_reference, format_summary, load_campaign, summarize
        spec = load_campaign(args.spec)
        for key in ("model", "metric"):
            if getattr(args, key) is not None:
                spec[key] = getattr(args, key)
        output = args.output or spec.get("output") or \
            f"out/{spec.get('name', 'campaign')}.csv"
        _check_outputs((output, "campaign table", False))
        rows = _fly_campaign(spec, output, args, limit=args.limit)
        print(format_summary(summarize(rows, campaign_reference(spec))))
        print(f"wrote {output} ({len(rows)} runs)")
    elif args.command == "tube":
        return _tube(args)
    elif args.command == "summary":
        from .campaign import format_pivot, format_summary, read_table, row_truth, summarize
        if not os.path.exists(args.table):
            raise FileNotFoundError(f"{args.table}: no such results table")
        problems = []
        rows = read_table(args.table, problems)
        for line in problems:
            print(line, file=sys.stderr)
        files = {(r.get("model") or "", r.get("metric") or "") for r in rows}
        if len(files) > 1:
            raise ValueError(f"{args.table}: holds runs flown with several model and metric "
                             f"files {sorted(files)}; summarise each campaign's own table")
        reference = args.reference or None
        if reference is not None and not any(r["configuration"] == reference for r in rows):
            reference = None
        summary = summarize(rows, reference)
        print(format_summary(summary))
        for value in args.pivot:
            if value == "ratio" and reference is None:
                continue
            print()
            print(format_pivot(summary, value, list(dict.fromkeys(row_truth(r) for r in rows))))
    elif args.command == "run":
        from .configurations import describe, get, names
        if args.config == ["list"]:
            print(describe())
            return 0
        configs = names() if args.config == ["all"] else tuple(args.config)
        for c in configs:
            get(c)  # an unknown name is an error before anything is loaded or flown
        from .runner import format_table, load_artefacts, run_experiment, write_json
        if args.duration is not None and not args.duration > 0:
            raise ValueError(f"--duration must be a positive flight time [s], got "
                             f"{args.duration:g}")
        _check_outputs((args.json, "--json", False), (args.html, "--html", False),
                       (args.plots, "--plots", True))
        basis, metric = load_artefacts(args.model, args.metric)
        scenarios = None
        backend = args.backend or "ipopt"
        if args.scenario is not None:
            from .config import load_scenario
            scenarios = [load_scenario(args.scenario)]
            backend = args.backend or scenarios[0].mpc.backend
        runs = run_experiment(args.experiment, configs, backend, args.html, args.plots,
                              duration=args.duration, scenarios=scenarios, basis=basis,
                              metric=metric)
        print(format_table(runs))
        if args.json:
            write_json(runs, args.json, args.experiment, backend)
            print(f"wrote {args.json}")
        if args.html:
            print(f"wrote {args.html}")
        if args.plots:
            print(f"wrote plots to {args.plots}")
    elif args.command == "train":
        from .datagen import report, train_model
        from .learning.dataset import DatasetConfig
        from .learning.training import TrainingConfig
        _check_outputs((args.output, "--output", False), (args.save_dataset, "--save-dataset",
                                                          False))
        kwargs = {"seed": args.seed, "discriminator": not args.no_discriminator}
        if args.steps is not None:
            kwargs["steps"] = args.steps
        out = train_model(args.output, DatasetConfig(seed=args.seed), TrainingConfig(**kwargs),
                          dataset_path=args.dataset, save_dataset=args.save_dataset)
        print(report(out))
    elif args.command == "ccm":
        from .ccm.command import synthesize_and_report
        from .ccm.synthesis import SynthesisConfig
        _check_outputs((args.output, "--output", False))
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
