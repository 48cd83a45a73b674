"""The ``drake-mlmpc`` command: it parses and dispatches; each subcommand is one small
function over the library (:data:`COMMANDS`).

Exit codes: 0 done; 1 bad input (a file, a field or a value: one line ``error: ...``
naming it, before anything is flown); 2 a usage error (an unknown option, a missing or
malformed argument: argparse's usage line); 130 interrupted (Ctrl-C; rerun to resume).
The global flags ``--debug``, ``--quiet`` and ``--verbose`` go before or after the
subcommand.
"""

from __future__ import annotations

import argparse
import logging
import sys
from dataclasses import dataclass
from typing import Callable, Dict, Optional, Sequence

from . import __version__
from .flight.metrics import REGISTRY as METRICS
from .report import glossary
from .core.moved import module_getattr as _module_getattr

EXIT_CODES = ("exit codes: 0 done; 1 bad input (one line 'error: ...' naming the file, field "
              "or value); 2 usage error; 130 interrupted (rerun the same command to resume)")


def _global_flags(parser: argparse.ArgumentParser, default) -> None:
    """--debug, --quiet and --verbose, on the main parser (``default`` False) and on every
    subcommand (``default`` SUPPRESS, so that a flag given before the subcommand stays)."""
    parser.add_argument("--debug", action="store_true", default=default,
                        help="show the full traceback of an error")
    parser.add_argument("--quiet", action="store_true", default=default,
                        help="no progress bars and no warnings: results and errors only")
    parser.add_argument("--verbose", action="store_true", default=default,
                        help="also the informational messages of Drake and its solvers")


def _add_run(p: argparse.ArgumentParser) -> None:
    # The names below are the registries' (checked by _run_choices when run runs, so that
    # the parser imports none of them); tests/test_cli_speed.py keeps the help's lists whole.
    p.add_argument("experiment",
                   help="the experiment: figure8, landing, obstacles or binding (those of "
                        "drake_mlmpc.scenario.experiments)")
    p.add_argument("--config", nargs="+", default=["all"], metavar="NAME",
                   help="configurations to fly: names of drake_mlmpc.flight.configurations "
                        "('--config list' prints them with their descriptions), a builder's "
                        "import path 'package.module:function', or 'all' (default)")
    p.add_argument("--backend", default=None, metavar="NAME",
                   help="planner back end: ipopt, sqp or rti (those of "
                        "drake_mlmpc.planner.backends; default: ipopt; with --scenario, the "
                        "file's)")
    p.add_argument("--truth", default=None, metavar="KIND",
                   help="fly the scenarios under this truth: a name of "
                        "drake_mlmpc.scenario.truths, a factory 'package.module:function', "
                        "or 'list' to print the truths "
                        "(default: each scenario's own, in-class)")
    p.add_argument("--scenario", default=None, metavar="FILE",
                   help="fly this scenario file (YAML: one scenario or a list, see "
                        "drake_mlmpc.scenario.files) instead of the experiment's scenarios; "
                        "the experiment names the outputs")
    p.add_argument("--model", default=None, metavar="FILE",
                   help="learned disturbance model (.npz from 'drake-mlmpc train'; "
                        "default: the shipped one)")
    p.add_argument("--metric", default=None, metavar="FILE",
                   help="contraction metric (.npz from 'drake-mlmpc ccm'; default: the "
                        "shipped one)")
    p.add_argument("--json", default=None, metavar="FILE",
                   help="write the results as JSON here (layout drake-mlmpc/run/6)")
    p.add_argument("--html", default=None, metavar="FILE",
                   help="write a standalone Meshcat replay of the first scenario, every "
                        "configuration in its colour, with a legend and the time")
    p.add_argument("--plots", default=None, metavar="DIR",
                   help="folder for the PNG plots (three per scenario)")
    p.add_argument("--save-scenario", default=None, metavar="FILE",
                   help="write each scenario as flown (YAML, every field); --scenario FILE "
                        "flies them again")
    p.add_argument("--timeseries", default=None, metavar="FILE",
                   help="write every logged signal with its time base and units, one group "
                        "per configuration and scenario (.npz; CSV if FILE ends in .csv)")
    p.add_argument("--duration", type=float, default=None, help="override the flight time [s]")
    p.add_argument("--vehicle", default=None, metavar="KIND",
                   help="fly this vehicle model: realistic (rotor lag and limits, an IMU, the "
                        "state late; the default) or ideal (thrust as commanded, the state at "
                        "once: every release's vehicle up to 0.10) (those of "
                        "drake_mlmpc.model.params.VEHICLE_KINDS; default: each scenario's own)")


def _add_campaign(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="campaign spec (YAML)")
    p.add_argument("--output", default=None,
                   help="results table (CSV; default: the spec's 'output', else "
                        "out/<name>.csv); runs already in it are not rerun")
    _add_executor(p)
    p.add_argument("--limit", type=int, default=None, metavar="N",
                   help="run at most this many new runs")
    p.add_argument("--model", default=None, metavar="FILE",
                   help="learned disturbance model (overrides the spec's 'model')")
    p.add_argument("--metric", default=None, metavar="FILE",
                   help="contraction metric (overrides the spec's 'metric')")


def _add_executor(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: one per CPU)")
    p.add_argument("--scheduler", default=None,
                   help="run on a Dask distributed cluster at tcp://HOST:PORT instead")


def _add_tube(p: argparse.ArgumentParser) -> None:
    p.add_argument("action", choices=["calibrate", "test"],
                   help="calibrate: fly the spec's campaign and write the tube; test: fly it "
                        "and report each --tube's held-out coverage")
    p.add_argument("spec", help="campaign spec (YAML) with a 'tube' block: delta, shape_runs, "
                                "output, normalisation (none | covariance)")
    p.add_argument("--tube", nargs="+", default=[], metavar="FILE",
                   help="test: the tube files to score (default: the spec's tube.files)")
    p.add_argument("--delta", type=float, default=None,
                   help="calibrate: the miscoverage 1 - coverage (overrides tube.delta)")
    p.add_argument("--output", default=None, metavar="FILE",
                   help="calibrate: the tube file (.npz, with a .json beside it; "
                        "overrides tube.output)")
    p.add_argument("--normalisation", choices=["none", "covariance"], default=None,
                   help="calibrate: divide the errors by the estimated force's standard "
                        "deviation sigma_F before scoring (overrides tube.normalisation)")
    p.add_argument("--score", choices=["flown", "horizon", "within"], default=None,
                   help="calibrate: the flown path's error, one margin for every knot "
                        "(flown), every knot's k-step error (horizon) or only the error to "
                        "the flown plan at knot 0 (within); overrides tube.score")
    _add_executor(p)


def _add_summary(p: argparse.ArgumentParser) -> None:
    p.add_argument("table", help="results table (CSV) written by 'drake-mlmpc campaign'")
    p.add_argument("--reference", default=None,
                   help="configuration the paired RMSE ratios are against (default: ml-mpc "
                        "when the table holds it; '' for none)")
    p.add_argument("--pivot", nargs="*", default=[],
                   choices=[m for m in METRICS.names() if METRICS.get(m).summary == "mean_ci"]
                   + ["ratio"],
                   help="print a configuration x truth table per scenario of each of these "
                        "instead of the summary's tables")


def _add_train(p: argparse.ArgumentParser) -> None:
    p.add_argument("--output", default="out/disturbance_model.npz",
                   help="model file (drake_mlmpc/data/disturbance_model.npz regenerates the "
                        "shipped one)")
    p.add_argument("--dataset", default=None, metavar="FILE",
                   help="load D_meta from this .npz instead of generating it")
    p.add_argument("--save-dataset", default=None, metavar="FILE",
                   help="also save the generated D_meta (.npz)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of D_meta's winds and trajectories and of training (default 0)")
    p.add_argument("--steps", type=int, default=None,
                   help="DAIML gradient steps (default: TrainingConfig's)")
    p.add_argument("--restarts", type=int, default=1, metavar="K",
                   help="train K times (training seeds --seed ... --seed + K - 1) and keep the "
                        "phi with the lowest held-out MSE against the measured y (default 1)")
    p.add_argument("--no-discriminator", action="store_true",
                   help="train without DAIML's adversarial condition discriminator")


#: ``dataset simulate``'s noise levels and default lag: flight.datagen's LOG_NOISE and
#: ESTIMATOR_LAG, written here because flight.datagen imports the simulator and the
#: learning stack (tests/test_cli_speed.py checks that they agree).
SIMULATED_LOG_NOISE = ("campaign", "dataset", "none")
SIMULATED_LOG_LAG = 0.01


def _add_dataset(p: argparse.ArgumentParser) -> None:
    from .flightlogs import formats  # the registry of log kinds, light (numpy at most)
    from .flightlogs.records import GAP_POLICIES, MAX_GAP, RATE, TRIM
    kinds = list(formats.names())
    p.add_argument("source", choices=kinds + ["simulate"],
                   help="".join(f"{k}: {formats.get(k).description}; " for k in kinds)
                        .replace("%", "%%")
                        + "simulate: fly D_meta's conditions and write each as a PX4 log into "
                          "--output (a folder)")
    p.add_argument("files", nargs="*", metavar="FILE",
                   help=f"the flight logs ({', '.join(kinds)})")
    p.add_argument("--output", required=True,
                   help="the D_meta file (.npz) that 'train --dataset' reads; simulate: the "
                        "folder of the logs")
    p.add_argument("--mass", type=float, default=None, metavar="KG",
                   help="the vehicle's mass, which scales PX4's normalised thrust to newtons "
                        "and y (default: the library's vehicle, 1.0 kg)")
    p.add_argument("--hover-thrust", type=float, default=None, metavar="T",
                   help="ulog: the normalised thrust that hovers the vehicle, instead of the "
                        "log's hover_thrust_estimate (or MPC_THR_HOVER in older logs)")
    p.add_argument("--condition", nargs="+", default=None, metavar="NAME",
                   help="one condition name per file, in order; files may share one "
                        "(default: each file its own, named after it)")
    p.add_argument("--held-out", nargs="+", default=[], metavar="NAME",
                   help="conditions kept out of training, to evaluate on")
    p.add_argument("--rate", type=float, default=RATE, metavar="HZ",
                   help=f"the uniform time base the signals are resampled to (default {RATE:g})")
    p.add_argument("--max-gap", type=float, default=MAX_GAP, metavar="S",
                   help=f"longest interval between two samples of a signal inside an airborne "
                        f"segment (default {MAX_GAP:g} s)")
    p.add_argument("--on-gap", choices=GAP_POLICIES, default="refuse",
                   help="a longer gap: refuse the file (default) or split the segment there")
    p.add_argument("--trim", type=float, default=TRIM, metavar="S",
                   help=f"time cut from each end of an airborne segment (default {TRIM:g} s)")
    p.add_argument("--fd-half-window", type=int, default=2, metavar="N",
                   help="samples each side of y's central velocity difference (default 2: "
                        "+-20 ms at 100 Hz)")
    p.add_argument("--noise", choices=SIMULATED_LOG_NOISE, default="dataset",
                   help="simulate: the sensor noise (none; dataset: D_meta's own, the "
                        "default; campaign: the campaigns')")
    p.add_argument("--lag", type=float, default=None, metavar="S",
                   help=f"simulate: the estimator's lag (default {SIMULATED_LOG_LAG:g} s)")
    p.add_argument("--seed", type=int, default=0,
                   help="simulate: D_meta's seed (default 0, the shipped model's)")


def _add_export(p: argparse.ArgumentParser) -> None:
    p.add_argument("--onnx", nargs=2, required=True, metavar=("MODEL", "OUTPUT"),
                   help="write the model's phi(x, x_r) as an ONNX graph (needs the onnx "
                        "extra); the layout is in docs/flight-logs.md")


def _add_ccm(p: argparse.ArgumentParser) -> None:
    p.add_argument("--output", default="out/contraction_metric.npz",
                   help="metric file (drake_mlmpc/data/contraction_metric.npz regenerates the "
                        "shipped one)")
    p.add_argument("--nu-max", type=float, default=None,
                   help="upper bound on the metric's scale nu [-] (default: SynthesisConfig's)")
    p.add_argument("--alphas", type=float, nargs="+", default=None, metavar="ALPHA",
                   help="contraction rates to search [1/s] (default: SynthesisConfig's)")


def _add_benchmark(p: argparse.ArgumentParser) -> None:
    p.add_argument("--duration", type=float, default=16.0,
                   help="figure-8 length [s] (default 16)")


# -- the subcommands ---------------------------------------------------------------------------

def _check_outputs(*outputs) -> None:
    """(path or None, label, is_folder) each: every output is writable before a run."""
    from .core.files import check_writable
    for path, label, folder in outputs:
        if path is not None:
            check_writable(path, label, folder)


def _run_choices(args) -> list:
    """(argument, value, the names it takes) for each of ``run``'s arguments that names an
    entry of a registry, read when ``run`` runs (its parser imports no registry)."""
    from .planner.backends import names as backend_names
    from .model.params import VEHICLE_KINDS
    from .scenario.experiments import EXPERIMENTS
    return [("experiment", args.experiment, list(EXPERIMENTS)),
            ("--backend", args.backend, list(backend_names())),
            ("--vehicle", args.vehicle, list(VEHICLE_KINDS))]


def _cmd_run(args) -> int:
    from .scenario import truths
    from .flight.configurations import describe, get, names
    if args.config == ["list"] or args.truth == "list":
        print(describe() if args.config == ["list"] else truths.describe())
        return 0
    configs = names() if args.config == ["all"] else tuple(args.config)
    for c in configs:
        get(c)  # an unknown name is an error before anything is loaded or flown
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"--duration must be a positive flight time [s], got {args.duration:g}")
    _check_outputs((args.json, "--json", False), (args.html, "--html", False),
                   (args.plots, "--plots", True), (args.save_scenario, "--save-scenario", False),
                   (args.timeseries, "--timeseries", False))
    from .flight.artefacts import load_artefacts
    from .scenario.experiments import choose_scenarios
    from .report.comparison import run_experiment
    from .report.tables import format_table, write_outputs
    scenarios, backend = choose_scenarios(args.experiment, args.scenario, args.backend,
                                          args.truth, args.vehicle)
    basis, metric = load_artefacts(args.model, args.metric)
    runs = run_experiment(args.experiment, configs, backend, args.html, args.plots,
                          duration=args.duration, scenarios=scenarios, basis=basis,
                          metric=metric)
    print(format_table(runs))
    written = write_outputs(runs, args.experiment, backend, json=args.json,
                            scenarios=args.save_scenario, timeseries=args.timeseries)
    for path in written + ([args.html] if args.html else []):
        print(f"wrote {path}")
    if args.plots:
        print(f"wrote plots to {args.plots}")
    return 0


def _cmd_campaign(args) -> int:
    from .campaign import (campaign_reference, expand_campaign, format_summary, grid_notes,
                           load_campaign, make_executor, run_campaign, summarize)
    spec = load_campaign(args.spec)
    for key in ("model", "metric"):
        if getattr(args, key) is not None:
            spec[key] = getattr(args, key)
    output = args.output or spec.get("output") or f"out/{spec.get('name', 'campaign')}.csv"
    _check_outputs((output, "campaign table", False))
    executor = make_executor(args.workers, args.scheduler)
    try:
        rows = run_campaign(spec, output, executor, limit=args.limit)
    finally:
        if hasattr(executor, "close"):
            executor.close()
    reference = campaign_reference(spec)
    summary = summarize(rows, reference)
    print(format_summary(summary, reference))
    for line in grid_notes(rows, summary, expected=len(expand_campaign(spec))):
        print(line)
    print(f"wrote {output} ({len(rows)} runs)")
    return 0


def _cmd_tube(args) -> int:
    from .campaign import load_campaign
    from .campaign.tube import calibrate_campaign, test_campaign
    spec = load_campaign(args.spec)
    if args.action == "test":
        lines = test_campaign(spec, args.spec, args.tube, args.workers, args.scheduler)
    else:
        lines = calibrate_campaign(spec, args.spec, args.delta, args.output, args.normalisation,
                                   args.score, args.workers, args.scheduler)
    print("\n".join(lines))
    return 0


def _cmd_summary(args) -> int:
    from .campaign import (format_pivot, format_summary, grid_notes, paired_reference,
                           read_results, row_truth, summarize)
    problems = []
    rows = read_results(args.table, problems, one_model=True)
    for line in problems:
        print(line, file=sys.stderr)
    reference = paired_reference(rows, args.reference)
    summary = summarize(rows, reference)
    if not args.pivot:
        print(format_summary(summary, reference))
    for i, value in enumerate(args.pivot):  # --pivot: the pivots in place of the summary
        if i:
            print()
        if value == "ratio" and reference is None:
            print("(no ratio pivot: the table holds no reference configuration; name one with "
                  "--reference)")
            continue
        print(format_pivot(summary, value, list(dict.fromkeys(row_truth(r) for r in rows))))
    for line in grid_notes(rows, summary):
        print(line)
    return 0


def _cmd_train(args) -> int:
    from .flight.datagen import report, train_model
    from .learning.dataset import DatasetConfig
    from .learning.training import TrainingConfig
    _check_outputs((args.output, "--output", False), (args.save_dataset, "--save-dataset", False))
    kwargs = {"seed": args.seed, "discriminator": not args.no_discriminator}
    if args.steps is not None:
        kwargs["steps"] = args.steps
    out = train_model(args.output, DatasetConfig(seed=args.seed), TrainingConfig(**kwargs),
                      dataset_path=args.dataset, save_dataset=args.save_dataset,
                      restarts=args.restarts)
    print(report(out))
    return 0


def _cmd_dataset(args) -> int:
    from .model.params import QuadrotorParams
    params = QuadrotorParams() if args.mass is None else QuadrotorParams(mass=args.mass)
    if args.source == "simulate":
        from .flight.datagen import ESTIMATOR_LAG, write_flight_logs
        from .learning.dataset import DatasetConfig
        if args.files:
            raise ValueError(f"simulate takes no files, got {args.files}")
        _check_outputs((args.output, "--output", True))
        logs = write_flight_logs(args.output, DatasetConfig(seed=args.seed), params,
                                 args.noise, ESTIMATOR_LAG if args.lag is None else args.lag)
        for log in logs:
            print(f"wrote {log.path}" + ("   (held out in D_meta)" if log.held_out else ""))
        held = [log.label for log in logs if log.held_out]
        print("D_meta of them: drake-mlmpc dataset ulog "
              + " ".join(log.path for log in logs) + " --condition "
              + " ".join(log.label for log in logs) + " --held-out " + " ".join(held)
              + " --trim 0 --output D.npz   (--trim 0: a simulated vehicle never touches "
              "down)")
        return 0
    from .flightlogs import dataset_from_logs
    from .flightlogs.records import LogOptions
    from .flightlogs.report import format_dataset
    if not args.files:
        raise ValueError(f"dataset {args.source}: no flight log given")
    _check_outputs((args.output, "--output", False))
    options = LogOptions(rate=args.rate, max_gap=args.max_gap, on_gap=args.on_gap,
                         trim=args.trim, fd_half_window=args.fd_half_window)
    dataset, notes = dataset_from_logs(args.files, args.source, args.condition, args.held_out,
                                       params, options, args.hover_thrust)
    dataset.save(args.output)
    print(format_dataset(dataset, notes, mass_given=args.mass is not None))
    print(f"wrote {args.output}")
    return 0


def _cmd_export(args) -> int:
    from .learning.basis import load_model
    from .learning.onnx_export import export_onnx
    model, output = args.onnx
    basis = load_model(model)
    _check_outputs((output, "--onnx OUTPUT", False))
    try:
        export_onnx(basis, output)
    except ImportError as err:  # the optional extra is not installed
        raise ValueError(str(err)) from err
    print(f"wrote {output}: phi(state (K, 9), surface (K, 6)) -> (K, 3, {basis.h}), float64")
    return 0


def _cmd_ccm(args) -> int:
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
    return 0


def _cmd_benchmark(args) -> int:
    from .report.timing import print_planner_benchmark
    print_planner_benchmark(duration=args.duration)
    return 0


@dataclass(frozen=True)
class Command:
    """A subcommand: its name, one line of help, its options, what it does, the tables it
    prints (explained at the end of its --help) and, for the arguments that take a
    registry's names, ``choices(args)``: (argument, value, names) each, checked before it
    runs (argparse's usage error on a name not among them)."""

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    handler: Callable[[argparse.Namespace], int]
    tables: tuple = ()
    choices: Optional[Callable[[argparse.Namespace], Sequence[tuple]]] = None


#: The subcommands, in the order --help lists them.
COMMANDS = (
    Command("run", "the paper's experiments (figure8, landing, obstacles) and the binding "
                   "courses (binding)", _add_run, _cmd_run,
            (glossary.RUN_TABLE, glossary.RUN_METRICS), _run_choices),
    Command("campaign", "a Monte-Carlo campaign from a YAML spec (scenarios x truths x winds x "
            "seeds x configurations)", _add_campaign, _cmd_campaign,
            (glossary.SUMMARY_ACCURACY, glossary.SUMMARY_FAULTS)),
    Command("tube", "calibrate the planner's tube by split conformal prediction on a campaign, "
            "or test a tube's coverage on one", _add_tube, _cmd_tube, (glossary.TUBE_TABLE,)),
    Command("summary", "summarise a campaign's results table again: per scenario, truth and "
            "configuration, with 95 %% intervals", _add_summary, _cmd_summary,
            (glossary.SUMMARY_ACCURACY, glossary.SUMMARY_FAULTS, glossary.PIVOT)),
    Command("train", "generate D_meta, train phi with DAIML, save the model", _add_train,
            _cmd_train),
    Command("dataset", "D_meta from flight logs (PX4 ULog or CSV), or D_meta's conditions "
            "flown and written as PX4 logs", _add_dataset, _cmd_dataset,
            (glossary.DATASET_TABLE,)),
    Command("export", "write a trained model's phi for the vehicle (ONNX)", _add_export,
            _cmd_export),
    Command("ccm", "synthesize and verify the contraction metric (Problem 1)", _add_ccm,
            _cmd_ccm),
    Command("benchmark", "planner solve times and closed-loop real-time factor", _add_benchmark,
            _cmd_benchmark),
)


def build_parser() -> argparse.ArgumentParser:
    """The command's parser, every subcommand on it (``subcommand_parsers``: each by name).
    Building it imports no registry, and so neither Drake nor torch nor a solver: each
    subcommand imports what it needs when it runs."""
    parser = argparse.ArgumentParser(
        prog="drake-mlmpc", description="drake-mlmpc: disturbance-aware quadrotor planning "
        "and control (meta-learning augmented MPC on Drake)",
        epilog="'drake-mlmpc figure8 ...' is short for 'drake-mlmpc run figure8 ...'. "
               + EXIT_CODES + ".")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    _global_flags(parser, False)
    sub = parser.add_subparsers(dest="command", required=True)
    parser.subcommand_parsers = sub.choices
    import textwrap
    for command in COMMANDS:
        epilog = textwrap.fill(EXIT_CODES, 96)
        if command.tables:
            epilog = ("the columns of its tables:\n" + glossary.explain(*command.tables)
                      + "\n\n" + epilog)
        p = sub.add_parser(command.name, help=command.help,
                           description=textwrap.fill(command.help.replace("%%", "%"), 96),
                           epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)
        command.add_arguments(p)
        _global_flags(p, argparse.SUPPRESS)
    return parser


def help_pages() -> Dict[str, str]:
    """Every --help page: "" for the command's own, then one per subcommand."""
    import contextlib
    import io
    parser = build_parser()
    pages = {}
    for argv in [[]] + [[c.name] for c in COMMANDS]:
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            try:
                parser.parse_args(argv + ["--help"])
            except SystemExit:
                pass
        pages[" ".join(argv)] = buffer.getvalue().replace("\t", " ")
    return pages


def main(argv=None) -> int:
    """Runs the command; a known error (a bad file, a bad value) prints ``error: ...`` and
    returns 1 (``--debug``: raises it with its traceback); a usage error exits 2."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["figure8"]:
        argv = ["run"] + argv
    parser = build_parser()
    args = parser.parse_args(argv)
    command = next(c for c in COMMANDS if c.name == args.command)
    _check_choices(parser.subcommand_parsers[command.name], command, args)
    if args.quiet and args.verbose:
        parser.error("--quiet and --verbose exclude each other")
    _configure_output(args.quiet, args.verbose)
    try:
        return command.handler(args)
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


def _check_choices(parser: argparse.ArgumentParser, command: Command, args) -> None:
    """A value of ``command.choices`` not among its names: ``parser``'s usage error, worded
    as argparse words an invalid choice (exit 2)."""
    for argument, value, names in (command.choices(args) if command.choices else ()):
        if value is not None and value not in names:
            parser.error(f"argument {argument}: invalid choice: {value!r} (choose from "
                         f"{', '.join(map(repr, names))})")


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
    from .core.progress import set_quiet
    level = logging.ERROR if quiet else logging.INFO if verbose else logging.WARNING
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
    logging.basicConfig(level=level, handlers=[handler], force=True)
    for name in ("drake", "drake_mlmpc"):
        logging.getLogger(name).setLevel(level)
    set_quiet(quiet)


# Names this module held before 0.5 import from their new places, with a warning.
__getattr__ = _module_getattr("drake_mlmpc.cli")


if __name__ == "__main__":
    sys.exit(main())
