"""The campaign summary names the reference its ratios are paired against, and the
reference's own rows do not read as a result."""

from drake_mlmpc.campaign import format_summary, summarize
from drake_mlmpc.campaign.formatting import REFERENCE_CELL


def _row(config, seed, rmse, backend="rti"):
    return {"scenario": "s", "truth": "t", "configuration": config, "wind_index": 0.0,
            "seed": float(seed), "crashed": 0.0, "obstacle_contacts": 0.0, "rmse": rmse,
            "max_error": rmse, "model": "", "metric": "", "backend": backend}


ROWS = ([_row("ml-cbac", seed, 0.02 * (1 + 0.1 * seed)) for seed in range(6)]
        + [_row("ml-mpc", seed, 0.01 * (1 + 0.1 * seed)) for seed in range(6)])


def _line(text, config):
    return next(line for line in text.splitlines() if line.split()[2:3] == [config])


def test_the_summary_names_its_reference_above_the_ratio_column():
    summary = summarize(ROWS, reference="ml-cbac")
    for text in (format_summary(summary, reference="ml-cbac"), format_summary(summary)):
        lines = text.splitlines()
        assert lines[0].startswith("ref = ml-cbac: RMSE / ref pairs each run with ml-cbac's")
        assert "RMSE / ref [95% CI]" in lines[1]
        # The reference's own row: no ratio to itself, no fraction below 1.
        reference = _line(text, "ml-cbac")
        assert reference.endswith(f"{REFERENCE_CELL:>19}{'-':>5}")
        assert "1.00 [1.00, 1.00]" not in text
        # The other rows' numbers are as they were: half the reference's RMSE on every seed.
        assert _line(text, "ml-mpc").endswith("  0.50 [0.50, 0.50] 1.00")
        assert max(len(line) for line in lines) <= 100


def test_the_reference_row_is_labelled_with_several_back_ends_and_alone():
    rows = ROWS + [dict(r, backend="ipopt") for r in ROWS]
    text = format_summary(summarize(rows, reference="ml-mpc"))
    assert text.splitlines()[0].startswith("ref = ml-mpc:")
    for backend in ("rti", "ipopt"):
        assert _line(text, f"ml-mpc/{backend}").endswith(f"{REFERENCE_CELL:>19}{'-':>5}")
        assert _line(text, f"ml-cbac/{backend}").endswith("  2.00 [2.00, 2.00] 0.00")
    # A table of the reference alone (drake-mlmpc summary pairs against ml-mpc by default).
    alone = format_summary(summarize([r for r in ROWS if r["configuration"] == "ml-mpc"],
                                     reference="ml-mpc"))
    assert alone.splitlines()[0].startswith("ref = ml-mpc:")
    assert _line(alone, "ml-mpc").endswith(REFERENCE_CELL + "    -")


def test_a_row_without_pairs_keeps_within_100_columns():
    # nominal flew seeds the reference did not: no pairs, dashes in the ratio columns.
    rows = ROWS + [_row("nominal", seed, 0.05) for seed in (10, 11)]
    text = format_summary(summarize(rows, reference="ml-cbac"))
    assert _line(text, "nominal").endswith(f"{'-':>19}{'-':>5}")
    assert max(len(line) for line in text.splitlines()) <= 100, text


def test_a_summary_without_a_reference_has_no_ratio_column_nor_its_line():
    text = format_summary(summarize(ROWS))
    assert text.splitlines()[0].startswith("scenario") and "ref" not in text
