"""The CLI in-process: exit codes, one-line messages (checked whole), no tracebacks, nothing overwritten."""

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from formcheck import files as fio
from formcheck.cli import cli
from formcheck.files.scene_files import write_scene
from formcheck.synth import Deviations, generate


@pytest.fixture
def scene_dir(tmp_path, design, camera):
    sc = generate(design, camera, Deviations(offsets_mm=(0, 1, 0, 0), rotations_deg=(0, 0.2, 0, 0)))
    paths = write_scene(sc, tmp_path / "s", force=False)
    return paths


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False, prog_name="formcheck")


def error(r) -> str:
    """The one line of a refused run (exit 2): no verdict, no traceback."""
    assert r.exit_code == 2, r.output
    lines = r.output.splitlines()
    assert len(lines) == 1, r.output
    return lines[0]


def _args(p, *extra):
    return ["inspect", p["image"], "--design", p["design"], "--camera", p["camera"], *extra]


def test_pass_writes_json_with_required_keys(scene_dir, tmp_path):
    out = tmp_path / "r.json"
    ov = tmp_path / "o.png"
    r = run(*_args(scene_dir, "--json", out, "--overlay", ov))
    assert r.exit_code == 0, r.output
    assert r.output.splitlines()[-1] == "VERDICT: PASS"
    rep = json.loads(out.read_text())
    assert rep["verdict"] == "pass"
    assert set(rep["sides"]) == {"top", "right", "bottom", "left"}
    for k in ("width", "height"):
        assert {"deviation_mm", "tolerance", "uncertainty", "status"} <= set(rep[k])
    for s in rep["sides"].values():
        assert {"orientation_deviation_deg", "offset_mm", "status", "tolerance", "uncertainty"} <= set(s)
    prov = rep["provenance"]
    assert prov["formcheck_version"] and "inspect" in prov["command"]
    assert len(prov["inputs"]["design"]["sha256"]) == 64 and len(prov["inputs"]["camera"]["sha256"]) == 64
    assert fio.read_image(ov, grayscale=False).shape[2] == 3


def test_fail_exit_1(tmp_path, design, camera):
    sc = generate(design, camera, Deviations(offsets_mm=(0, 9, 0, 0)))
    p = write_scene(sc, tmp_path / "f", force=False)
    r = run(*_args(p))
    assert r.exit_code == 1
    lines = r.output.splitlines()
    assert lines[-2:] == ["VERDICT: FAIL", "  - width deviation +9.0 mm is outside ±5 mm"]


def test_rotated_side_fails(tmp_path, design, camera):
    sc = generate(design, camera, Deviations(rotations_deg=(0, 0, 0, 1.6)))
    p = write_scene(sc, tmp_path / "f", force=False)
    r = run(*_args(p, "--detector", "harris"))
    assert r.exit_code == 1
    lines = r.output.splitlines()
    assert lines[-2] == "VERDICT: FAIL"
    assert re.fullmatch(r"  - side left is rotated \+1\.(5[5-9]|6[0-5])° \(tolerance ±1°\)", lines[-1]), lines[-1]


def test_empty_pallet_is_inconclusive(tmp_path, scene_dir, camera):
    img = np.full((camera.image_size[1], camera.image_size[0]), 118, np.uint8)
    img = (img + np.random.default_rng(1).normal(0, 2, img.shape)).clip(0, 255).astype(np.uint8)
    fio.write_image(tmp_path / "empty.png", img)
    r = run("inspect", tmp_path / "empty.png", "--design", scene_dir["design"], "--camera", scene_dir["camera"])
    assert r.exit_code == 3
    why = "panel not found: no formwork edge measured on any side within ±80 mm of the design position"
    assert r.output.splitlines()[-3:] == ["VERDICT: INCONCLUSIVE", f"  - {why}", f"formcheck: inconclusive: {why}"]


def test_corrupt_image(tmp_path, scene_dir):
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"\x89PNG not really")
    r = run("inspect", bad, "--design", scene_dir["design"], "--camera", scene_dir["camera"])
    assert (
        error(r)
        == f"formcheck: error: cannot decode image: not an image formcheck reads (PNG, JPEG, TIFF or BMP): {bad}"
    )


def test_missing_image(tmp_path, scene_dir):
    r = run("inspect", tmp_path / "nope.png", "--design", scene_dir["design"], "--camera", scene_dir["camera"])
    assert error(r) == f"formcheck: error: image not found: {tmp_path / 'nope.png'}"


def test_malformed_design(tmp_path, scene_dir):
    d = tmp_path / "d.json"
    d.write_text(json.dumps({"panel_id": "x", "outline": [[0, 0], [1, 0]], "thickness": 200}))
    r = run("inspect", scene_dir["image"], "--design", d, "--camera", scene_dir["camera"])
    assert (
        error(r)
        == f"formcheck: error: design file: outline: formcheck measures four-sided contours; got 2 corners ({d})"
    )


def test_camera_does_not_fit_image(tmp_path, scene_dir):
    img = fio.read_image(scene_dir["image"])
    fio.write_image(tmp_path / "small.png", img[:500, :700])
    r = run("inspect", tmp_path / "small.png", "--design", scene_dir["design"], "--camera", scene_dir["camera"])
    assert error(r) == "formcheck: error: the camera file is for 1296x972 images but the image is 700x500"


def test_camera_without_pose(tmp_path, scene_dir):
    cam = fio.read_camera(scene_dir["camera"])
    from formcheck.camera import Camera

    fio.write_camera(tmp_path / "c.yaml", Camera(cam.image_size, cam.camera_matrix, cam.dist_coeffs))
    r = run("inspect", scene_dir["image"], "--design", scene_dir["design"], "--camera", tmp_path / "c.yaml")
    assert error(r) == (
        "formcheck: error: camera file has no pose (rvec, tvec): register the camera to the table first "
        "(formcheck register) or pass --markers"
    )


def test_never_overwrites(scene_dir, tmp_path):
    out = tmp_path / "r.json"
    out.write_text("precious")
    r = run(*_args(scene_dir, "--json", out))
    assert error(r) == f"formcheck: error: output file exists: {out} (use --force to replace it)"
    assert out.read_text() == "precious"
    r = run(*_args(scene_dir, "--json", scene_dir["design"], "--force"))
    assert error(r) == f"formcheck: error: refusing to overwrite an input file: {scene_dir['design']}"
    assert json.loads(scene_dir["design"].read_text())["panel_id"]
    r = run(*_args(scene_dir, "--json", out, "--force"))
    assert r.exit_code == 0 and json.loads(out.read_text())["verdict"] == "pass"


def test_bad_param_and_detector(scene_dir):
    r = run(*_args(scene_dir, "-p", "no_such_param=3"))
    assert error(r) == (
        "formcheck: error: bad detector parameter for guided: no_such_param (known: polarity, "
        "coarse_search_mm, max_angle_deg, strip_mm, min_contrast, min_profile_width_mm, "
        "max_profile_width_mm, ambiguity, fine_halfwidth_mm, end_margin_mm, min_fraction_seen, "
        "min_points, corner_reach, max_rms_px, systematic_px, edge_on_px, edge_on_bias_px, max_step_mm)"
    )
    r = run(*_args(scene_dir, "--detector", "magic"))
    assert error(r) == (
        "formcheck: error: Invalid value for '--detector': 'magic' is not one of 'guided', 'harris'. "
        "(see 'formcheck inspect --help')"
    )


def test_help_has_units():
    r = run("inspect", "--help")
    assert r.exit_code == 0 and "mm" in r.output and "Exit codes" in r.output
    for cmd in ("synth", "validate", "demo"):
        assert run(cmd, "--help").exit_code == 0


def test_synth_refuses_to_overwrite(tmp_path):
    r = run("synth", tmp_path / "x", "--image-size", "640x480")
    assert r.exit_code == 0
    r = run("synth", tmp_path / "x", "--image-size", "640x480")
    assert (
        error(r) == f"formcheck: error: output file exists: {tmp_path / 'x' / 'scene.png'} (use --force to replace it)"
    )


def test_synth_markers_then_inspect_with_markers(tmp_path):
    out = tmp_path / "m"
    r = run("synth", out, "--image-size", "1296x972", "--camera-height", "5200", "--markers", "110", "--noise", "1")
    assert r.exit_code == 0, r.output
    assert (out / "markers.json").exists()
    r = run(
        "inspect",
        out / "scene.png",
        "--design",
        out / "design.json",
        "--camera",
        out / "camera.yaml",
        "--markers",
        out / "markers.json",
        "--json",
        tmp_path / "r.json",
    )
    assert r.exit_code == 0, r.output
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["camera"]["pose_source"] == "markers" and rep["camera"]["moved_mm"] < 1.0
    assert rep["provenance"]["inputs"]["markers"]["sha256"]
    assert re.fullmatch(
        r"camera pose from \d+ markers; moved \d+\.\d mm / \d+\.\d{3} deg from the camera file",
        r.output.splitlines()[1],
    ), r.output


def test_bad_markers_file(scene_dir, tmp_path):
    m = tmp_path / "m.json"
    m.write_text(json.dumps({"dictionary": "DICT_5X5_250", "markers": [{"id": 1, "corners_mm": [[0, 0, 0]] * 3}]}))
    r = run(*_args(scene_dir, "--markers", m))
    assert error(r) == (
        "formcheck: error: markers file: markers[0].corners_mm: a marker needs exactly 4 corners "
        f"[[x, y, z] x 4], got 3 ({m})"
    )


def test_bad_param_value(scene_dir):
    r = run(*_args(scene_dir, "-p", "coarse_search_mm=wide"))
    assert error(r) == (
        "formcheck: error: detector parameter coarse_search_mm must be a finite number > 0 and <= 400, got 'wide'"
    )
    r = run(*_args(scene_dir, "-p", "polarity=sideways"))
    assert (
        error(r) == "formcheck: error: detector parameter polarity must be one of auto, rising, falling, got 'sideways'"
    )


def test_more_bad_inputs_exit_2(scene_dir, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    r = run(*_args(scene_dir, "--json", afile / "r.json"))
    assert error(r) == f"formcheck: error: cannot write {afile / 'r.json'}: Not a directory"
    r = run(*_args(scene_dir, "--markers", tmp_path / "nope.json"))
    assert error(r) == f"formcheck: error: markers file not found: {tmp_path / 'nope.json'}"
    tol = tmp_path / "t.json"
    tol.write_text('{"orientation_deg": Infinity}')
    r = run(*_args(scene_dir, "--tolerances", tol))
    assert error(r) == "formcheck: error: tolerance file: orientation_deg: must be a number > 0 and <= 10 deg, got inf"
    r = run(*_args(scene_dir, "--detector", "harris", "-p", "ksize=4"))
    assert error(r) == "formcheck: error: detector parameter ksize must be one of 1, 3, 5, 7, got 4"
    r = run(*_args(scene_dir, "-p", "coarse_search_mm=inf"))
    assert (
        error(r)
        == "formcheck: error: detector parameter coarse_search_mm must be a finite number > 0 and <= 400, got inf"
    )
    r = run(*_args(scene_dir, "--json", tmp_path / "same.png", "--overlay", tmp_path / "same.png"))
    assert error(r) == f"formcheck: error: two outputs name the same file: {tmp_path / 'same.png'}"
    r = run("synth", tmp_path / "s2", "--distortion", "a,b")
    line = error(r)
    assert line.startswith("formcheck: error: Invalid value: --distortion: expected ")
    assert line.endswith(" comma-separated numbers, got 'a,b' (see 'formcheck synth --help')"), line


def test_distortion_message_says_what_it_takes(tmp_path):
    """The lens model takes 4, 5, 8, 12 or 14 coefficients: the message says so, not how many were given."""
    line = error(run("synth", tmp_path / "s2", "--distortion", "a,b"))
    assert "expected 4, 5, 8, 12 or 14 comma-separated numbers, got 'a,b'" in line, line
    line = error(run("synth", tmp_path / "s2", "--distortion", "0.1,0.2,0,0,0,0"))
    assert "expected 4, 5, 8, 12 or 14 comma-separated numbers, got 6" in line, line
    line = error(run("synth", tmp_path / "s2", "--placement", "1"))
    assert "--placement: expected 2 or 3 comma-separated numbers, got 1" in line, line


@pytest.mark.parametrize(
    "text, msg",
    [
        ("rvec: [0., 0.]", "rvec and tvec must be 3x1"),
        ("camera_matrix: hello", "camera_matrix must be an OpenCV matrix (!!opencv-matrix) or a list of numbers"),
        (
            "intrinsics_std: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: d\n   data: [1., 2.]",
            "intrinsics_std must hold 9 standard deviations >= 0 (fx, fy, cx, cy, then one per distortion coefficient)",
        ),
    ],
)
def test_hand_written_camera_files(scene_dir, tmp_path, text, msg):
    base = scene_dir["camera"].read_text()
    key = text.split(":")[0]
    lines, skip = [], False
    for line in base.splitlines():
        if line.startswith(key + ":"):
            skip = True
            continue
        if skip and line.startswith("   "):
            continue
        skip = False
        lines.append(line)
    cam = tmp_path / "c.yaml"
    cam.write_text("\n".join(lines) + "\n" + text + "\n")
    r = run("inspect", scene_dir["image"], "--design", scene_dir["design"], "--camera", cam)
    assert error(r) == f"formcheck: error: camera file: {msg}: {cam}"
