"""``formcheck synth`` in-process: a panel, a pallet file, the built-in example; refusals as one whole line."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from formcheck.cli import cli
from formcheck.design import pallet_from_dict
from formcheck.synth.examples import example_pallet

SMALL = ["--image-size", "648x486"]


def run(*args):
    return CliRunner().invoke(cli, ["synth", *map(str, args)], catch_exceptions=False, prog_name="formcheck")


def _files(out):
    return [
        f"image   {out / 'scene.png'}",
        f"camera  {out / 'camera.yaml'}",
        f"design  {out / 'design.json'}",
        f"truth   {out / 'truth.json'}",
    ]


def test_a_panel(tmp_path):
    out = tmp_path / "p"
    r = run(out, *SMALL, "--offsets", "1,2,0,0")
    assert r.exit_code == 0, r.output
    assert r.output.splitlines() == [*_files(out), "truth: width +2.00 mm, height +1.00 mm"]
    assert "panel_id" in json.loads((out / "design.json").read_text())


def test_the_shapes_example(tmp_path):
    out = tmp_path / "s"
    r = run(out, *SMALL, "--example", "shapes", "--random-deviations", "2", "--seed", "3")
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert lines[:4] == _files(out)
    truth = json.loads((out / "truth.json").read_text())
    w = truth["elements"]["W1"]["deviations"]
    assert lines[4] == (
        f"truth W1: extent x {w['outline']['extent_x']:+.2f} mm, y {w['outline']['extent_y']:+.2f} mm; "
        f"D1 x {w['D1']['extent_x']:+.2f} mm, y {w['D1']['extent_y']:+.2f} mm; "
        f"R1 diameter {w['R1']['diameter']:+.2f} mm"
    )
    assert [ln.split(":")[0] for ln in lines[5:]] == ["truth S1", "truth N1"]
    assert pallet_from_dict(json.loads((out / "design.json").read_text())).pallet_id == "SHAPES"
    assert truth["elements"]["W1"]["inputs"]["offsets_mm"] != [0.0] * 6  # deviated, seeded
    again = tmp_path / "again"
    assert run(again, *SMALL, "--example", "shapes", "--random-deviations", "2", "--seed", "3").exit_code == 0
    assert (again / "scene.png").read_bytes() == (out / "scene.png").read_bytes()


def test_a_pallet_file(tmp_path):
    p = example_pallet("shapes").to_dict()
    p["elements"] = p["elements"][1:2]  # the slab alone
    f = tmp_path / "pallet.json"
    f.write_text(json.dumps(p))
    out = tmp_path / "f"
    r = run(out, *SMALL, "--pallet", f, "--kind", "realistic", "--markers", "60")
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert lines[:5] == [*_files(out), f"markers {out / 'markers.json'}"]
    assert lines[5] == "truth S1: extent x +0.00 mm, y +0.00 mm; R2 diameter +0.00 mm; R3 diameter +0.00 mm"
    assert json.loads((out / "truth.json").read_text())["scene"]["kind"] == "realistic"


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--example", "shapes", "--offsets", "1,0,0,0"],
            "Invalid value: --offsets: not with --pallet or --example (the elements come from the pallet; "
            "--random-deviations deviates them)",
        ),
        (
            ["--example", "shapes", "--opening", "1,1,10,10"],
            "Invalid value: --opening: not with --pallet or --example (the elements come from the pallet; "
            "--random-deviations deviates them)",
        ),
        (["--example", "shapes", "--pallet", "x.json"], "Invalid value: --pallet and --example: give one of them"),
        (
            ["--random-deviations", "2"],
            "Invalid value: --random-deviations: only with --pallet or --example (a panel takes --offsets, --rotations "
            "and --placement)",
        ),
        (["--example", "nope"], "Invalid value for '--example': 'nope' is not 'shapes'."),
        (
            ["--example", "shapes", "--random-deviations", "60"],
            "Invalid value for '--random-deviations': must be a finite number >= 0 and <= 50, got '60'",
        ),
    ],
)
def test_usage_errors_are_one_whole_line(tmp_path, args, message):
    r = run(tmp_path / "o", *SMALL, *args)
    assert r.exit_code == 2
    assert r.output == f"formcheck: error: {message} (see 'formcheck synth --help')\n"
    assert not (tmp_path / "o").exists()


def test_pallets_that_cannot_be_drawn_are_refused(tmp_path):
    p = example_pallet("shapes").to_dict()
    p["elements"][1]["outline"] = [[x - 220, y] for x, y in p["elements"][1]["outline"]]  # 80 mm from W1
    p["elements"][1]["openings"] = []
    f = tmp_path / "pallet.json"
    f.write_text(json.dumps(p))
    r = run(tmp_path / "o", *SMALL, "--pallet", f)
    assert r.exit_code == 2
    assert r.output == "formcheck: error: pallet SHAPES: elements W1 and S1: their profiles overlap on the table\n"
    r = run(tmp_path / "o", *SMALL, "--pallet", tmp_path / "missing.json")
    assert r.exit_code == 2 and r.output.startswith("formcheck: error: ") and len(r.output.splitlines()) == 1
    r = run(tmp_path / "o", *SMALL, "--example", "shapes", "--camera-height", "240")
    assert r.output == "formcheck: error: --camera-height (240 mm) must be above the formwork's top (250 mm)\n"
    assert not (tmp_path / "o" / "scene.png").exists()


def test_a_panel_its_deviations_make_undrawable_is_refused(tmp_path):
    """The left side moved 100 mm in puts the designed opening on its profile (found by the fuzzer:
    it was an internal error)."""
    r = run(tmp_path / "o", *SMALL, "--offsets=0,0,0,-100", "--opening", "100,100,200,200")
    assert r.exit_code == 2
    assert r.output == (
        "formcheck: error: the panel as built with these deviations cannot be drawn: element synthetic: "
        "opening O1 does not lie inside the outline (1 mm clear of it)\n"
    )
    assert not (tmp_path / "o").exists()


def test_refuses_to_overwrite_before_rendering(tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    (out / "truth.json").write_text("mine")
    r = run(out, *SMALL, "--example", "shapes")
    assert r.exit_code == 2
    assert r.output == f"formcheck: error: output file exists: {out / 'truth.json'} (use --force to replace it)\n"
    assert (out / "truth.json").read_text() == "mine" and not (out / "scene.png").exists()
