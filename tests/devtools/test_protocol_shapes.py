"""Issue 10's validation protocol on shapes (:mod:`formcheck.devtools.shapes_protocol`, ``validate --scene shapes``):
its cases, its rows, its summary and table, a small run against the accuracy targets, and the command."""

from __future__ import annotations

import csv
import json

import pytest
from click.testing import CliRunner

from formcheck.cli import cli
from formcheck.devtools.shapes_protocol import (
    N_SHAPE_CASES,
    SHAPE_TARGETS,
    SHAPES,
    WRONG_EDGE_MM,
    ShapeSpec,
    _group,
    run_shape_case,
    shape_cases,
    shapes_table_text,
    summarize_shapes,
)


def test_the_cases_cycle_through_the_shapes_and_a_subset_is_seeded():
    cases = shape_cases(None, 0)
    assert len(cases) == N_SHAPE_CASES and [s for _, s in cases[:4]] == list(SHAPES)
    a = shape_cases(7, 2)
    assert a == shape_cases(7, 2) and len(a) == 7 and [i for i, _ in a] == sorted(i for i, _ in a)
    assert a != shape_cases(7, 3) and all(s == SHAPES[i % 4] for i, s in a)
    assert shape_cases(1000, 0) == cases


@pytest.mark.parametrize(
    "kind, field, group",
    [
        ("outline", "offset_5", "side offset"),
        ("outline", "orientation_11", "side orientation"),
        ("outline", "extent_y", "element extent"),
        ("outline", "diagonal_2", "element diagonal"),
        ("polygon", "offset_0", "opening side offset"),
        ("polygon", "extent_x", "opening size"),
        ("polygon", "position_y", "opening position"),
        ("polygon", "diagonal_1", "opening diagonal"),
        ("circle", "diameter", "circle diameter"),
        ("circle", "position_x", "opening position"),
    ],
)
def test_groups(kind, field, group):
    assert _group(kind, field) == group


def _row(group, error, U=0.5, shape="l_wall", measured=True):
    return {
        "case": 0,
        "shape": shape,
        "element": "W1",
        "contour": "outline",
        "kind": "outline",
        "field": "offset_0",
        "group": group,
        "truth": 1.0,
        "measured": measured,
        "error": error if measured else None,
        "U": U if measured else None,
        "reason": "",
    }


def _verdict(v, inside):
    return {
        "case": 0,
        "shape": "l_wall",
        "element": "W1",
        "field": "verdict",
        "group": "verdict",
        "verdict": v,
        "truth_in_tolerance": inside,
    }


def test_summary_of_hand_made_rows():
    rows = [
        _row("side offset", 0.01),
        _row("side offset", -0.03, U=0.02),
        _row("side offset", 0.0, measured=False),
        _row("opening size", 0.01, shape="pallet"),
        _verdict("pass", True),
        _verdict("pass", False),
        _verdict("fail", False),
        _verdict("inconclusive", True),
    ]
    s = summarize_shapes(rows)
    so = s["groups"]["side offset"]
    assert so["values"] == 3 and so["measured"] == 2
    assert so["mae"] == pytest.approx(0.02) and so["max"] == pytest.approx(0.03) and so["within_U"] == 0.5
    assert so["rmse"] == pytest.approx((0.5 * (0.01**2 + 0.03**2)) ** 0.5)
    assert set(s["by_shape"]) == {"l_wall", "pallet"} and "opening size" in s["by_shape"]["pallet"]
    assert s["targets"] == {
        "side offset": {"mae_max": 0.02, "met": True},
        "opening size": {"mae_max": 0.02, "met": True},
        "circle diameter": {"mae_max": 0.05, "met": False},
    }
    assert s["confusion"] == {
        "pass": {"in": 1, "out": 1},
        "fail": {"in": 0, "out": 1},
        "inconclusive": {"in": 1, "out": 0},
    }
    assert s["false_pass"] == 1 and s["elements"] == 4
    lines = shapes_table_text(s).splitlines()
    assert lines[0].split() == ["group", "unit", "measured", "MAE", "max", "RMSE", "within", "U", "target"]
    assert lines[2].split() == ["opening", "size", "mm", "1/1", "0.010", "0.010", "0.010", "100.0%", "≤0.02"]
    assert lines[3].split() == ["side", "offset", "mm", "2/3", "0.020", "0.030", "0.022", "50.0%", "≤0.02"]
    assert lines[-3] == "targets (MAE): side offset met, opening size met, circle diameter NOT met"
    assert lines[-2] == "straight sides measured: 2, on another edge (over 5 mm off): 0"
    assert lines[-1] == (
        "verdicts of 4 elements against the truth (in/out of tolerance): pass 1/1, fail 0/1, "
        "inconclusive 1/0; false passes: 1"
    )


def test_sides_on_another_edge_are_counted_and_realistic_runs_say_the_targets_are_not_theirs():
    rows = [
        _row("side offset", 0.2),
        _row("side offset", -60.1),  # a profile width off: another edge
        _row("opening side offset", 5.5),
        _row("opening side offset", 4.9),
        _row("side offset", 0.0, measured=False),
        _row("opening size", 60.0),  # not a side: not counted
    ]
    for r in rows:
        r["scene_kind"] = "realistic"
    s = summarize_shapes(rows)
    assert s["kind"] == "realistic" and s["sides_measured"] == 4 and s["sides_wrong_edge"] == 2
    lines = shapes_table_text(s).splitlines()
    assert lines[-3].startswith("targets (MAE, set for ideal scenes; these are realistic): side offset NOT met")
    assert lines[-2] == "straight sides measured: 4, on another edge (over 5 mm off): 2"


@pytest.fixture(scope="module")
def small_run():
    """One case of each shape (an L-shaped wall, a notched wall, a round-holed slab, the three on a pallet)."""
    rows = []
    for i, shape in shape_cases(None, 0)[:4]:
        rows += run_shape_case(ShapeSpec(), i, shape)
    return rows, summarize_shapes(rows)


def test_every_value_of_every_element_gets_a_row(small_run):
    rows, s = small_run
    assert {r["shape"] for r in rows} == set(SHAPES)
    verdicts = [r for r in rows if r["field"] == "verdict"]
    assert [(r["shape"], r["element"]) for r in verdicts] == [
        ("l_wall", "W1"),
        ("notched_wall", "N1"),
        ("round_slab", "S1"),
        ("pallet", "W1"),
        ("pallet", "S1"),
        ("pallet", "N1"),
    ]
    sides = [r for r in rows if r["shape"] == "pallet" and r["element"] == "N1" and r["group"] == "side offset"]
    assert [r["field"] for r in sides] == [f"offset_{i}" for i in range(9)]
    assert {r["kind"] for r in rows if r["group"] == "circle diameter"} == {"circle"}
    assert all(r["measured"] == (r["error"] is not None) for r in rows if r["field"] != "verdict")


def test_the_outlines_are_measured_within_the_targets(small_run):
    _, s = small_run
    g = s["groups"]
    for group in ("side offset", "side orientation", "element extent"):
        assert g[group]["measured"] == g[group]["values"], group  # every side of every element
    assert g["side offset"]["mae"] <= SHAPE_TARGETS["side offset"]
    assert g["side offset"]["within_U"] >= 0.95 and g["element extent"]["within_U"] >= 0.95
    assert g["side orientation"]["mae"] <= 0.005


def test_polygonal_openings_are_measured_within_the_target(small_run):
    _, s = small_run
    g = s["groups"]["opening size"]
    assert g["measured"] >= 0.5 * g["values"]  # a box-out's side may be left ambiguous, never wrong
    assert g["mae"] <= SHAPE_TARGETS["opening size"]
    assert s["groups"]["opening position"]["max"] < 0.1


def test_circle_diameters_are_measured_within_the_target(small_run):
    # detect/circle.py landed while this was written: every circle is measured, within the target
    _, s = small_run
    g = s["groups"]["circle diameter"]
    assert g["measured"] == g["values"] and g["mae"] <= SHAPE_TARGETS["circle diameter"]


def test_no_false_passes(small_run):
    _, s = small_run
    assert s["elements"] == 6 and s["false_pass"] == 0


def _validate(*args):
    return CliRunner().invoke(cli, ["validate", *map(str, args)], catch_exceptions=False, prog_name="formcheck")


def test_validate_scene_shapes(tmp_path):
    out = tmp_path / "v"
    r = _validate("--scene", "shapes", "--subset", "1", "--jobs", "1", "--seed", "5", "--out", out)
    assert r.exit_code == 0, r.output
    data = json.loads((out / "results.json").read_text())
    assert data["cases"] == 1 and data["spec"]["scene"] == "shapes" and data["spec"]["detectors"] == ["guided"]
    assert data["spec"]["ranges"]["offset_mm"] == 3.0 and data["spec"]["image_size"] == [2592, 1944]
    lines = r.output.splitlines()
    table = shapes_table_text(data["summary"]).splitlines()
    assert lines[0] == "1 scenes (shapes)" and lines[1 : 1 + len(table)] == table
    assert lines[-1] == f"results {out / 'results.csv'} {out / 'results.json'}"
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert {x["case"] for x in rows} == {str(shape_cases(1, 5)[0][0])}
    assert sum(1 for x in rows if x["field"] == "verdict") == data["summary"]["elements"]


def test_validate_scene_shapes_realistic(tmp_path):
    """The same cases rendered realistic: the spec says so, every row carries it, the table says the
    targets are the ideal scenes'."""
    out = tmp_path / "v"
    r = _validate("--scene", "shapes-realistic", "--subset", "1", "--jobs", "1", "--seed", "5", "--out", out)
    assert r.exit_code == 0, r.output
    data = json.loads((out / "results.json").read_text())
    assert data["spec"]["scene"] == "shapes-realistic" and data["spec"]["kind"] == "realistic"
    assert data["summary"]["kind"] == "realistic" and data["summary"]["sides_measured"] > 0
    assert "targets (MAE, set for ideal scenes; these are realistic)" in r.output
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert {x["scene_kind"] for x in rows} == {"realistic"}


def test_a_shapes_spec_of_an_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="unknown scene kind 'photo'"):
        ShapeSpec(kind="photo")  # type: ignore[arg-type]  # what a caller without types may pass


def test_validate_scene_shapes_takes_the_guided_detector_only(tmp_path):
    r = _validate("--scene", "shapes", "--detector", "harris", "--out", tmp_path / "v")
    assert r.exit_code == 2
    assert r.output == (
        "formcheck: error: Invalid value for '--detector': --scene shapes is inspected with the "
        "guided detector only (the harris baseline measures four-sided panels) "
        "(see 'formcheck validate --help')\n"
    )
    assert not (tmp_path / "v").exists()


REALISTIC = ShapeSpec(kind="realistic")


def test_realistic_shapes_give_no_false_pass():
    """Three elements on one pallet, rendered realistic, all built out of tolerance: none passes
    (on this case, today, a side stands 2.2 mm off its truth with U 0.9 mm; no element passes)."""
    rows = run_shape_case(REALISTIC, 0, "pallet")
    verdicts = [r for r in rows if r["field"] == "verdict"]
    assert len(verdicts) == 3 and not any(r["truth_in_tolerance"] for r in verdicts)
    assert all(r["verdict"] != "pass" for r in verdicts), verdicts
    assert {r["scene_kind"] for r in rows} == {"realistic"}


@pytest.mark.xfail(
    strict=True,
    reason=(
        "issues 7 and 10: a wrong edge with a small U on our own realistic renderer (validate --scene "
        "shapes-realistic, case 3, the L-shaped wall): its side s1 shows one strong edge, the profile's outer "
        "top edge, and is measured on it as the inner one, 60 mm (a profile width) off with U 0.14 mm. "
        "The explanation 'a profile set a width inward' is hidden by a faint line at another angle "
        "(coarse.with_outer_proposals compares lines at the side's middle only); comparing them along the "
        "side makes this side inconclusive but lets other wrong explanations win elsewhere (the note of "
        "2026-12-16)"
    ),
)
def test_a_realistic_l_wall_side_is_not_measured_a_profile_width_off():
    rows = run_shape_case(REALISTIC, 3, "l_wall")
    off = [r for r in rows if r["group"] == "side offset" and r["measured"] and abs(r["error"]) > WRONG_EDGE_MM]
    assert not off, [(r["field"], round(r["error"], 2), round(r["U"], 2)) for r in off]


def _wrong_edges(rows, element=None):
    return [
        (r["element"], r["field"], round(r["error"], 2), round(r["U"], 2))
        for r in rows
        if r["group"] == "side offset"
        and r["measured"]
        and abs(r["error"]) > WRONG_EDGE_MM
        and element in (None, r["element"])
    ]


def test_a_realistic_side_with_two_explanations_that_each_make_a_profile_is_not_measured():
    """Case 5 of the realistic pallet: the L-wall's side 5 has two explanations. The true one: its
    top edge and foot make a face, and a highlight stands 4 mm inside its outer top edge. The other:
    a profile a width inward, whose edges agree as one profile's (the true top edge taken for its
    outer one, a table line for its foot). Its inner face would hide the true foot, but a line on a
    face could stand there as well. It was measured 60 mm inward with U 0.65 mm, its rival's
    highlight taken for a refutation; it is now not measured."""
    rows = run_shape_case(REALISTIC, 5, "pallet")
    side5 = next(r for r in rows if r["element"] == "W1" and r["field"] == "offset_5")
    assert not side5["measured"], side5
    assert not _wrong_edges(rows, "W1")


def test_a_realistic_side_whose_top_edges_are_not_one_profiles_is_not_measured():
    """Case 2 of the realistic L-wall: a side measured on the profile's outer top edge as its inner
    one (60 mm off, U 0.55 mm), its "outer edge" 2.4 mm off the width and no foot. Not measured;
    no side of the element on another edge."""
    rows = run_shape_case(REALISTIC, 2, "l_wall")
    side5 = next(r for r in rows if r["element"] == "W1" and r["field"] == "offset_5")
    assert not side5["measured"]
    assert not _wrong_edges(rows)


def test_a_realistic_side_is_not_measured_where_a_profile_with_an_odd_top_edge_stands_against_it():
    """Case 10 of the realistic L-wall, its short side 5: the true profile's foot and outer top edge
    agree, its top edge's fit stands 2.3 mm off them; a profile a width outward has a top edge (the
    true outer one) and a "foot" (the true top edge's image). It was measured on the second, 60 mm
    off with U 0.17 mm, and the element failed while within tolerance. Now the side is not
    measured, and the element does not fail. (Its side 3, measured on an outer top edge alone 20 mm
    off, is left: the note of 2026-12-17.)"""
    rows = run_shape_case(REALISTIC, 10, "l_wall")
    side5 = next(r for r in rows if r["element"] == "W1" and r["field"] == "offset_5")
    assert not side5["measured"], side5
    verdict = next(r for r in rows if r["field"] == "verdict")
    assert verdict["verdict"] != "fail" or not verdict["truth_in_tolerance"]


def test_a_realistic_side_left_on_its_foot_alone_against_a_top_edge_alone_is_not_measured():
    """Case 6 of the realistic notched wall, its side 6: chosen for its top and outer edges, neither
    of which the fine fits find, it was measured on its foot alone, 6.5 mm off (a flange's end),
    with U 0.11 mm. The other explanation, a top edge alone, is about as well seen once that credit
    is gone: the side is not measured."""
    rows = run_shape_case(REALISTIC, 6, "notched_wall")
    side6 = next(r for r in rows if r["element"] == "N1" and r["field"] == "offset_6")
    assert not side6["measured"], side6
    assert not _wrong_edges(rows)


def test_a_width_the_design_states_bounds_the_limit_of_one_profile():
    """Case 12 of the realistic L-wall: the design states a 60 mm profile; the fine fits measured it
    on two sides 0.65 mm apart, which opened the limit within which two top edges count as one
    profile to 2.6 mm. Side 5's top edges, 2.1-2.4 mm off the width (one of them not this profile's
    edge, no foot by the top edge), passed, and it was measured 52 mm off with U 0.6 mm. With the
    design's width the limit is 1 mm and the side is not measured."""
    rows = run_shape_case(REALISTIC, 12, "l_wall")
    side5 = next(r for r in rows if r["element"] == "W1" and r["field"] == "offset_5")
    assert not side5["measured"], side5
