"""Monte-Carlo campaigns: a grid of scenarios x truths x wind conditions x seeds x configurations.

A campaign spec (YAML, or the same dict)::

    name: reliability
    configurations: [ml-mpc]          # names of drake_mlmpc.configurations (--config list)
    backend: rti                      # ipopt | sqp | rti (rti re-plans at 50 Hz)
    seeds: 50                         # 0..49, an explicit list, or {start: 100, count: 50}
    scenarios:                        # scenario files' contents (see drake_mlmpc.config)
      - {preset: figure8}
      - {preset: obstacles}
    winds:                            # one grid axis; drawn per seed where a range is given
      - {speed: [0.0, 12.0], direction: random}
    truths:                           # optional axis: named scenario overrides, drawn per seed
      - {name: in-class}
      - {name: dryden, truth: {kind: dryden, turbulence: moderate}}
      - {name: mismatch, true_quadrotor: {mass: {uniform: [1.1, 1.2]}}}
    noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
    model: out/model.npz              # optional: a model and a metric of your own (paths
    metric: out/metric.npz            # relative to the spec file); default: the shipped ones

A scenario entry may carry its own ``winds`` list, which replaces the spec's for it. A
truth is a name and the fields it changes in the run's scenario (merged at any depth, over
the drawn wind); a value ``{uniform: [lo, hi]}`` or ``{choice: [a, b, ...]}`` is drawn per
seed. Each run draws its wind (a speed uniform in a ``[lo, hi]`` range, a ``random``
horizontal direction), its truth's values, its sensor noise and its turbulence from its
seed only, so a run's numbers do not depend on which worker ran it or in what order. Runs go through an executor (a local
process pool, or Dask distributed for a cluster) and stream into one CSV row each as they
finish; a rerun with the same output skips the runs already in it.
"""

from __future__ import annotations

import csv
import logging
import itertools
import math
import os
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from typing import Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .config import ScenarioFileError, read_yaml, scenario_from_dict
from .configurations import names as configuration_names

#: Columns of the results table, in order.
COLUMNS = ("run_id", "scenario", "truth", "configuration", "backend", "wind_index", "seed",
           "wind_speed", "wind_direction_x", "wind_direction_y", "wind_direction_z",
           "duration", "crashed", "error", "nan_state", "rmse", "max_error", "final_error",
           "min_clearance", "obstacle_contacts", "bound_coverage", "fallbacks", "overruns",
           "saturated_samples", "skipped_estimator_updates", "solves",
           "solve_time_median_ms", "wall_time", "realtime_factor", "model", "metric",
           "time_to_goal", "tube", "heuristic_tube_exceeded", "heuristic_tube_width",
           "calibrated_tube_exceeded", "calibrated_tube_width", "plan_errors",
           "plan_errors_cov")
#: Text columns (the rest are numbers).
TEXT_COLUMNS = ("run_id", "scenario", "truth", "configuration", "backend", "error", "model",
                "metric", "tube", "plan_errors", "plan_errors_cov")
#: Columns that depend on the machine, not on the run's inputs.
TIMING_COLUMNS = ("solve_time_median_ms", "wall_time", "realtime_factor")
BACKENDS = ("ipopt", "sqp", "rti")
NOISE_KEYS = ("position_noise", "velocity_noise", "attitude_noise", "rate_noise", "noise_period")


class CampaignSpecError(ValueError):
    """A campaign spec that cannot be run; the message names the offending key."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: plain data, so that it can be sent to any worker."""

    run_id: str
    scenario: dict
    scenario_name: str
    configuration: str
    backend: str
    wind_index: int
    wind: dict
    seed: int
    noise: dict
    model: Optional[str] = None
    metric: Optional[str] = None
    truth_name: str = "in-class"
    truth: dict = field(default_factory=dict)


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise CampaignSpecError(message)


def expand_campaign(spec: Mapping) -> List[RunSpec]:
    """The runs of a campaign spec, validated (every scenario is built once here)."""
    _check(isinstance(spec, Mapping), f"campaign: expected a mapping, got {spec!r}")
    known = {"name", "configurations", "backend", "seeds", "scenarios", "winds", "noise",
             "output", "model", "metric", "truths", "reference", "tube"}
    for key in spec:
        _check(key in known, f"campaign: unknown key {key!r}; expected one of {sorted(known)}")
    configs = spec.get("configurations", ["ml-mpc"])
    _check(isinstance(configs, (list, tuple)) and len(configs) > 0,
           f"campaign.configurations: expected a non-empty list, got {configs!r}")
    known_configs = configuration_names()
    for c in configs:
        _check(c in known_configs, f"campaign.configurations: unknown configuration {c!r}; "
                                   f"expected one of {list(known_configs)}")
    files = {}
    for key in ("model", "metric"):
        value = spec.get(key)
        _check(value is None or (isinstance(value, str) and value != ""),
               f"campaign.{key}: expected a file path, got {value!r}")
        files[key] = value
    backend = spec.get("backend", "rti")
    _check(backend in BACKENDS, f"campaign.backend: expected one of {list(BACKENDS)}, "
                                f"got {backend!r}")
    seeds = spec.get("seeds", 1)
    if isinstance(seeds, Mapping):
        _check(set(seeds) == {"start", "count"} and
               all(isinstance(seeds[k], int) and not isinstance(seeds[k], bool)
                   for k in ("start", "count")) and seeds["start"] >= 0 and seeds["count"] >= 1,
               f"campaign.seeds: expected {{start: first seed >= 0, count: >= 1}}, got {seeds!r}")
        seeds = list(range(seeds["start"], seeds["start"] + seeds["count"]))
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        _check(seeds >= 1, f"campaign.seeds: expected a positive count, got {seeds!r}")
        seeds = list(range(seeds))
    _check(isinstance(seeds, (list, tuple)) and len(seeds) > 0 and
           all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds),
           f"campaign.seeds: expected a count or a list of non-negative integers, got {seeds!r}")
    scenarios = spec.get("scenarios")
    _check(isinstance(scenarios, (list, tuple)) and len(scenarios) > 0,
           f"campaign.scenarios: expected a non-empty list of scenarios, got {scenarios!r}")
    winds = _check_winds(spec.get("winds", [{}]), "campaign.winds")
    built, scenario_winds = [], []
    for i, sc in enumerate(scenarios):
        _check(isinstance(sc, Mapping), f"campaign.scenarios[{i}]: expected a mapping, got {sc!r}")
        sc = dict(sc)
        scenario_winds.append(_check_winds(sc.pop("winds"), f"campaign.scenarios[{i}].winds")
                              if "winds" in sc else winds)
        try:
            built.append((sc, scenario_from_dict(sc, f"campaign.scenarios[{i}]")))
        except ScenarioFileError as err:
            raise CampaignSpecError(str(err)) from err
    names = [b.name for _, b in built]
    _check(len(set(names)) == len(names),
           f"campaign.scenarios: scenario names must differ, got {names}; set 'name'")
    truths = spec.get("truths", [{"name": "in-class"}])
    _check(isinstance(truths, (list, tuple)) and len(truths) > 0 and
           all(isinstance(t, Mapping) and isinstance(t.get("name"), str) and t["name"]
               for t in truths),
           f"campaign.truths: expected a non-empty list of mappings with a 'name', got "
           f"{truths!r}")
    truth_names = [t["name"] for t in truths]
    _check(len(set(truth_names)) == len(truth_names),
           f"campaign.truths: truth names must differ, got {truth_names}")
    noise = dict(spec.get("noise", {}) or {})
    for key in noise:
        _check(key in NOISE_KEYS, f"campaign.noise: unknown key {key!r}; expected one of "
                                  f"{list(NOISE_KEYS)}")
    reference = spec.get("reference")
    _check(reference is None or reference in configs,
           f"campaign.reference: expected one of the campaign's configurations {list(configs)}, "
           f"got {reference!r}")
    runs = []
    for (sc, _), name, sc_winds in zip(built, names, scenario_winds):
        for truth in truths:
            overrides = {k: v for k, v in truth.items() if k != "name"}
            for wi, w in enumerate(sc_winds):
                for seed in seeds:
                    for config in configs:
                        runs.append(RunSpec(
                            f"{name}|{truth['name']}|{config}|{backend}|wind{wi}|seed{seed}",
                            sc, name, config, backend, wi, dict(w), int(seed), noise,
                            truth_name=truth["name"], truth=overrides, **files))
            # Every (scenario, truth, wind) combination must make a valid run for every value
            # its draws can take: each choice, both ends of each range (and the first seed's
            # wind and draws).
            for wi in range(len(sc_winds)):
                first = next(r for r in runs if r.scenario_name == name and r.wind_index == wi
                             and r.truth_name == truth["name"])
                where = f"campaign.truths[{truth_names.index(truth['name'])}] ({truth['name']!r})"
                for variant in [overrides] + _extremes(overrides, where):
                    try:
                        run_scenario(replace(first, truth=variant))
                    except (ScenarioFileError, ValueError, TypeError) as err:
                        raise CampaignSpecError(f"{where} on {name!r}: {err}") from err
    return runs


def _check_winds(winds, path: str) -> list:
    _check(isinstance(winds, (list, tuple)) and len(winds) > 0,
           f"{path}: expected a non-empty list, got {winds!r}")
    for i, w in enumerate(winds):
        _check(isinstance(w, Mapping), f"{path}[{i}]: expected a mapping, got {w!r}")
        draw_wind(w, 0, f"{path}[{i}]")  # validates
    return list(winds)


def draw_values(value, rng: np.random.Generator, path: str = "truth"):
    """``value`` with every ``{uniform: [lo, hi]}`` drawn uniformly and every
    ``{choice: [a, b, ...]}`` replaced by one of its items (itself drawn), at any depth."""
    if isinstance(value, Mapping):
        if set(value) == {"uniform"}:
            bounds = value["uniform"]
            _check(isinstance(bounds, (list, tuple)) and len(bounds) == 2 and
                   all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds)
                   and bounds[0] <= bounds[1],
                   f"{path}.uniform: expected [lo, hi] with lo <= hi, got {bounds!r}")
            return float(rng.uniform(bounds[0], bounds[1]))
        if set(value) == {"choice"}:
            items = value["choice"]
            _check(isinstance(items, (list, tuple)) and len(items) > 0,
                   f"{path}.choice: expected a non-empty list, got {items!r}")
            k = int(rng.integers(len(items)))
            return draw_values(items[k], rng, f"{path}.choice[{k}]")
        return {k: draw_values(v, rng, f"{path}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [draw_values(v, rng, f"{path}[{i}]") for i, v in enumerate(value)]
    return value


def _extremes(value, path: str, limit: int = 256) -> list:
    """Every combination of the values ``value``'s draws can take at their extremes: each
    item of a ``choice``, each end of a ``uniform``; at most ``limit`` combinations."""
    if isinstance(value, Mapping):
        if set(value) == {"uniform"}:
            draw_values(value, np.random.default_rng(0), path)  # validates the bounds
            return [float(value["uniform"][0]), float(value["uniform"][1])]
        if set(value) == {"choice"}:
            draw_values(value, np.random.default_rng(0), path)
            out = []
            for k, item in enumerate(value["choice"]):
                out += _extremes(item, f"{path}.choice[{k}]", limit) or [item]
            return out
        keys = list(value)
        options = [_extremes(value[k], f"{path}.{k}", limit) or [value[k]] for k in keys]
        if all(len(o) == 1 and o[0] is value[k] for o, k in zip(options, keys)):
            return []
        combos = [dict(zip(keys, c)) for c in itertools.islice(itertools.product(*options),
                                                               limit)]
        return combos
    if isinstance(value, (list, tuple)):
        options = [_extremes(v, f"{path}[{i}]", limit) or [v] for i, v in enumerate(value)]
        if all(len(o) == 1 and o[0] is v for o, v in zip(options, value)):
            return []
        return [list(c) for c in itertools.islice(itertools.product(*options), limit)]
    return []


def _merge(base: dict, changes: Mapping) -> dict:
    """``base`` with ``changes`` merged in at any depth (mappings merge, the rest replaces)."""
    out = dict(base)
    for key, value in changes.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def draw_wind(wind: Mapping, seed: int, path: str = "wind") -> dict:
    """A WindProfile dict for a run: ``speed: [lo, hi]`` drawn uniformly and
    ``direction: random`` drawn uniformly in the horizontal plane, from ``seed``."""
    rng = np.random.default_rng((int(seed), 7))
    out = dict(wind)
    speed = out.get("speed")
    if isinstance(speed, (list, tuple)):
        from .params import MAX_WIND_SPEED
        _check(len(speed) == 2 and all(isinstance(v, (int, float)) for v in speed)
               and 0 <= speed[0] <= speed[1] <= MAX_WIND_SPEED,
               f"{path}.speed: expected [lo, hi] with 0 <= lo <= hi <= {MAX_WIND_SPEED:g} "
               f"m/s, got {speed!r}")
        out["speed"] = float(rng.uniform(speed[0], speed[1]))
    else:
        rng.uniform()  # keep the direction's draw independent of how the speed is given
    if out.get("direction") == "random":
        angle = rng.uniform(0.0, 2.0 * math.pi)
        out["direction"] = [math.cos(angle), math.sin(angle), 0.0]
    try:
        from .params import WindProfile
        WindProfile(**{k: tuple(v) if isinstance(v, list) else v for k, v in out.items()})
    except (TypeError, ValueError) as err:
        raise CampaignSpecError(f"{path}: {err}") from err
    return out


def run_scenario(run: RunSpec):
    """The validated Scenario of a run: its wind, its truth's overrides (drawn from the
    seed), its noise, the seeds of noise and turbulence, and its back end applied."""
    from .runner import with_backend
    data = dict(run.scenario)
    data["wind"] = _merge(dict(data.get("wind", {}) or {}), draw_wind(run.wind, run.seed))
    if run.truth:
        rng = np.random.default_rng((int(run.seed), 13))
        data = _merge(data, draw_values(run.truth, rng, f"truth {run.truth_name!r}"))
    truth = dict(data.get("truth", {}) or {})
    truth.setdefault("turbulence_seed", run.seed)
    data["truth"] = truth
    faults = dict(data.get("faults", {}) or {})
    faults.update(run.noise)
    faults["seed"] = run.seed
    data["faults"] = faults
    return with_backend(scenario_from_dict(data, f"run {run.run_id}"), run.backend)


_ARTEFACTS: dict = {}


def _artefacts(model: Optional[str] = None, metric: Optional[str] = None):
    """The model and metric of a run (None: the shipped ones), loaded once per worker process."""
    key = (model, metric)
    if key not in _ARTEFACTS:
        from .runner import load_artefacts
        _ARTEFACTS[key] = load_artefacts(model, metric)
    return _ARTEFACTS[key]


def execute_run(run: RunSpec) -> Dict[str, object]:
    """Runs one campaign run and returns its table row; never raises (a crash is a row)."""
    row: Dict[str, object] = {c: float("nan") for c in COLUMNS}
    row.update(run_id=run.run_id, scenario=run.scenario_name, truth=run.truth_name,
               configuration=run.configuration,
               backend=run.backend, wind_index=run.wind_index, seed=run.seed, crashed=0,
               error="", nan_state=0, obstacle_contacts=0, model=run.model or "",
               metric=run.metric or "")
    start = time.perf_counter()
    try:
        scenario = run_scenario(run)
        direction = scenario.wind.unit_direction
        row.update(wind_speed=scenario.wind.speed, wind_direction_x=direction[0],
                   wind_direction_y=direction[1], wind_direction_z=direction[2],
                   duration=scenario.duration)
        from .runner import fly
        basis, metric = _artefacts(run.model, run.metric)
        flown = fly(run.configuration, scenario, basis, metric)
        result, m = flown.result, flown.metrics
        nan_state = not np.all(np.isfinite(result.states))
        clearances = [m[k] for k in m if k.startswith("min_clearance_")]
        row.update(nan_state=int(nan_state), crashed=int(nan_state),
                   error="non-finite state" if nan_state else "",
                   rmse=m["rmse"], max_error=m["max_error"], final_error=m["final_error"],
                   min_clearance=min(clearances) if clearances else float("nan"),
                   obstacle_contacts=int(sum(c < 0 for c in clearances)),
                   bound_coverage=(1.0 - m["tube_violation_fraction"]
                                   if "tube_violation_fraction" in m else float("nan")),
                   fallbacks=m["fallbacks"], overruns=m.get("overruns", 0),
                   saturated_samples=m.get("saturated_samples", 0),
                   skipped_estimator_updates=m.get("skipped_estimator_updates", float("nan")),
                   solves=m["solves"], solve_time_median_ms=m["solve_time_median_ms"],
                   realtime_factor=m["realtime_factor"],
                   time_to_goal=m.get("time_to_goal", float("nan")),
                   **{k: m[k] for k in COLUMNS if k in m and (k.endswith("_tube_exceeded")
                                                               or k.endswith("_tube_width")
                                                               or k.startswith("plan_errors"))})
        row["tube"] = m.get("tube", "")
    except Exception as err:  # a crash is a result, not the end of the campaign
        row.update(crashed=1, error=f"{type(err).__name__}: {err}".replace("\n", " ")[:300])
        traceback.print_exc(file=sys.stderr)
    row["wall_time"] = time.perf_counter() - start
    return row


# -- executors -------------------------------------------------------------------------------

class LocalExecutor:
    """A pool of local worker processes (spawned: each loads Drake on its own)."""

    def __init__(self, workers: Optional[int] = None):
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers!r}")
        self.workers = workers or max(1, (os.cpu_count() or 1))

    def map_unordered(self, fn: Callable, items: Sequence) -> Iterator:
        if self.workers == 1:
            for item in items:
                yield fn(item)
            return
        import multiprocessing
        pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_ignore_interrupts)
        try:
            futures = [pool.submit(fn, item) for item in items]
            for future in as_completed(futures):
                yield future.result()
        except BaseException:  # Ctrl-C (or a failing caller): stop the workers now
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()


def _ignore_interrupts() -> None:
    """Workers leave Ctrl-C to the parent, which stops them (no traceback per worker)."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class DaskExecutor:
    """Dask distributed: ``address`` is a scheduler (``tcp://HOST:PORT``) or a Client."""

    def __init__(self, address):
        try:
            from distributed import Client
        except ImportError as err:  # pragma: no cover - depends on the install
            raise RuntimeError("the Dask executor needs 'distributed' "
                               "(pip install 'drake-mlmpc[cluster]')") from err
        self._own = not hasattr(address, "submit")
        self.client = Client(address) if self._own else address

    def map_unordered(self, fn: Callable, items: Sequence) -> Iterator:
        from distributed import as_completed as dask_completed
        futures = [self.client.submit(fn, item, pure=False) for item in items]
        for future in dask_completed(futures):
            yield future.result()

    def close(self) -> None:
        if self._own:
            self.client.close()


# -- the table ---------------------------------------------------------------------------------

def read_table(path: str, problems: Optional[List[str]] = None) -> List[Dict[str, object]]:
    """The rows of a campaign CSV, numbers as floats (empty list when there is no file).

    A malformed row (a torn line, two rows glued together, a number that does not read)
    is left out, with a line saying which in ``problems`` when given; an empty number
    cell reads as NaN."""
    if not os.path.exists(path):
        return []
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            return []
        rows = []
        for line, cells in enumerate(reader, start=2):
            if not cells:
                continue
            problem = None
            if len(cells) != len(header):
                problem = f"{len(cells)} cells for {len(header)} columns"
            else:
                row: Dict[str, object] = dict(zip(header, cells))
                for key, value in row.items():
                    if key in TEXT_COLUMNS:
                        continue
                    if value == "":
                        row[key] = float("nan")
                        continue
                    try:
                        row[key] = float(value)
                    except ValueError:
                        problem = f"column {key!r} holds {value[:40]!r}"
                        break
            if problem is not None:
                if problems is not None:
                    problems.append(f"{path}, line {line}: malformed row left out ({problem})")
                continue
            rows.append(row)
    return rows


def drop_torn_tail(path: str) -> Optional[str]:
    """Cuts a last line without its newline (what a killed writer leaves) off the table at
    ``path``; returns a line saying so, or None when the file ends cleanly."""
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return None
    with open(path, "rb+") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        f.seek(max(0, size - 1))
        if f.read(1) == b"\n":
            return None
        f.seek(0)
        data = f.read()
        cut = data.rfind(b"\n") + 1
        f.truncate(cut)
    torn = data[cut:].decode("utf-8", "replace")
    return (f"{path}: dropped a torn last row ({len(torn)} characters: "
            f"{torn[:40]!r}...); its run is flown again")


def run_campaign(spec: Mapping, output: str, executor=None, progress: bool = True,
                 limit: Optional[int] = None) -> List[Dict[str, object]]:
    """Runs the campaign's runs not yet in ``output`` (CSV), appending a row per run as it
    finishes; returns this campaign's rows of the table (other runs a shared table holds
    are left out). ``limit``: run at most that many new runs. A table written with other
    columns (another version) is refused, not appended to."""
    runs = expand_campaign(spec)
    for model, metric in {(r.model, r.metric) for r in runs}:
        _artefacts(model, metric)  # a bad model or metric file fails here, before any run
    _check_header(output)
    notes = [drop_torn_tail(output)]
    problems: List[str] = []
    # A row is done for this campaign if it was flown with the same model and metric files.
    keys = {_row_key(r.run_id, r.model, r.metric) for r in runs}
    done = {_row_key(row["run_id"], row.get("model"), row.get("metric"))
            for row in read_table(output, problems)}
    for note in [n for n in notes if n] + problems:
        logging.getLogger("drake_mlmpc").warning(note)
    todo = [r for r in runs if _row_key(r.run_id, r.model, r.metric) not in done]
    skipped = len(runs) - len(todo)
    if limit is not None:
        todo = todo[:limit]
    executor = executor or LocalExecutor()
    folder = os.path.dirname(os.path.abspath(output))
    os.makedirs(folder, exist_ok=True)
    new_file = not os.path.exists(output) or os.path.getsize(output) == 0
    start = time.perf_counter()
    crashed = 0
    from .progress import Progress
    with open(output, "a", newline="", encoding="utf-8") as f, \
            Progress(len(todo), "campaign", "run", enabled=progress) as bar:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        if new_file:
            writer.writeheader()
        for i, row in enumerate(executor.map_unordered(execute_run, todo), start=1):
            writer.writerow({k: row.get(k, "") for k in COLUMNS})
            f.flush()
            crashed += int(row["crashed"])
            elapsed = time.perf_counter() - start
            bar.update(1, crashed=crashed, already_done=skipped,
                       runs_per_min=f"{60.0 * i / max(elapsed, 1e-9):.1f}")
    if progress:
        sys.stderr.write(throughput_line(len(todo), time.perf_counter() - start,
                                         getattr(executor, "workers", None)) + "\n")
    return [row for row in read_table(output)
            if _row_key(row["run_id"], row.get("model"), row.get("metric")) in keys]


def _row_key(run_id, model, metric) -> tuple:
    return (run_id, model or "", metric or "")


def _check_header(path: str) -> None:
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return
    with open(path, newline="", encoding="utf-8") as f:
        header = next(csv.reader(f), [])
    if tuple(header) != COLUMNS:
        raise CampaignSpecError(
            f"{path}: its columns are not this version's ({len(header)} against "
            f"{len(COLUMNS)}: {sorted(set(COLUMNS) ^ set(header))} differ); write the "
            f"campaign to a new --output")


def throughput_line(runs: int, seconds: float, workers: Optional[int] = None) -> str:
    """"flew N runs in T s (R runs/min[, W workers])": a campaign's throughput."""
    rate = 60.0 * runs / seconds if seconds > 0 else float("nan")
    on = f" on {workers} workers" if workers else ""
    return f"flew {runs} runs in {seconds:.0f} s{on}: {rate:.1f} runs/min"


def row_truth(row: Mapping) -> str:
    """A row's truth ("in-class" for tables of campaigns without a truth axis)."""
    return row.get("truth") or "in-class"


def _flown_with(row: Mapping) -> tuple:
    return (row.get("backend") or "", row.get("model") or "", row.get("metric") or "")


def _number(value) -> float:
    """A table cell as a float; an empty or unreadable cell is NaN."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _finite(group: Sequence[Mapping], name: str) -> np.ndarray:
    v = np.array([_number(r.get(name)) for r in group], dtype=float)
    return v[np.isfinite(v)]


def mean_ci(values: np.ndarray, confidence: float = 0.95,
            resamples: int = 2000) -> Tuple[float, float, float]:
    """(mean, lo, hi): the mean of ``values`` and its percentile bootstrap interval
    (scipy.stats.bootstrap, fixed seed); NaNs without values, the mean itself for one."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return float("nan"), float("nan"), float("nan")
    mean = float(np.mean(values))
    if len(values) < 2 or np.all(values == values[0]):
        return mean, mean, mean
    from scipy.stats import bootstrap
    ci = bootstrap((values,), np.mean, confidence_level=confidence, n_resamples=resamples,
                   method="percentile", rng=np.random.default_rng(0)).confidence_interval
    return mean, float(ci.low), float(ci.high)


def summarize(rows: Iterable[Mapping], reference: Optional[str] = None) -> List[Dict[str, object]]:
    """Per (scenario, truth, configuration) (and back end, model and metric files, which
    are never pooled): counts, the mean RMSE and max error with 95 % bootstrap intervals,
    percentiles, clearances, fallbacks, saturation and coverage. With a ``reference``
    configuration, also the paired ratio of RMSE to the reference's on the same seed and
    wind: its geometric mean (the mean of the log-ratios, so that 0.5 and 2 average to 1)
    with a 95 % interval, how often this configuration's RMSE was the lower, and the pairs
    left out because one side crashed (``ratio_crashed_pairs``; the crashes themselves
    are counted in ``crashes``)."""
    rows = list(rows)
    groups: Dict[tuple, List[Mapping]] = {}
    for row in rows:
        groups.setdefault((row["scenario"], row_truth(row), row["configuration"],
                           _flown_with(row)), []).append(row)
    by_pair = {(r["scenario"], row_truth(r), _flown_with(r), r["wind_index"], r["seed"]): r
               for r in rows if r["configuration"] == reference}
    out = []
    for (scenario, truth, config, flown_with), group in sorted(groups.items()):
        rmse, max_error = _finite(group, "rmse"), _finite(group, "max_error")
        clear, fb, cov = (_finite(group, k) for k in ("min_clearance", "fallbacks",
                                                      "bound_coverage"))
        sat = _finite(group, "saturated_samples")
        entry = {
            "scenario": scenario, "truth": truth, "configuration": config, "runs": len(group),
            "backend": flown_with[0],
            "crashes": int(sum(_number(r["crashed"]) > 0 for r in group)),
            "contacts": int(sum(_number(r["obstacle_contacts"]) > 0 for r in group)),
            "rmse_p50": _stat(np.median, rmse),
            "rmse_p90": _stat(lambda v: np.percentile(v, 90), rmse),
            "rmse_max": _stat(np.max, rmse),
            "clearance_min": _stat(np.min, clear),
            "clearance_p10": _stat(lambda v: np.percentile(v, 10), clear),
            "fallbacks_mean": _stat(np.mean, fb), "fallbacks_max": _stat(np.max, fb),
            "saturated_mean": _stat(np.mean, sat),
            "coverage_mean": _stat(np.mean, cov), "coverage_min": _stat(np.min, cov),
        }
        entry["rmse_mean"], entry["rmse_lo"], entry["rmse_hi"] = mean_ci(rmse)
        entry["max_error_mean"], entry["max_error_lo"], entry["max_error_hi"] = mean_ci(max_error)
        if reference is not None:
            logs, crashed_pairs = [], 0
            for r in group:
                ref = by_pair.get((scenario, truth, flown_with, r["wind_index"], r["seed"]))
                if ref is None:
                    continue
                if _number(r["crashed"]) or _number(ref["crashed"]):
                    crashed_pairs += 1
                elif _number(ref["rmse"]) > 0 and _number(r["rmse"]) > 0:
                    logs.append(math.log(_number(r["rmse"]) / _number(ref["rmse"])))
            logs = np.array(logs)
            mean, lo, hi = mean_ci(logs)
            entry["ratio_pairs"] = len(logs)
            entry["ratio_crashed_pairs"] = crashed_pairs
            entry["ratio_mean"], entry["ratio_lo"], entry["ratio_hi"] = \
                (math.exp(v) if np.isfinite(v) else float("nan") for v in (mean, lo, hi))
            entry["ratio_better"] = float(np.mean(logs < 0.0)) if len(logs) else float("nan")
        out.append(entry)
    return out


def _stat(fn, values: np.ndarray) -> float:
    return float(fn(values)) if len(values) else float("nan")


def format_summary(summary: Sequence[Mapping]) -> str:
    """The summary as two fixed-width tables within 100 columns. First the accuracy: RMSE
    [m] as mean [95 % interval] and the paired RMSE ratio to the reference (where there is
    one) with the fraction of pairs it was below 1; then the worst case and the faults:
    the maximum error [m] as mean [95 % interval], crashes, obstacle contacts, fallbacks
    and saturated samples per run (means), and the tube coverage (mean)."""
    paired = any("ratio_mean" in s for s in summary)
    several_backends = len({s.get("backend") for s in summary}) > 1
    if several_backends:  # label each row with its back end
        summary = [dict(s, configuration=f"{s['configuration']}/{s['backend']}") for s in summary]

    def key(s) -> str:
        return f"{s['scenario'][:14]:<15}{s['truth'][:10]:<11}{s['configuration'][:18]:<19}"

    head = f"{'scenario':<15}{'truth':<11}{'configuration':<19}{'runs':>5}{'RMSE mean [95% CI]':>25}"
    if paired:
        head += f"{'RMSE / ref [95% CI]':>20}{'<1':>5}"
    lines = [head]
    for s in summary:
        line = (f"{key(s)}{s['runs']:>5d}"
                f"{s['rmse_mean']:>9.4f} [{s['rmse_lo']:.4f}, {s['rmse_hi']:.4f}]")
        if paired:
            if s.get("ratio_pairs"):
                line += (f"{s['ratio_mean']:>6.2f} [{s['ratio_lo']:.2f}, {s['ratio_hi']:.2f}]"
                         f"{s['ratio_better']:>5.2f}")
            else:
                line += f"{'-':>20}{'-':>5}"
        lines.append(line)
    lines += ["", f"{'scenario':<15}{'truth':<11}{'configuration':<19}"
              f"{'max err mean [95% CI]':>23}{'crash':>6}{'cont':>5}{'fallb':>6}{'sat':>6}"
              f"{'cover':>7}"]
    for s in summary:
        lines.append(f"{key(s)}"
                     f"{s['max_error_mean']:>7.3f} [{s['max_error_lo']:.3f}, {s['max_error_hi']:.3f}]"
                     f"{s['crashes']:>6d}{s['contacts']:>5d}{s['fallbacks_mean']:>6.1f}"
                     f"{s['saturated_mean']:>6.0f}{s['coverage_mean']:>7.3f}")
    return "\n".join(lines)


def format_pivot(summary: Sequence[Mapping], value: str = "rmse",
                 truths: Optional[Sequence[str]] = None) -> str:
    """One table per scenario: a row per configuration, a column per truth, each cell the
    mean of ``value`` ("rmse", "max_error" or "ratio") with its 95 % interval; within 100
    columns (truths that do not fit follow in a second block).
    Configurations are in registry order; truths in the order ``truths`` gives (default:
    the summary's)."""
    from .configurations import names as registered
    order = {name: i for i, name in enumerate(registered())}
    scenarios = list(dict.fromkeys(s["scenario"] for s in summary))
    truths = list(truths) if truths is not None else \
        list(dict.fromkeys(s["truth"] for s in summary))
    configs = sorted({s["configuration"] for s in summary}, key=lambda c: (order.get(c, 99), c))
    cells = {(s["scenario"], s["truth"], s["configuration"]): s for s in summary}
    digits = 2 if value == "ratio" else 4
    width = 24 if value != "ratio" else 18
    # As many truths side by side as fit in 100 columns; the others in a block below.
    per_block = max(1, (100 - 14) // width)
    blocks = [truths[i:i + per_block] for i in range(0, len(truths), per_block)] or [[]]
    lines = []
    for scenario in scenarios:
        lines.append(f"{scenario}: {value} mean [95% CI]")
        for block in blocks:
            lines.append(f"{'configuration':<14}"
                         + "".join(f"{t[:width - 1]:>{width}}" for t in block))
            for config in configs:
                row = f"{config[:13]:<14}"
                for truth in block:
                    s = cells.get((scenario, truth, config))
                    if s is None or value == "ratio" and not s.get("ratio_pairs"):
                        row += f"{'-':>{width}}"
                        continue
                    mean, lo, hi = (s[f"{value}_mean"], s[f"{value}_lo"], s[f"{value}_hi"])
                    row += f"{f'{mean:.{digits}f} [{lo:.{digits}f},{hi:.{digits}f}]':>{width}}"
                lines.append(row)
        lines.append("")
    return "\n".join(lines).rstrip()


def campaign_reference(spec: Mapping) -> Optional[str]:
    """The configuration ratios are paired against: the spec's ``reference``, else ml-mpc
    when the campaign flies it and another configuration."""
    if spec.get("reference"):
        return spec["reference"]
    configs = spec.get("configurations", ["ml-mpc"])
    return "ml-mpc" if "ml-mpc" in configs and len(configs) > 1 else None


def load_campaign(path: str) -> dict:
    """Reads a campaign spec file (YAML); its ``model`` and ``metric`` paths are taken
    relative to the file's folder."""
    data = read_yaml(path, CampaignSpecError)
    if not isinstance(data, Mapping):
        raise CampaignSpecError(f"{path}: expected a mapping, got {data!r}")
    data = dict(data)
    for key in ("model", "metric"):
        if isinstance(data.get(key), str) and not os.path.isabs(data[key]):
            data[key] = os.path.join(os.path.dirname(os.path.abspath(path)), data[key])
    return data
