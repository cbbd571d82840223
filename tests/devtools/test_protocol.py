"""The paper's validation protocol (:mod:`formcheck.devtools.protocol`): its grid, the seeded
subset, the summary of hand-made rows, and Table 1's layout."""

import math

import numpy as np
import pytest

from formcheck.devtools.protocol import (
    ORIENT_VALUES_DEG,
    PAPER_TABLE_1,
    SIZE_VALUES_MM,
    ValidationSpec,
    _side_offsets,
    grid,
    run_case,
    subset,
    summarize,
    table_text,
)


def test_grid_has_2401_unique_cases_of_the_paper_values():
    g = grid()
    assert len(g) == 2401 and len(set(g)) == 2401
    assert ORIENT_VALUES_DEG == (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)
    assert SIZE_VALUES_MM == (-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0)
    for k, values in enumerate((ORIENT_VALUES_DEG, ORIENT_VALUES_DEG, SIZE_VALUES_MM, SIZE_VALUES_MM)):
        assert sorted({c[k] for c in g}) == list(values)
    assert g[0] == (-1.5, -1.5, -15.0, -15.0) and g[-1] == (1.5, 1.5, 15.0, 15.0)


@pytest.mark.parametrize("n", [1, 2, 17, 300])
def test_subset_is_seeded_sorted_and_of_size_n(n):
    a, b = subset(n, 4), subset(n, 4)
    assert a == b  # seeded: the same cases every time
    assert len(a) == n and len({i for i, _ in a}) == n
    idx = [i for i, _ in a]
    assert idx == sorted(idx)  # in grid order
    g = grid()
    assert all(case == g[i] for i, case in a)
    if n >= 17:
        assert subset(n, 5) != a  # another seed, other cases


def test_subset_all_and_more_than_all():
    assert subset(None, 0) == list(enumerate(grid()))
    assert len(subset(5000, 0)) == 2401


def _row(det, err_dw, err_dh=0.0, err_dol=0.0, err_dor=0.0, U=1.0, verdict="pass", truth_in=True):
    return {
        "case": 0,
        "detector": det,
        "measured": True,
        "verdict": verdict,
        "err_dw_mm": err_dw,
        "err_dh_mm": err_dh,
        "err_dol_deg": err_dol,
        "err_dor_deg": err_dor,
        "U_dw_mm": U,
        "U_dh_mm": U,
        "U_dol_deg": U,
        "U_dor_deg": U,
        "truth_in_tolerance": truth_in,
    }


def test_summarize_by_hand():
    rows = [
        _row("a", 1.0, U=1.5),
        _row("a", -2.0, U=1.5, verdict="fail", truth_in=False),
        _row("a", 0.5, U=0.4, verdict="pass", truth_in=False),  # a false pass
        {
            "case": 3,
            "detector": "a",
            "measured": False,
            "verdict": "inconclusive",
            "err_dw_mm": None,
            "err_dh_mm": None,
            "err_dol_deg": None,
            "err_dor_deg": None,
        },
        _row("b", 0.0, verdict="inconclusive"),
    ]
    s = summarize(rows)
    assert list(s) == ["a", "b"]
    a = s["a"]
    assert a["cases"] == 4 and a["measured"] == 3
    e = [1.0, -2.0, 0.5]  # the measured rows' width errors
    assert a["dw_mm"]["mae"] == pytest.approx(3.5 / 3)
    assert a["dw_mm"]["max"] == 2.0
    assert a["dw_mm"]["rmse"] == pytest.approx(math.sqrt((1 + 4 + 0.25) / 3))
    mean = -0.5 / 3
    assert a["dw_mm"]["std"] == pytest.approx(math.sqrt(sum((x - mean) ** 2 for x in e) / 3))  # population std
    assert a["dw_mm"]["within_U"] == pytest.approx(1 / 3)  # |1.0| <= 1.5 only
    assert a["dh_mm"] == {"mae": 0.0, "max": 0.0, "rmse": 0.0, "std": 0.0, "within_U": 1.0}
    assert a["false_pass"] == 1
    assert a["verdicts"] == {"pass": 2, "fail": 1, "inconclusive": 1}
    assert s["b"]["verdicts"] == {"pass": 0, "fail": 0, "inconclusive": 1} and s["b"]["false_pass"] == 0


def test_summarize_without_measurements_or_U():
    rows = [{"case": 0, "detector": "h", "measured": False, "verdict": "inconclusive"}]
    assert summarize(rows)["h"]["dw_mm"] is None and summarize(rows)["h"]["measured"] == 0
    r = _row("g", 0.3)
    del r["U_dw_mm"]
    assert summarize([r])["g"]["dw_mm"]["within_U"] is None


def test_table_text_has_the_papers_table_1():
    assert PAPER_TABLE_1 == {
        "dw_mm": (0.99, 2.87, 1.16, 0.70),
        "dh_mm": (1.12, 2.11, 1.17, 0.35),
        "dol_deg": (0.019, 0.046, 0.022, 0.012),
        "dor_deg": (0.020, 0.054, 0.024, 0.013),
    }
    text = table_text(summarize([_row("guided", 0.05, 0.02, 0.001, -0.002, U=0.1)]))
    lines = text.splitlines()
    assert lines[0].split() == ["parameter", "source", "MAE", "max", "RMSE", "std", "within", "U"]
    paper = [ln.split() for ln in lines if " paper " in ln]
    assert paper == [
        ["dw_mm", "paper", "0.990", "2.870", "1.160", "0.700"],
        ["dh_mm", "paper", "1.120", "2.110", "1.170", "0.350"],
        ["dol_deg", "paper", "0.0190", "0.0460", "0.0220", "0.0120"],
        ["dor_deg", "paper", "0.0200", "0.0540", "0.0240", "0.0130"],
    ]
    ours = [ln.split() for ln in lines if "guided (1/1)" in ln]
    assert ours[0] == ["guided", "(1/1)", "0.050", "0.050", "0.050", "0.000", "100.0%"]
    assert lines[-1] == (
        "guided: verdicts pass 1, fail 0, inconclusive 0; false passes (pass on a scene out of tolerance): 0"
    )


def test_table_text_for_a_detector_that_measured_nothing():
    text = table_text(summarize([{"case": 0, "detector": "harris", "measured": False, "verdict": "inconclusive"}]))
    assert [ln.split() for ln in text.splitlines() if "harris (0/1)" in ln][0] == ["harris", "(0/1)", "not", "measured"]


def test_run_case_compares_with_the_truth():
    spec = ValidationSpec(image_size=(1296, 972), detectors=("guided",))
    (row,) = run_case((spec, 7, (0.5, -1.0, 5.0, -10.0)))
    assert row["case"] == 7 and row["detector"] == "guided" and row["measured"] is True
    assert (row["dol_deg"], row["dor_deg"], row["dw_mm"], row["dh_mm"]) == (0.5, -1.0, 5.0, -10.0)
    # the guided detector on an ideal scene: errors of hundredths of a mm, within a few U
    assert abs(row["err_dw_mm"]) < 0.2 and abs(row["err_dh_mm"]) < 0.2
    assert abs(row["err_dol_deg"]) < 0.01 and abs(row["err_dor_deg"]) < 0.01
    assert row["truth_in_tolerance"] is False and row["verdict"] == "fail"  # 10 mm short
    assert np.isfinite(row["U_dw_mm"]) and row["U_dw_mm"] > 0
    assert row["sides_measured"] == 4 and row["sides_wrong_edge"] == 0


def test_a_side_on_another_edge_is_counted_also_where_the_scene_is_not_fully_measured():
    """A side standing centimetres off its true offset is counted as on another edge, whatever became
    of the rest of the scene; a side not measured is not counted at all."""
    truth = {"sides": {n: {"offset_mm": 1.0} for n in ("top", "right", "bottom", "left")}}
    rep = {
        "sides": {"top": {"offset_mm": 1.2}, "right": {"offset_mm": 61.0}, "bottom": {"offset_mm": None}, "left": {}}
    }
    assert _side_offsets(rep, truth) == {"sides_measured": 2, "sides_wrong_edge": 1}
    rows = [
        {
            "detector": "guided",
            "measured": False,
            "verdict": "inconclusive",
            "sides_measured": 2,
            "sides_wrong_edge": 1,
        },
        {"detector": "guided", "measured": False, "verdict": "fail", "sides_measured": 3, "sides_wrong_edge": 0},
    ]
    st = summarize(rows)["guided"]
    assert (st["sides_measured"], st["sides_wrong_edge"]) == (5, 1)
    assert "sides measured 5 (in every scene, also those not fully measured), on another edge (over 5 mm off): 1" in (
        table_text({"guided": st})
    )
