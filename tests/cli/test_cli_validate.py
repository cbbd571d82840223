"""``formcheck validate`` in-process: a two-case run (``--subset 2 --jobs 1``), its table and files,
refusing to overwrite without --force, and usage errors as one whole line."""

from __future__ import annotations

import csv
import json
import re

import pytest
from click.testing import CliRunner

import formcheck.devtools.protocol
from formcheck.cli import cli
from formcheck.devtools.protocol import subset, table_text

ARGS = ["validate", "--subset", "2", "--jobs", "1"]


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False, prog_name="formcheck")


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate") / "v"
    return out, run(*ARGS, "--out", out)


def test_two_cases_write_their_rows_and_summary(two):
    out, r = two
    assert r.exit_code == 0, r.output
    rows = list(csv.DictReader((out / "results.csv").open()))
    cases = [i for i, _ in subset(2, 0)]
    assert [(int(x["case"]), x["detector"]) for x in rows] == [(c, d) for c in cases for d in ("guided", "harris")]
    data = json.loads((out / "results.json").read_text())
    assert data["cases"] == 2 and data["jobs"] == 1
    assert data["spec"] == {
        "scene": "ideal",
        "image_size": [2592, 1944],
        "width_mm": 3000.0,
        "height_mm": 1500.0,
        "thickness_mm": 200.0,
        "camera_height_mm": 4500.0,
        "detectors": ["guided", "harris"],
        "seed": 0,
    }
    assert set(data["summary"]) == {"guided", "harris"}
    assert data["summary"]["guided"]["measured"] == 2
    # the guided detector on ideal scenes: hundredths of a millimetre
    assert data["summary"]["guided"]["dw_mm"]["max"] < 0.1 and data["summary"]["guided"]["dh_mm"]["max"] < 0.1


def test_two_cases_print_table_1_and_where_the_results_are(two):
    out, r = two
    data = json.loads((out / "results.json").read_text())
    lines = r.output.splitlines()
    assert lines[0] == "2 scenes (ideal)"  # the progress bar's label (stderr, not a terminal)
    table = table_text(data["summary"]).splitlines()
    assert lines[1 : 1 + len(table)] == table
    assert lines[1 + len(table)] == ""
    assert re.fullmatch(r"2 scenes, \d+ s on 1 process\(es\)", lines[2 + len(table)]), lines[2 + len(table)]
    assert lines[3 + len(table) :] == [f"results {out / 'results.csv'} {out / 'results.json'}"]
    # the summary written is the one of the rows written
    rows = list(csv.DictReader((out / "results.csv").open()))
    for det in ("guided", "harris"):
        err = [abs(float(x["err_dw_mm"])) for x in rows if x["detector"] == det]
        assert data["summary"][det]["dw_mm"]["max"] == pytest.approx(max(err))


def test_validate_refuses_to_overwrite_before_any_scene(two, monkeypatch):
    out, _ = two

    def never(*a, **k):
        raise AssertionError("a scene ran before the outputs were checked")

    monkeypatch.setattr(formcheck.devtools.protocol, "run_case", never)
    before = (out / "results.csv").read_bytes(), (out / "results.json").read_bytes()
    r = run(*ARGS, "--out", out)
    assert r.exit_code == 2
    assert r.output == f"formcheck: error: output file exists: {out / 'results.csv'} (use --force to replace it)\n"
    assert ((out / "results.csv").read_bytes(), (out / "results.json").read_bytes()) == before


def test_validate_force_replaces(tmp_path, monkeypatch):
    out = tmp_path / "v"
    out.mkdir()
    (out / "results.csv").write_text("old")

    def one_row(args):
        spec, index, case = args
        return [
            {"case": index, "detector": d, "measured": False, "verdict": "inconclusive", "reason": "stub"}
            for d in spec.detectors
        ]

    monkeypatch.setattr(formcheck.devtools.protocol, "run_case", one_row)
    r = run("validate", "--subset", "1", "--jobs", "1", "--detector", "harris", "--out", out, "--force")
    assert r.exit_code == 0, r.output
    assert (out / "results.csv").read_text().splitlines()[0] == "case,detector,measured,reason,verdict"
    assert ["harris", "(0/1)", "not", "measured"] in [ln.split() for ln in r.output.splitlines()]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--subset", "0"], "Invalid value for '--subset': 0 is not in the range x>=1."),
        (["--jobs", "0"], "Invalid value for '--jobs': 0 is not in the range 1<=x<=256."),
        (["--detector", "magic"], "Invalid value for '--detector': 'magic' is not one of 'guided', 'harris', 'both'."),
        (
            ["--scene", "photo"],
            "Invalid value for '--scene': 'photo' is not one of 'ideal', 'realistic', 'shapes', 'shapes-realistic', "
            "'gross'.",
        ),
        (
            ["--scene", "gross", "--detector", "harris"],
            "Invalid value for '--detector': --scene gross is inspected with the guided detector only",
        ),
        (["--image-size", "abc"], "Invalid value: image size: expected WIDTHxHEIGHT in pixels, got 'abc'"),
        (["--image-size", "10x10"], "Invalid value: image size: between 64x64 and 60 megapixels"),
    ],
)
def test_validate_usage_errors_are_one_whole_line(tmp_path, args, message):
    r = run("validate", "--subset", "1", "--jobs", "1", "--out", tmp_path / "v", *args)
    assert r.exit_code == 2
    assert r.output == f"formcheck: error: {message} (see 'formcheck validate --help')\n"
    assert not (tmp_path / "v").exists()


def test_a_gross_run_prints_its_verdicts_and_false_passes(tmp_path):
    """``--scene gross``: panels with one side set grossly off; the table gives their verdicts by
    offset and the false passes (none may pass), the files their rows."""
    out = tmp_path / "g"
    r = run("validate", "--scene", "gross", "--subset", "2", "--jobs", "1", "--out", out)
    assert r.exit_code == 0, r.output
    assert "false passes: 0 of 2" in r.output
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 2 and all(row["verdict"] in ("fail", "inconclusive") for row in rows)
    summary = json.loads((out / "results.json").read_text())
    assert summary["spec"]["scene"] == "gross" and summary["summary"]["false_passes"] == []
