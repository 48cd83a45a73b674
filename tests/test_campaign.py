"""Campaigns: the spec is validated, runs are reproducible on any executor, tables resume."""

import math

import numpy as np
import pytest

from drake_mlmpc.campaign import (COLUMNS, TIMING_COLUMNS, CampaignSpecError, LocalExecutor,
                                  RunSpec, draw_wind, execute_run, expand_campaign, format_summary,
                                  read_table, run_campaign, summarize)
from drake_mlmpc.campaign import DaskExecutor
from drake_mlmpc.cli import main

SPEC = {
    "name": "four",
    "configurations": ["nominal", "ml-mpc"],
    "backend": "rti",
    "seeds": [3, 8],
    "scenarios": [{"preset": "figure8", "name": "figure8", "duration": 0.6}],
    "winds": [{"speed": [0.0, 12.0], "direction": "random"}],
    "noise": {"position_noise": 0.005, "velocity_noise": 0.02},
}


def same_numbers(a, b):
    by_id = {r["run_id"]: r for r in b}
    assert sorted(by_id) == sorted(r["run_id"] for r in a)
    for row in a:
        other = by_id[row["run_id"]]
        for key in COLUMNS:
            if key in TIMING_COLUMNS:
                continue
            x, y = row[key], other[key]
            if isinstance(x, float) and math.isnan(x):
                assert isinstance(y, float) and math.isnan(y), (row["run_id"], key, y)
            else:
                assert x == y, (row["run_id"], key, x, y)


def test_the_grid_is_scenarios_by_winds_by_seeds_by_configurations():
    spec = dict(SPEC, winds=[{"speed": 4.0}, {"speed": [0.0, 12.0], "direction": "random"}],
                seeds=3)
    runs = expand_campaign(spec)
    assert len(runs) == 1 * 2 * 3 * 2
    assert len({r.run_id for r in runs}) == len(runs)
    assert {r.configuration for r in runs} == {"nominal", "ml-mpc"}
    assert {r.seed for r in runs} == {0, 1, 2}


def test_a_variant_flies_its_configuration_with_its_changes_under_its_own_name():
    spec = dict(SPEC, configurations=[
        "ml-mpc", {"name": "stiff", "configuration": "ml-mpc",
                   "changes": {"mpc": {"position_weight": [90.0, 90.0, 90.0]},
                               "cbac": {"through": "pseudoinverse"}}}])
    runs = expand_campaign(spec)
    assert [r.name for r in runs] == ["ml-mpc", "stiff"] * 2
    stiff = next(r for r in runs if r.name == "stiff")
    assert stiff.configuration == "ml-mpc" and "|stiff|" in stiff.run_id
    from drake_mlmpc.campaign import run_scenario
    scenario, plain = run_scenario(stiff), run_scenario(runs[0])
    assert scenario.mpc.position_weight == (90.0, 90.0, 90.0)
    assert scenario.cbac.through == "pseudoinverse" and plain.cbac.through is None
    # The rest of the scenario (the seed's wind and noise, the back end) is the same run's.
    assert scenario.wind == plain.wind and scenario.faults == plain.faults
    assert scenario.mpc.backend == plain.mpc.backend == "rti"
    row = execute_run(stiff)
    assert row["configuration"] == "stiff" and row["crashed"] == 0


def test_a_period_the_changes_set_wins_over_the_back_ends():
    """RTI re-plans at 50 Hz unless the scenario or the variant says otherwise; a period set
    there used to be overridden without a word."""
    from drake_mlmpc.campaign import run_scenario
    spec = dict(SPEC, configurations=[
        "ml-mpc", {"name": "slow", "configuration": "ml-mpc",
                   "changes": {"mpc": {"period": 0.2}}}])
    runs = expand_campaign(spec)
    slow = next(r for r in runs if r.name == "slow")
    plain = next(r for r in runs if r.name == "ml-mpc")
    assert run_scenario(slow).mpc.period == 0.2 and run_scenario(slow).mpc.backend == "rti"
    assert run_scenario(plain).mpc.period == 0.02
    # A campaign's period: every scenario's, unless a variant's changes say otherwise.
    runs = expand_campaign(dict(spec, period=0.1))
    assert {run_scenario(r).mpc.period for r in runs if r.name == "ml-mpc"} == {0.1}
    assert {run_scenario(r).mpc.period for r in runs if r.name == "slow"} == {0.2}
    with pytest.raises(CampaignSpecError, match="campaign.period.*-1"):
        expand_campaign(dict(spec, period=-1))


def test_a_campaign_names_the_vehicle_of_every_scenario_that_names_none():
    from drake_mlmpc.campaign import run_scenario
    own = {"preset": "figure8", "name": "own", "duration": 0.6,
           "vehicle": {"kind": "realistic", "state_delay": 0.02}}
    runs = expand_campaign(dict(SPEC, scenarios=SPEC["scenarios"] + [own], vehicle="ideal"))
    kinds = {r.scenario_name: run_scenario(r).vehicle for r in runs}
    assert kinds["figure8"].kind == "ideal" and kinds["own"].state_delay == 0.02
    assert kinds["own"].kind == "realistic"  # a scenario's own vehicle wins
    plain = expand_campaign(SPEC)
    assert run_scenario(plain[0]).vehicle.kind == "realistic"  # the default
    # A truth may fly another vehicle (the two vehicles side by side in one campaign).
    both = expand_campaign(dict(SPEC, truths=[{"name": "realistic"},
                                              {"name": "ideal", "vehicle": {"kind": "ideal"}}]))
    assert {r.truth_name: run_scenario(r).vehicle.kind for r in both} == {
        "realistic": "realistic", "ideal": "ideal"}
    with pytest.raises(CampaignSpecError, match="vehicle"):
        expand_campaign(dict(SPEC, vehicle=3))
    with pytest.raises(CampaignSpecError, match="heavy"):
        expand_campaign(dict(SPEC, vehicle="heavy"))


def test_winds_are_drawn_from_the_seed_only():
    w = {"speed": [2.0, 10.0], "direction": "random", "kind": "constant"}
    a, b = draw_wind(w, 5), draw_wind(w, 5)
    assert a == b and a != draw_wind(w, 6)
    speeds = [draw_wind(w, s)["speed"] for s in range(200)]
    assert 2.0 <= min(speeds) and max(speeds) <= 10.0 and np.std(speeds) > 1.5
    for s in range(20):
        d = np.array(draw_wind(w, s)["direction"])
        assert d[2] == 0.0 and np.linalg.norm(d) == pytest.approx(1.0)
    assert draw_wind({"speed": 4.0, "direction": [1, 0, 0]}, 3) == {"speed": 4.0,
                                                                      "direction": [1, 0, 0]}


@pytest.mark.parametrize("change, match", [
    ({"colour": 1}, "unknown key 'colour'"),
    ({"configurations": ["ml-magic"]}, "campaign.configurations.*ml-magic"),
    ({"configurations": []}, "campaign.configurations"),
    ({"backend": "snopt"}, "campaign.backend"),
    ({"seeds": 0}, "campaign.seeds"),
    ({"seeds": [1, -2]}, "campaign.seeds"),
    ({"scenarios": []}, "campaign.scenarios"),
    ({"scenarios": [{"preset": "figure8", "wind": {"sped": 1}}]},
     r"campaign.scenarios\[0\].wind.*'sped'"),
    ({"scenarios": [{"preset": "figure8"}, {"preset": "figure8"}]}, "names must differ"),
    ({"winds": [{"speed": [5.0, 1.0]}]}, r"campaign.winds\[0\].speed"),
    ({"winds": [{"speed": [0.0, 45.0]}]}, r"campaign.winds\[0\]"),
    ({"winds": [{"gustiness": 2}]}, r"campaign.winds\[0\]"),
    ({"noise": {"seed": 3}}, "campaign.noise.*'seed'"),
    ({"configurations": [{"name": "x", "configuration": "ml-magic"}]},
     r"campaign.configurations\[0\].configuration.*'ml-magic'"),
    ({"configurations": [{"name": "ml-mpc", "configuration": "nominal"}]},
     r"configurations\[0\].name: 'ml-mpc' is a registered configuration"),
    ({"configurations": ["nominal", {"name": "x", "configuration": "ml-mpc",
                                     "changes": {"cbac": {"through": "tilt"}}}]},
     r"campaign.configurations\[1\] \('x'\) on 'figure8'.*'tilt'"),
    ({"configurations": [{"name": "x", "configuration": "ml-mpc", "tweaks": {}}]},
     r"unknown key\(s\) \['tweaks'\]"),
    ({"configurations": ["ml-mpc", {"name": "ml-mpc", "configuration": "ml-mpc"}]},
     "names must differ"),
])
def test_bad_specs_name_the_key(change, match):
    with pytest.raises(CampaignSpecError, match=match):
        expand_campaign(dict(SPEC, **change))


def test_a_crashing_run_is_a_row_not_an_exception():
    run = RunSpec("bad|nominal|rti|wind0|seed0", {"preset": "figure8", "quadrotor": {"mass": -1}},
                  "bad", "nominal", "rti", 0, {}, 0, {})
    row = execute_run(run)
    assert row["crashed"] == 1 and "mass" in row["error"]
    assert set(COLUMNS) <= set(row)


class CountingExecutor(LocalExecutor):
    def __init__(self):
        super().__init__(1)
        self.calls = 0

    def map_unordered(self, fn, items):
        self.calls += len(items)
        return super().map_unordered(fn, items)


@pytest.mark.slow
def test_dask_and_the_local_pool_give_the_same_table_and_tables_resume(tmp_path, capsys):
    import yaml
    from distributed import LocalCluster
    local = run_campaign(SPEC, str(tmp_path / "local.csv"), LocalExecutor(2), progress=False)
    assert len(local) == 4 and all(r["crashed"] == 0 for r in local)
    assert len({r["wind_speed"] for r in local}) == 2  # one wind per seed
    spec_file = tmp_path / "four.yaml"
    spec_file.write_text(yaml.safe_dump(SPEC))
    # A scheduler on loopback with two worker processes, reached as a cluster would be.
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert main(["campaign", str(spec_file), "--output", str(tmp_path / "dask.csv"),
                     "--scheduler", cluster.scheduler_address]) == 0
    dask = read_table(str(tmp_path / "dask.csv"))
    same_numbers(local, dask)
    # Resuming: nothing left to run; the table is unchanged.
    counting = CountingExecutor()
    again = run_campaign(SPEC, str(tmp_path / "local.csv"), counting, progress=False)
    assert counting.calls == 0
    same_numbers(local, again)
    # A larger spec runs only the new runs.
    bigger = dict(SPEC, seeds=[3, 8, 11])
    counting = CountingExecutor()
    rows = run_campaign(bigger, str(tmp_path / "local.csv"), counting, progress=False)
    assert counting.calls == 2 and len(rows) == 6
    summary = summarize(rows)
    assert [(s["configuration"], s["runs"]) for s in summary] == [("ml-mpc", 3), ("nominal", 3)]
    assert all(s["crashes"] == 0 for s in summary)
    assert "ml-mpc" in format_summary(summary)


def _wait_for(condition, what, timeout=120.0, every=0.2):
    import time
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(every)
    raise AssertionError(f"{what} not within {timeout} s")


def _wait_for_rows(path, count, timeout=120.0):
    _wait_for(lambda: path.exists() and len(path.read_text().splitlines()) > count,
              f"{path} reaching {count} rows", timeout)


@pytest.mark.slow
def test_a_killed_dask_worker_costs_no_run_and_duplicates_none(tmp_path):
    """A worker process SIGKILLed mid-campaign: its nanny starts another, the scheduler
    flies the lost runs again, and every run is in the table exactly once."""
    import os
    import signal
    import threading
    from distributed import Client, LocalCluster
    spec = dict(SPEC, seeds=list(range(6)))
    out = tmp_path / "table.csv"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        pids = client.run(os.getpid)
        done = {}
        thread = threading.Thread(target=lambda: done.setdefault("rows", run_campaign(
            spec, str(out), DaskExecutor(client), progress=False)))
        thread.start()
        _wait_for_rows(out, 2)
        os.kill(next(iter(pids.values())), signal.SIGKILL)
        thread.join(300)
        assert not thread.is_alive()
        assert client.run(os.getpid) != pids  # the nanny started another worker
    rows = read_table(str(out))
    ids = [r["run_id"] for r in rows]
    assert len(ids) == len(set(ids)) == 12 and all(r["crashed"] == 0 for r in rows)
    assert len(done["rows"]) == 12


def _pool_workers(pid):
    import psutil
    children = psutil.Process(pid).children(recursive=True)
    return children, [w for w in children if "spawn_main" in " ".join(w.cmdline())]


@pytest.mark.slow
@pytest.mark.parametrize("moment", ["starting", "flying"])
def test_a_killed_campaign_leaves_no_worker_behind(tmp_path, moment):
    """The parent killed outright (no chance to stop its pool): its workers end on their
    own instead of flying on, orphaned. ``starting``: killed as soon as both workers exist,
    while they are still importing (before their start-up code has run); ``flying``:
    killed after the first run is in the table."""
    import json
    import subprocess
    import sys
    import psutil
    out = tmp_path / "table.csv"
    spec = dict(SPEC, seeds=list(range(20)))
    code = ("import json, sys; from drake_mlmpc.campaign import run_campaign, LocalExecutor; "
            f"run_campaign(json.loads(sys.argv[1]), {str(out)!r}, LocalExecutor(2), "
            "progress=False)")
    parent = subprocess.Popen([sys.executable, "-c", code, json.dumps(spec)])
    try:
        if moment == "flying":
            _wait_for_rows(out, 1)
        _wait_for(lambda: len(_pool_workers(parent.pid)[1]) >= 2, "two pool workers",
                  every=0.02)
        workers, pool = _pool_workers(parent.pid)
        assert len(pool) == 2
        if moment == "starting":
            assert not out.exists() or len(out.read_text().splitlines()) <= 1
    finally:
        parent.kill()
        parent.wait()
    gone, alive = psutil.wait_procs(workers, timeout=15)
    alive = [w for w in alive if w.status() != psutil.STATUS_ZOMBIE]
    left = [w.cmdline() for w in alive]
    for w in alive:  # an orphan must not outlive a failing test either
        w.kill()
    assert not left, left


def test_the_campaign_command_writes_the_table_and_the_summary(tmp_path, capsys):
    import yaml
    spec = dict(SPEC, configurations=["nominal"], seeds=1,
                scenarios=[{"preset": "figure8", "name": "figure8", "duration": 0.3}])
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "table.csv"
    assert main(["campaign", str(path), "--output", str(out), "--workers", "1"]) == 0
    rows = read_table(str(out))
    assert len(rows) == 1 and rows[0]["configuration"] == "nominal"
    printed = capsys.readouterr().out
    assert "figure8" in printed and f"wrote {out}" in printed


def test_a_campaign_flies_the_model_its_spec_names(tmp_path, capsys, basis):
    import yaml
    basis.save(str(tmp_path / "model.npz"))
    spec = dict(SPEC, configurations=["ml-mpc"], seeds=1, model="model.npz",
                scenarios=[{"preset": "figure8", "name": "figure8", "duration": 0.3}])
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "table.csv"
    assert main(["campaign", str(path), "--output", str(out), "--workers", "1"]) == 0
    row, = read_table(str(out))
    assert row["model"] == str(tmp_path / "model.npz") and row["metric"] == ""
    assert row["crashed"] == 0
    # Another model is another campaign: its runs are flown, not skipped as done.
    (tmp_path / "model.npz").rename(tmp_path / "other.npz")
    assert main(["campaign", str(path), "--output", str(out), "--workers", "1",
                 "--model", str(tmp_path / "other.npz")]) == 0
    assert len(read_table(str(out))) == 2
    # A model file that cannot be used stops the campaign before any run.
    (tmp_path / "bad.npz").write_bytes(b"not a model")
    capsys.readouterr()
    assert main(["campaign", str(path), "--output", str(out), "--model",
                 str(tmp_path / "bad.npz")]) == 1
    assert "bad.npz" in capsys.readouterr().err and len(read_table(str(out))) == 2


def test_a_variant_flies_its_own_model_beside_the_campaigns(tmp_path, basis):
    import yaml
    basis.save(str(tmp_path / "mine.npz"))
    spec = dict(SPEC, seeds=1, configurations=[
        "ml-mpc", {"name": "ml-mpc-mine", "configuration": "ml-mpc", "model": "mine.npz"}],
        scenarios=[{"preset": "figure8", "name": "figure8", "duration": 0.3}])
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "table.csv"
    assert main(["campaign", str(path), "--output", str(out), "--workers", "1"]) == 0
    rows = {r["configuration"]: r for r in read_table(str(out))}
    assert rows["ml-mpc"]["model"] == "" and rows["ml-mpc-mine"]["model"] == str(tmp_path / "mine.npz")
    assert rows["ml-mpc"]["seed"] == rows["ml-mpc-mine"]["seed"]
    with pytest.raises(CampaignSpecError, match=r"configurations\[1\].model"):
        expand_campaign(dict(spec, configurations=[
            "ml-mpc", {"name": "x", "configuration": "ml-mpc", "model": 3}]))


# -- truths, draws and the evaluation summary ---------------------------------------------

def test_truth_values_are_drawn_per_seed_at_any_depth():
    from drake_mlmpc.campaign import draw_values
    spec = {"true_quadrotor": {"mass": {"uniform": [1.1, 1.2]}, "inertia": [1, 2, 3]},
            "wind": {"choice": [{"kind": "gust", "duration": {"uniform": [1.0, 3.0]}},
                                {"kind": "sinusoid"}]}}
    draws = [draw_values(spec, np.random.default_rng((s, 13))) for s in range(60)]
    assert draws[5] == draw_values(spec, np.random.default_rng((5, 13)))
    masses = [d["true_quadrotor"]["mass"] for d in draws]
    assert 1.1 <= min(masses) and max(masses) <= 1.2 and np.std(masses) > 0.02
    assert all(d["true_quadrotor"]["inertia"] == [1, 2, 3] for d in draws)
    kinds = [d["wind"]["kind"] for d in draws]
    assert 15 < kinds.count("gust") < 45
    assert all(1.0 <= d["wind"]["duration"] <= 3.0 for d in draws if d["wind"]["kind"] == "gust")
    with pytest.raises(CampaignSpecError, match=r"t.mass.uniform: expected \[lo, hi\]"):
        draw_values({"mass": {"uniform": [2.0, 1.0]}}, np.random.default_rng(0), "t")


EVALUATION = dict(SPEC, configurations=["nominal", "ml-mpc"], seeds=[1, 2],
                  scenarios=[{"preset": "figure8", "name": "figure8", "duration": 0.4},
                             {"preset": "landing_ground", "name": "landing", "duration": 0.4,
                              "winds": [{"speed": 3.0}, {"speed": 5.0}]}],
                  truths=[{"name": "in-class"},
                          {"name": "heavy", "true_quadrotor": {"mass": {"uniform": [1.1, 1.2]}}},
                          {"name": "dryden", "truth": {"kind": "dryden"}}])


def test_the_truth_axis_multiplies_the_grid_and_reaches_each_run():
    from drake_mlmpc.campaign import run_scenario
    runs = expand_campaign(EVALUATION)
    # figure8: 1 wind; landing: its own 2 winds; x 3 truths x 2 seeds x 2 configurations.
    assert len(runs) == (1 + 2) * 3 * 2 * 2 == len({r.run_id for r in runs})
    assert {r.truth_name for r in runs} == {"in-class", "heavy", "dryden"}
    landing = [r for r in runs if r.scenario_name == "landing"]
    assert {r.wind_index for r in landing} == {0, 1}
    heavy = [run_scenario(r) for r in runs if r.truth_name == "heavy"]
    assert all(1.1 <= s.true_quadrotor.mass <= 1.2 and s.quadrotor.mass == 1.0 for s in heavy)
    dryden = run_scenario(next(r for r in runs if r.truth_name == "dryden" and r.seed == 2))
    assert dryden.truth.kind == "dryden" and dryden.truth.turbulence_seed == 2
    assert run_scenario(landing[-1]).wind.speed == 5.0
    bad = dict(EVALUATION, truths=[{"name": "in-class"}, {"name": "storm",
                                                          "truth": {"kind": "storm"}}])
    with pytest.raises(CampaignSpecError, match=r"campaign.truths\[1\] \('storm'\).*truth kind"):
        expand_campaign(bad)
    with pytest.raises(CampaignSpecError, match="truth names must differ"):
        expand_campaign(dict(EVALUATION, truths=[{"name": "a"}, {"name": "a"}]))
    with pytest.raises(CampaignSpecError, match="campaign.reference"):
        expand_campaign(dict(EVALUATION, reference="ml-cbac"))


def test_the_summary_pairs_ratios_by_seed_and_bootstraps_intervals():
    rows = []
    rng = np.random.default_rng(0)
    for seed in range(30):
        base = rng.uniform(0.01, 0.03)
        for config, factor in (("ml-mpc", 1.0), ("nominal", 3.0)):
            rows.append({"scenario": "s", "truth": "t", "configuration": config,
                         "wind_index": 0.0, "seed": float(seed), "crashed": 0.0,
                         "obstacle_contacts": 0.0, "rmse": base * factor,
                         "max_error": 2 * base * factor})
    summary = {s["configuration"]: s for s in summarize(rows, reference="ml-mpc")}
    nominal = summary["nominal"]
    # The same 3x on every seed: the paired ratio is exactly 3 though the RMSEs spread.
    assert nominal["ratio_pairs"] == 30
    assert nominal["ratio_mean"] == pytest.approx(3.0) == nominal["ratio_lo"] == nominal["ratio_hi"]
    assert nominal["ratio_better"] == 0.0 and summary["ml-mpc"]["ratio_mean"] == 1.0
    rmse = np.array([r["rmse"] for r in rows if r["configuration"] == "nominal"])
    assert nominal["rmse_mean"] == pytest.approx(rmse.mean())
    assert nominal["rmse_lo"] < rmse.mean() < nominal["rmse_hi"]
    # The 95 % interval of a mean of 30 is about +-2 standard errors wide.
    half = 1.96 * rmse.std(ddof=1) / np.sqrt(30)
    assert (nominal["rmse_hi"] - nominal["rmse_lo"]) / 2 == pytest.approx(half, rel=0.25)
    assert "RMSE / ref" in format_summary(summarize(rows, reference="ml-mpc"))


@pytest.mark.slow
def test_the_evaluation_smoke_spec_runs_every_cell(tmp_path, capsys):
    import os
    spec = os.path.join(os.path.dirname(__file__), "..", "examples", "campaigns",
                        "evaluation-smoke.yaml")
    out = tmp_path / "smoke.csv"
    assert main(["campaign", spec, "--output", str(out), "--workers", "2"]) == 0
    rows = read_table(str(out))
    assert len(rows) == 25 and all(r["crashed"] == 0 for r in rows)
    assert {r["truth"] for r in rows} == {"in-class", "aero-shift", "dryden", "gusts", "mismatch"}
    printed = capsys.readouterr().out
    # One line per cell in each of the summary's two tables.
    assert printed.count("figure8") == 50 and "RMSE / ref" in printed


def test_the_summary_command_reads_a_table_and_pivots_it(tmp_path, capsys):
    import csv
    path = tmp_path / "table.csv"
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for truth in ("in-class", "dryden"):
            for seed in range(5):
                for config, rmse in (("ml-mpc", 0.02), ("offset-free", 0.03)):
                    row = {c: "" for c in COLUMNS}
                    row.update(run_id=f"s|{truth}|{config}|rti|wind0|seed{seed}", scenario="s",
                               truth=truth, configuration=config, backend="rti", wind_index=0,
                               seed=seed, crashed=0, obstacle_contacts=0,
                               rmse=rmse * (1 + 0.1 * seed), max_error=0.1, fallbacks=0,
                               saturated_samples=3)
                    writer.writerow(row)
    assert main(["summary", str(path), "--pivot", "rmse", "ratio"]) == 0
    out = capsys.readouterr().out
    assert "s: rmse mean [95% CI]" in out and "s: ratio mean [95% CI]" in out
    ratio_table = out[out.index("s: ratio mean"):].splitlines()
    assert ratio_table[1].split() == ["configuration", "in-class", "dryden"]
    offset_free = next(line for line in ratio_table if line.startswith("offset-free"))
    assert offset_free.split()[1] == "1.50" and offset_free.split()[3] == "1.50"
    assert main(["summary", str(tmp_path / "missing.csv")]) == 1


def _row(config, seed, rmse, crashed=0, model="", truth="t", backend="rti"):
    return {"scenario": "s", "truth": truth, "configuration": config, "wind_index": 0.0,
            "seed": float(seed), "crashed": float(crashed), "obstacle_contacts": 0.0,
            "rmse": rmse, "max_error": rmse, "model": model, "metric": "", "backend": backend}


def test_paired_ratios_are_geometric_never_pool_models_and_count_crashes():
    rows = [_row("ml-mpc", 0, 0.02), _row("ml-mpc", 1, 0.02),
            _row("other", 0, 0.01), _row("other", 1, 0.04)]
    other = next(s for s in summarize(rows, "ml-mpc") if s["configuration"] == "other")
    assert other["ratio_mean"] == pytest.approx(1.0)  # 0.5 and 2 average to 1, not 1.25
    assert other["ratio_better"] == 0.5
    # Two models in one table: each configuration is summarised and paired per model.
    rows = [_row("ml-mpc", 0, 0.10, model="old"), _row("ml-mpc", 0, 0.40, model="new"),
            _row("nominal", 0, 0.20, model="old"), _row("nominal", 0, 0.20, model="new")]
    nominal = [s for s in summarize(rows, "ml-mpc") if s["configuration"] == "nominal"]
    assert sorted(s["ratio_mean"] for s in nominal) == pytest.approx([0.5, 2.0])
    assert all(s["runs"] == 1 for s in summarize(rows, "ml-mpc"))
    # A variant's own model pairs with the reference's one model on the same seed, ...
    rows = [_row("ml-mpc", 0, 0.10), _row("mine", 0, 0.05, model="mine.npz")]
    mine = next(s for s in summarize(rows, "ml-mpc") if s["configuration"] == "mine")
    assert mine["ratio_mean"] == pytest.approx(0.5) and mine["ratio_pairs"] == 1
    # ... and with none where the reference flew two models there (which one is unclear).
    rows += [_row("ml-mpc", 0, 0.20, model="new")]
    mine = next(s for s in summarize(rows, "ml-mpc") if s["configuration"] == "mine")
    assert mine["ratio_pairs"] == 0
    # A crash is not a pair: it is counted, and the crashes column has it.
    rows = [_row("ml-mpc", k, 0.02) for k in range(4)] + \
        [_row("other", k, 0.03, crashed=int(k > 0)) for k in range(4)]
    other = next(s for s in summarize(rows, "ml-mpc") if s["configuration"] == "other")
    assert other["ratio_pairs"] == 1 and other["ratio_crashed_pairs"] == 3
    assert other["crashes"] == 3


def test_every_value_a_truth_can_draw_is_validated_before_any_run():
    bad_branch = dict(EVALUATION, truths=[{"name": "gusts", "wind": {"choice": [
        {"kind": "gust"}, {"kind": "sinusoid", "amplitude": 50.0}]}}])
    with pytest.raises(CampaignSpecError, match=r"truths\[0\] \('gusts'\).*amplitude"):
        expand_campaign(bad_branch)
    bad_end = dict(EVALUATION, truths=[{"name": "light",
                                        "true_quadrotor": {"mass": {"uniform": [-0.1, 1.2]}}}])
    with pytest.raises(CampaignSpecError, match=r"truths\[0\] \('light'\).*mass"):
        expand_campaign(bad_end)


def test_a_table_of_another_layout_is_refused(tmp_path):
    path = tmp_path / "old.csv"
    path.write_text("run_id,scenario,configuration\nx,y,z\n")
    from drake_mlmpc.campaign import ResultsTableError
    with pytest.raises(ResultsTableError, match="old.csv: its columns are not this version"):
        run_campaign(SPEC, str(path), LocalExecutor(1), progress=False)


def test_throughput_line_reports_runs_per_minute():
    from drake_mlmpc.campaign import throughput_line
    assert throughput_line(200, 300.0, 2) == "flew 200 runs in 300 s on 2 workers: 40.0 runs/min"
    assert throughput_line(3, 90.0) == "flew 3 runs in 90 s: 2.0 runs/min"


def test_local_workers_run_their_numerics_on_one_thread_each(monkeypatch):
    """The spawned workers see one BLAS/OpenMP thread each (two workers' spinning BLAS
    threads on two cores slowed the condensed QP's campaign 2.5-fold); the parent's own
    environment is left as it was, and a value the user set is kept."""
    import os
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    seen = list(LocalExecutor(2).map_unordered(os.getenv, ["OPENBLAS_NUM_THREADS",
                                                           "OMP_NUM_THREADS"]))
    assert sorted(seen) == ["1", "3"]
    assert "OPENBLAS_NUM_THREADS" not in os.environ and os.environ["OMP_NUM_THREADS"] == "3"


class FakeExecutor(LocalExecutor):
    """Rows without flights: each run's row with made-up numbers, counted."""

    def __init__(self):
        super().__init__(1)
        self.flown = []

    def map_unordered(self, fn, items):
        for run in items:
            self.flown.append(run.run_id)
            row = {c: 0.5 for c in COLUMNS}
            row.update(run_id=run.run_id, scenario=run.scenario_name, truth=run.truth_name,
                       configuration=run.configuration, backend=run.backend, error="",
                       model="", metric="", tube="", plan_errors="", plan_errors_cov="",
                       crashed=0, seed=run.seed)
            yield row


def test_a_torn_last_row_is_dropped_on_resume_and_its_run_flown_again(tmp_path, caplog):
    """What a hard kill leaves: the last row cut mid-line. The resume cuts it off, says so,
    flies that run again, and the summary reads every row."""
    path = tmp_path / "t.csv"
    first = FakeExecutor()
    rows = run_campaign(SPEC, str(path), first, progress=False)
    assert len(rows) == 4
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    last_id = lines[-1].split(",")[COLUMNS.index("run_id")]
    path.write_text("".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])  # torn mid-row
    assert len(read_table(str(path))) == 3  # the torn line does not read as a row
    again = FakeExecutor()
    with caplog.at_level("WARNING", logger="drake_mlmpc"):
        rows = run_campaign(SPEC, str(path), again, progress=False)
    assert "dropped a torn last row" in caplog.text and "flown again" in caplog.text
    assert [str(r) for r in again.flown] == [last_id]
    assert len(rows) == 4 and path.read_text().count("\n") == 5  # header + 4 whole rows
    assert summarize(rows)  # every row reads


def test_a_malformed_row_is_left_out_and_named(tmp_path):
    path = tmp_path / "t.csv"
    run_campaign(SPEC, str(path), FakeExecutor(), progress=False)
    lines = path.read_text().splitlines(keepends=True)
    glued = lines[2].rstrip("\n") + lines[3]  # two rows glued on one line
    bad_number = lines[4].replace("0.5", "obstacles", 1)
    path.write_text(lines[0] + lines[1] + glued + bad_number)
    problems = []
    rows = read_table(str(path), problems)
    assert len(rows) == 1
    assert len(problems) == 2 and "line 3" in problems[0] and "cells" in problems[0]
    assert "'obstacles'" in problems[1]
    assert summarize(rows)


def test_summary_tables_fit_100_columns():
    cells = [(c, b) for c in ("ml-cbac-diff", "ml-mpc") for b in ("ipopt", "rti")] * 5
    rows = []
    for i, (c, b) in enumerate(cells):
        row = {k: 0.0 for k in COLUMNS}
        row.update(run_id=i, scenario="obstacles_course_long", truth="aero-shift-long",
                   configuration=c, backend=b, seed=i // 4, rmse=0.01 * (1 + i % 3),
                   max_error=0.05, bound_coverage=1.0, model="", metric="", error="", tube="")
        rows.append(row)
    text = format_summary(summarize(rows, "ml-mpc"))
    assert max(len(line) for line in text.splitlines()) <= 100, text
    assert "RMSE / ref" in text and "max err mean" in text and "ml-cbac-diff/ipopt" in text


def test_pivot_tables_fit_100_columns_with_five_truths():
    from drake_mlmpc.campaign import format_pivot
    rows = []
    for i, (truth, c) in enumerate([(t, c) for t in ("in-class", "aero-shift", "dryden", "gusts",
                                                       "mismatch")
                                    for c in ("nominal", "ml-mpc")] * 3):
        row = {k: 0.0 for k in COLUMNS}
        row.update(run_id=i, scenario="figure8", truth=truth, configuration=c, backend="rti",
                   seed=i // 10, rmse=0.01 + 0.001 * i, max_error=0.05, model="", metric="",
                   error="", tube="")
        rows.append(row)
    summary = summarize(rows, "ml-mpc")
    for value in ("rmse", "ratio"):
        text = format_pivot(summary, value)
        assert max(len(line) for line in text.splitlines()) <= 100, text
        assert all(t in text for t in ("in-class", "mismatch")) and "nominal" in text


def test_the_neural_fly_campaign_flies_its_figure8_at_its_wind_speeds():
    """Neural-Fly's trajectory (x = 1.25 sin t, z = 0.75 sin 2t about 2.15 m, its public
    data's) and wind speeds, long enough for its metric (10 s, then two laps)."""
    import math
    import os
    from drake_mlmpc.campaign import load_campaign, run_scenario
    path = os.path.join(os.path.dirname(__file__), "..", "examples", "campaigns",
                        "neural-fly.yaml")
    runs = expand_campaign(load_campaign(path))
    speeds = set()
    for run in runs:
        scenario = run_scenario(run)
        ref = scenario.reference
        assert (ref.amplitude_x, ref.amplitude_z, ref.centre) == (1.25, 0.75, (0.0, 0.0, 2.15))
        assert ref.period == pytest.approx(2 * math.pi)
        assert scenario.duration >= 10.0 + 2 * ref.period - 1e-9
        assert scenario.wind.direction == (0.0, 1.0, 0.0)
        speeds.add(scenario.wind.speed)
    assert speeds == {0.0, 4.2, 8.5, 12.1}
    assert {r.configuration for r in runs} >= {"ml-mpc", "indi", "l1", "ml-cbac"}


def test_every_shipped_campaign_spec_expands():
    """examples/campaigns/*.yaml: each a valid grid; the vehicle campaigns fly the vehicle
    they are named after, the realistic evaluation and the estimator's campaign the
    realistic vehicle, and the recorded ones the ideal vehicle their numbers are of."""
    import glob
    import os
    from drake_mlmpc.campaign import load_campaign, run_scenario
    folder = os.path.join(os.path.dirname(__file__), "..", "examples", "campaigns")
    paths = sorted(glob.glob(os.path.join(folder, "*.yaml")))
    assert len(paths) >= 12
    for path in paths:
        runs = expand_campaign(load_campaign(path))
        name = os.path.basename(path)
        kinds = {run_scenario(r).vehicle.kind for r in runs[:: max(1, len(runs) // 7)]}
        if name.startswith("vehicle-"):
            assert kinds == {name.split("-")[1].split(".")[0]}, (name, kinds)
        elif name.startswith("evaluation-realistic") or name in ("estimator-measurement.yaml",
                                                                  "neural-fly.yaml"):
            assert kinds == {"realistic"}, (name, kinds)
        elif name not in ("smoke.yaml",):
            assert kinds == {"ideal"}, (name, kinds)
