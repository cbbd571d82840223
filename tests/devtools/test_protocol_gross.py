"""The gross-error protocol (``validate --scene gross``): its cases, one case against the truth,
and its summary by hand."""

from __future__ import annotations

import pytest

from formcheck.devtools.gross_protocol import (
    GROSS_OFFSETS_MM,
    N_GROSS_SCENES,
    GrossSpec,
    gross_cases,
    gross_table_text,
    run_gross_case,
    summarize_gross,
)


def test_cases_are_every_scene_side_and_offset_and_a_seeded_subset():
    cases = gross_cases(None, 0)
    assert len(cases) == N_GROSS_SCENES * 4 * len(GROSS_OFFSETS_MM) == len({c for _, c in cases})
    assert [i for i, _ in cases] == list(range(len(cases)))
    sub = gross_cases(10, 3)
    assert sub == gross_cases(10, 3) and len(sub) == 10 and sub == sorted(sub) and set(sub) <= set(cases)
    assert gross_cases(10, 4) != sub


def test_a_profile_set_a_width_off_is_never_passed():
    """Scene 0 with its top side 60 mm inward: out of tolerance, so fail or inconclusive; where the
    side is measured, it is measured where it stands."""
    (row,) = run_gross_case(GrossSpec(), 5, (0, 0, -60.0))
    assert row["case"] == 5 and row["side"] == "top" and row["offset_mm"] == -60.0
    assert row["verdict"] in ("fail", "inconclusive")
    if row["side_measured"]:
        assert abs(row["side_error_mm"]) <= max(2 * row["side_U_mm"], 0.5)


def _row(case, off, verdict, err=None, U=None):
    return {
        "case": case,
        "scene": 0,
        "side": "left",
        "offset_mm": off,
        "verdict": verdict,
        "side_measured": err is not None,
        "side_error_mm": err,
        "side_U_mm": U,
    }


def test_summary_by_hand():
    rows = [
        _row(0, 8.0, "fail", 0.1, 0.3),
        _row(1, 8.0, "pass", -7.0, 0.2),  # measured on another edge, and passed: the worst bug
        _row(2, -60.0, "inconclusive"),
        _row(3, -60.0, "fail", 0.4, 0.3),
    ]
    s = summarize_gross(rows)
    assert s["cases"] == 4
    assert s["verdicts_by_offset"] == {
        "+8": {"pass": 1, "fail": 1, "inconclusive": 0},
        "-60": {"pass": 0, "fail": 1, "inconclusive": 1},
    }
    assert s["false_passes"] == [(1, 0, "left", 8.0)]
    assert (s["sides_measured"], s["sides_within_U"], s["sides_on_another_edge"]) == (3, 1, 1)
    text = gross_table_text(s)
    assert "false passes: 1 of 4 (case, scene, side, offset: [(1, 0, 'left', 8.0)])" in text
    lines = text.splitlines()
    assert lines.index(next(ln for ln in lines if ln.strip().startswith("-60"))) < lines.index(
        next(ln for ln in lines if ln.strip().startswith("+8"))
    )  # by offset


@pytest.mark.parametrize("n", [0, 1])
def test_summary_of_nothing_measured(n):
    s = summarize_gross([_row(0, 30.0, "inconclusive")] * n)
    assert s["sides_measured"] == 0 and s["false_passes"] == [] and s["cases"] == n
