"""``make bench`` (:mod:`formcheck.devtools.bench`): scoring a photoreal scene set, on a tiny set made
here in the layout of ``../shared/scenes`` (a ``manifest.json``; per case an image, ``design.json``,
``camera.yaml`` and ``truth.json``), and the Markdown it writes."""

import json

import cv2
import numpy as np
import pytest

from formcheck import files as fio
from formcheck.design import rectangle_design
from formcheck.devtools.benchpage import render_md
from formcheck.devtools.photoreal import photoreal
from formcheck.devtools.protocol import summarize
from formcheck.devtools.shapes_protocol import summarize_shapes
from formcheck.synth import Deviations, default_camera, generate

SIDES = ("top", "right", "bottom", "left")
SUMMARY_KEYS = {
    "cases",
    "measured",
    "mae_w_mm",
    "mae_h_mm",
    "max_mm",
    "mae_o_deg",
    "bias_mm",
    "wrong_edges",
    "sides_wrong_edge",
    "sides_measured",
    "false_passes",
    "within_U",
    "verdicts_right",
}


def _truth(sc, expected, lie_mm=0.0):
    """The scene's truth as ../shared/scenes writes it; ``lie_mm`` added to the width and to the
    right side's offset (a truth the image does not show)."""
    t = sc.truth
    return {
        "image": "image.png",
        "expected": expected,
        "deviations": {
            "width_mm": t["width_deviation_mm"] + lie_mm,
            "height_mm": t["height_deviation_mm"],
            "orientation_deg": {n: t["sides"][n]["orientation_deviation_deg"] for n in SIDES},
            "offset_mm": {n: t["sides"][n]["offset_mm"] + (lie_mm if n == "right" else 0.0) for n in SIDES},
        },
    }


@pytest.fixture(scope="module")
def scene_set(tmp_path_factory):
    """Four cases: within tolerance; 9 mm too wide; an empty table; and one whose truth file claims a
    9 mm width error the image does not show (a wrong edge and a false pass, as the scorer counts them)."""
    root = tmp_path_factory.mktemp("scenes") / "tiny"
    design = rectangle_design(3000, 1500, 200, panel_id="tiny")
    camera = default_camera(design, image_size=(1296, 972))
    ok = generate(design, camera, Deviations(offsets_mm=(0.5, 1.0, -0.5, 0.0), rotations_deg=(0, 0.2, 0, -0.1)))
    wide = generate(design, camera, Deviations(offsets_mm=(0.0, 9.0, 0.0, 0.0)))
    blank = np.full((972, 1296), 118, np.uint8)
    cases = [
        ("c0", ok.image, _truth(ok, "pass")),
        ("c1", wide.image, _truth(wide, "fail")),
        ("c2", blank, {**_truth(ok, "not-pass")}),
        ("c3", ok.image, _truth(ok, "fail", lie_mm=9.0)),
    ]
    manifest = {"set": "tiny", "n_cases": len(cases), "cases": []}
    for name, img, truth in cases:
        d = root / name
        d.mkdir(parents=True)
        cv2.imwrite(str(d / "image.png"), img)
        (d / "design.json").write_text(json.dumps({**design.to_dict(), "panel_id": name}))
        fio.write_camera(d / "camera.yaml", camera)
        (d / "truth.json").write_text(json.dumps({"case": name, **truth}))
        manifest["cases"].append({"case": name, "image": "image.png", "expected": truth["expected"]})
    (root / "manifest.json").write_text(json.dumps(manifest))
    return root


@pytest.fixture(scope="module")
def scored(scene_set):
    return photoreal(scene_set)


def test_photoreal_summary_keys_and_counts(scored):
    s = scored["summary"]
    assert set(s) == SUMMARY_KEYS
    assert s["cases"] == 4 and s["measured"] == 3  # the empty table is not measured
    assert [c["case"] for c in scored["cases"]] == ["c0", "c1", "c2", "c3"]
    assert [c["verdict"] for c in scored["cases"]] == ["pass", "fail", "inconclusive", "pass"]
    assert s["wrong_edges"] == 1  # c3's 9 mm "error"
    assert (s["sides_wrong_edge"], s["sides_measured"]) == (1, 12)  # c3's right side; c2 has none
    assert s["false_passes"] == 1  # c3: a pass where the truth says fail
    assert s["verdicts_right"] == 3  # c0, c1, and c2 (not-pass: inconclusive counts)
    assert scored["cases"][2]["errors"] == []


def test_photoreal_errors_and_their_summary(scored):
    by = {c["case"]: c for c in scored["cases"]}
    for name in ("c0", "c1"):
        kinds = [k for k, _, _ in by[name]["errors"]]
        assert kinds == ["w", "h", "o", "o", "o", "o"]
        assert all(abs(e) < 0.2 for k, e, _ in by[name]["errors"] if k in "wh")  # the guided detector, ideal scenes
        assert all(U > 0 for _, _, U in by[name]["errors"])
    w = [abs(e) for c in scored["cases"] for k, e, _ in c["errors"] if k == "w"]
    h = [abs(e) for c in scored["cases"] for k, e, _ in c["errors"] if k == "h"]
    s = scored["summary"]
    assert s["mae_w_mm"] == pytest.approx(np.mean(w)) and s["mae_h_mm"] == pytest.approx(np.mean(h))
    assert s["max_mm"] == pytest.approx(max(w + h)) and 8.8 < s["max_mm"] < 9.2  # c3's
    within = [abs(e) <= U for c in scored["cases"] for _, e, U in c["errors"]]
    assert s["within_U"] == pytest.approx(np.mean(within))


def test_photoreal_of_a_missing_set_is_none(tmp_path):
    assert photoreal(tmp_path / "nope") is None
    (tmp_path / "empty").mkdir()
    assert photoreal(tmp_path / "empty") is None  # a folder without a manifest


def _row(det, err):
    return {
        "case": 0,
        "detector": det,
        "measured": True,
        "verdict": "pass",
        "truth_in_tolerance": True,
        **{f"err_{k}": err for k in ("dw_mm", "dh_mm", "dol_deg", "dor_deg")},
        **{f"U_{k}": 1.0 for k in ("dw_mm", "dh_mm", "dol_deg", "dor_deg")},
    }


def test_render_md_has_its_sections(scored, tmp_path):
    sp = {
        "image": "4000x3000 JPEG q90 (realistic scene), 3.1 MB",
        "imread_s": (0.100, 0.090),
        "inspect_s": (0.120, 0.110),
        "inspect_harris_s": (0.300, 0.280),
        "stages_s": {"detect (guided)": (0.05, 0.04)},
        "guided_substages_s": {"bands": 0.002},
        "ratio_rounds": (1.05, 1.2, 1.41),
    }
    su = {"command": "formcheck inspect --help", "inspect_help_s": (0.30, 0.25), "inspect_imports_s": (0.50, 0.45)}
    acc = {"ideal": {"summary": summarize([_row("guided", 0.01)]), "cases": 1, "elapsed_s": 12.4}}
    val = tmp_path / "results.json"
    val.write_text(
        json.dumps(
            {
                "cases": 2401,
                "elapsed_s": 600.0,
                "jobs": 2,
                "spec": {"scene": "ideal"},
                "summary": summarize([_row("harris", 0.5)]),
            }
        )
    )
    shape_row = {"group": "side offset", "field": "offset_0", "shape": "l_wall", "measured": True, "error": -60.0}
    shapes = {"realistic": {"summary": summarize_shapes([{**shape_row, "U": 0.1, "scene_kind": "realistic"}])}}
    shapes["realistic"].update(cases=1, elapsed_s=15.0)
    md = render_md(sp, su, acc, {"full": str(val)}, {"tiny": scored, "absent": None}, shapes=shapes)
    lines = md.splitlines()
    heads = [ln for ln in lines if ln.startswith("#")]
    assert heads == [
        "# Benchmarks",
        "## Speed: one 12 MP image",
        "## Start-up",
        "## Accuracy on generated scenes",
        "### ideal scenes: random subset of 1 cases (12 s)",
        "### Reading the numbers",
        "## Accuracy on generated shapes (issue 10)",
        "### realistic shapes: 1 of the 40 cases (15 s)",
        "### Photoreal scenes from another renderer: `tiny`",
        "### Validation run, full: 2401 cases, 10.0 min on 2 processes",
    ]
    assert (
        "Ratio inspect / imread: **1.20** (requirement: at most 1.5). Round by round: median 1.20, 10-90 % 1.05-1.41."
        in lines
    )
    assert "| `cv2.imread` (colour, the reference) | 100.0 ms (min 90.0) |" in lines
    assert "| detect (guided) | 50.0 ms (min 40.0) |" in lines and "| bands | 2.0 ms |" in lines
    assert "- `formcheck inspect --help`: 300.0 ms (min 250.0);" in lines
    m = scored["summary"]
    row = next(ln for ln in lines if ln.startswith(f"| {m['measured']}/{m['cases']} |"))
    assert f"| {m['wrong_edges']} ({m['sides_wrong_edge']} of {m['sides_measured']}) | {m['false_passes']} |" in row
    assert f"| {m['verdicts_right']} |" in row
    assert md.count("dw_mm     paper") == 2  # Table 1 beside the paper, in the accuracy and the validation run
    assert md.endswith("\n") and "`absent`" not in md
    assert "straight sides measured: 1, on another edge (over 5 mm off): 1" in lines


def test_other_commands_sections_are_kept():
    from formcheck.devtools.benchpage import _kept_sections

    page = "# Benchmarks\nold speed\n<!-- station-benchmark: begin -->\n| db | 18 |\n<!-- station-benchmark: end -->\ntail\n"
    kept = _kept_sections(page)
    assert kept.splitlines()[:3] == [
        "<!-- station-benchmark: begin -->",
        "| db | 18 |",
        "<!-- station-benchmark: end -->",
    ]
    assert "old speed" not in kept and "tail" not in kept


def test_ratios_come_from_runs_taken_in_turns():
    from formcheck.devtools.bench import _in_turns

    calls = []
    got = _in_turns({k: (lambda k=k: calls.append(k)) for k in "abc"}, 4)
    assert calls == [*"abc", *"bca", *"cab", *"abc"]  # each round starts one later
    assert set(got) == set("abc") and all(0.0 <= lo <= med for med, lo in got.values())


def test_round_ratios_are_each_rounds_own():
    """The ratio of each round's two times, not of the medians: 10th, 50th and 90th percentiles."""
    from formcheck.devtools.bench import _in_turns, _round_ratios

    rounds: dict = {}
    got = _in_turns({"imread": lambda: None, "inspect": lambda: None}, 3, rounds)
    assert set(rounds) == {"imread", "inspect"} and all(len(v) == 3 for v in rounds.values())
    assert got["imread"][0] == sorted(rounds["imread"])[1]
    # a slow round of the reference (the machine's state) moves the median ratio less than the medians'
    r = {"imread": [0.05, 0.05, 0.05, 0.05, 0.07], "inspect": [0.08, 0.08, 0.08, 0.08, 0.1]}
    lo, med, hi = _round_ratios(r)
    assert med == pytest.approx(1.6) and lo <= med <= hi and hi == pytest.approx(1.6)
    assert lo == pytest.approx(0.1 / 0.07 + 0.4 * (1.6 - 0.1 / 0.07))


def test_the_page_has_the_gross_errors_false_passes():
    from formcheck.devtools.gross_protocol import summarize_gross

    rows = [
        {
            "case": k,
            "scene": 0,
            "side": "top",
            "offset_mm": off,
            "verdict": v,
            "side_measured": False,
            "side_error_mm": None,
            "side_U_mm": None,
        }
        for k, (off, v) in enumerate([(8.0, "fail"), (-60.0, "inconclusive")])
    ]
    sp = {
        "image": "x",
        "imread_s": (0.1, 0.1),
        "inspect_s": (0.12, 0.11),
        "inspect_harris_s": (0.3, 0.28),
        "stages_s": {},
    }
    su = {"command": "formcheck inspect --help", "inspect_help_s": (0.3, 0.25), "inspect_imports_s": (0.5, 0.45)}
    gross = {"summary": summarize_gross(rows), "cases": 2, "elapsed_s": 3.0}
    md = render_md(sp, su, {}, {}, gross=gross)
    lines = md.splitlines()
    assert "## Gross errors: false passes" in lines
    assert "### 2 realistic rectangles, one side set off (3 s)" in lines
    assert "false passes: 0 of 2" in lines
    assert render_md(sp, su, {}, {}).count("Gross errors") == 0  # not run: no section
