"""The speed harnesses measure what they say: ``benchmarks/step_systems.py`` times each
system's own callback and counts its calls at the rates the diagram runs them,
``benchmarks/campaign_throughput.py``'s condensed variant reaches every run's planner, and
``benchmarks/neural_fly.py``'s table pairs its runs as it says."""

import sys
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import campaign_throughput  # noqa: E402
import neural_fly  # noqa: E402
import step_systems  # noqa: E402


def test_each_system_is_timed_and_called_at_its_rate():
    rows, replans = step_systems.measure(at=0.5, repeats=3)
    assert set(rows) == {label for _, _, label, _ in step_systems.CALLBACKS}
    assert all(us > 0 for us, _ in rows.values())
    rate = {label: r for label, (_, r) in rows.items()}
    # 100 Hz updates (one more at t = 0 counts in 0.5 s), RK2 at 10 ms: two derivatives.
    assert rate["estimator update"] == pytest.approx(100, abs=2)
    assert rate["CBAC update"] == pytest.approx(100, abs=4)
    assert rate["plant derivatives"] == pytest.approx(200, abs=4)
    assert rate["reference horizon"] == pytest.approx(50, abs=4)
    assert replans == pytest.approx(50, abs=4)


def test_the_condensed_campaign_variant_reaches_every_run(tmp_path):
    from drake_mlmpc.campaign import expand_campaign, run_scenario
    spec = yaml.safe_load(Path(campaign_throughput._spec(str(tmp_path), 2, "condensed"))
                          .read_text())
    runs = expand_campaign(spec)
    assert len(runs) == 4
    for run in runs:
        mpc = run_scenario(run).mpc
        assert (mpc.qp, mpc.backend, mpc.period) == ("condensed", "rti", 0.02)


def test_the_neural_fly_table_pairs_by_seed_and_says_when_the_method_loses():
    """benchmarks/neural_fly.py: the settled error in cm per configuration and wind speed,
    each paired with ml-mpc's run on the same seed; the verdict is 'yes' only where every
    other configuration's paired interval lies above 1."""

    def rows(indi_scale):
        out = []
        for seed, (mine, noise) in enumerate(((0.010, 1.0), (0.012, 1.1), (0.011, 0.9))):
            for config, value in (("ml-mpc", mine), ("indi", mine * indi_scale * noise)):
                out.append({"scenario": "nf-wind8.5", "truth": "in-class", "seed": str(seed),
                            "wind_index": "0", "configuration": config, "crashed": "0",
                            "obstacle_contacts": "0", "settled_error": str(value)})
        return out

    result = neural_fly.tables(rows(2.0))
    mean, lo, hi, ratio, rlo, rhi, runs, crashed = result["in-class"]["indi"][8.5]
    assert runs == 3 and crashed == 0 and mean == pytest.approx(2 * 0.011, rel=0.05)
    assert ratio == pytest.approx(2.0, rel=0.05) and rlo > 1.0
    text = neural_fly.format_tables(result)
    assert "| ml-mpc | 1.10 [" in text and "8.3" in text and text.endswith("yes")
    assert neural_fly.format_tables(neural_fly.tables(rows(0.8))).endswith("no")
