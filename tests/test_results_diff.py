"""``training.results_diff``: the cells and verdicts it reports moved are exactly the ones that
did, and unchanged files, cells and verdicts are not reported."""

import pytest

from training.results_diff import compare_csv, compare_verdicts, verdict_lines

OLD = "fitness,velocity,frequency,verdict\nbalance,0.1,2.5,holds\nenergy,0.3,1.0,partly\n"


def test_unchanged_csv_moves_nothing():
    c = compare_csv("t.csv", OLD, OLD)
    assert (c.compared, c.moved, c.text, c.reshaped) == (4, 0, [], "")


def test_moved_cells_are_counted_with_their_largest_relative_change():
    new = "fitness,velocity,frequency,verdict\nbalance,0.1,2.6,holds\nenergy,0.3,1.5,partly\n"
    c = compare_csv("t.csv", OLD, new)
    assert c.compared == 4 and c.moved == 2
    assert sorted(c.relative) == pytest.approx([0.1 / 2.5, 0.5])
    assert c.largest == "frequency at fitness=energy: 1.0 → 1.5"


def test_text_cells_and_reshaping_are_reported():
    new = OLD.replace("partly", "does not hold")
    assert compare_csv("t.csv", OLD, new).text == [
        "verdict at fitness=energy: partly → does not hold"
    ]
    assert compare_csv("t.csv", OLD, OLD + "weighted,0.6,2.5,holds\n").reshaped == "2 × 4 → 3 × 4"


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
        ("vs (a) better", "vs (b) mixed"),
    ]
    assert compare_verdicts("f.md", old, old.replace("0.0114", "0.0120")) == []
    new = old.replace("**does not hold**", "**partly**").replace("(b) mixed", "(b) worse")
    changes = compare_verdicts("f.md", old, new)
    assert len(changes) == 2
    assert changes[0].endswith("does not hold → partly")
    assert changes[1].endswith("vs (a) better, vs (b) mixed → vs (a) better, vs (b) worse")
