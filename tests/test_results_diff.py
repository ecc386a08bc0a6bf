"""``training.results_diff``: the cells and verdicts it reports moved are exactly the ones that
did, and unchanged files, cells and verdicts are not reported."""

import pytest

from training.results_diff import compare_csv, compare_verdicts, verdict_lines

OLD = "fitness,velocity,frequency,verdict\nbalance,0.1,2.5,holds\nenergy,0.3,1.0,partly\n"


def test_unchanged_csv_moves_nothing():
    groups = compare_csv("t.csv", OLD, OLD)
    assert [g.path for g in groups] == ["t.csv [fitness=balance]", "t.csv [fitness=energy]"]
    assert [(g.compared, g.moved, g.text, g.reshaped) for g in groups] == [(2, 0, [], "")] * 2


def test_moved_cells_are_counted_with_their_largest_relative_change():
    new = "fitness,velocity,frequency,verdict\nbalance,0.1,2.6,holds\nenergy,0.3,1.5,partly\n"
    balance, energy = compare_csv("t.csv", OLD, new)
    assert (balance.moved, energy.moved) == (1, 1)
    assert balance.relative == pytest.approx([0.1 / 2.5])
    assert energy.largest == "frequency at fitness=energy: 1.0 → 1.5"


def test_wall_time_columns_are_counted_apart():
    old = "method,wall_seconds,fitness\nga,12.5,1.0\n"
    (c,) = compare_csv("t.csv", old, "method,wall_seconds,fitness\nga,9.0,1.0\n")
    assert (c.compared, c.moved, c.timing) == (1, 0, 1)


def test_text_cells_and_reshaping_are_reported():
    new = OLD.replace("partly", "does not hold")
    _, energy = compare_csv("t.csv", OLD, new)
    assert energy.text == ["verdict at fitness=energy: partly → does not hold"]
    (c,) = compare_csv("t.csv", OLD, OLD + "weighted,0.6,2.5,holds\n")
    assert c.reshaped == "2 × 4 → 3 × 4"


def test_verdict_lines_are_paired_and_only_changes_reported():
    old = (
        "- **C1** smoother. Measured: 0.0114 rad. Verdict: **does not hold**.\n"
        "- **C2** no fall. Measured: fell = False. Verdict: **holds**.\n"
        "- flat, (d) vs best: 0.1 (a). Verdicts: vs (a) better, vs (b) mixed.\n"
        "Plain text with holds but not bold.\n"
    )
    assert [v for _, v in verdict_lines(old)] == [
        ("does not hold",),
        ("holds",),
        ("vs (a): better", "vs (b): mixed"),
    ]
    assert compare_verdicts("f.md", old, old.replace("0.0114", "0.0120")) == []
    new = old.replace("**does not hold**", "**partly**").replace("(b) mixed", "(b) worse")
    changes = compare_verdicts("f.md", old, new)
    assert len(changes) == 2
    assert changes[0].endswith("does not hold → partly")
    assert changes[1].endswith("vs (b): mixed → worse")


def test_verdict_cells_of_table_rows_are_compared_by_row_label():
    old = "| condition | d vs a | e vs d |\n|---|---|---|\n| flat | better | **worse** |\n"
    new = old.replace("**worse**", "as good")
    assert verdict_lines(old) == [("flat", ("d vs a: better", "e vs d: worse"))]
    (change,) = compare_verdicts("r.md", old, new)
    assert change.endswith("«flat…»: e vs d: worse → as good")
