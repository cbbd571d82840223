"""``formcheck calibrate`` and ``formcheck board`` in-process: exit codes, messages, files."""

from __future__ import annotations

import struct

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from formcheck.calibration import BoardSpec
from formcheck.camera import Camera
from formcheck.cli import cli
from formcheck.io import read_camera, write_camera
from formcheck.synth.boards import calibration_images

SPEC = BoardSpec("charuco", (8, 6), 30.0, 22.0, "DICT_4X4_50")
ARGS = ["--charuco", "8x6", "--square-mm", "30", "--marker-mm", "22", "--dictionary", "DICT_4X4_50"]


@pytest.fixture(scope="module")
def truth():
    return Camera((640, 480), [[560.0, 0, 322.0], [0, 560.0, 238.0], [0, 0, 1]], [-0.1, 0.03, 0, 0, 0])


@pytest.fixture(scope="module")
def image_dir(tmp_path_factory, truth):
    d = tmp_path_factory.mktemp("cal")
    for k, (im, _, _) in enumerate(calibration_images(truth, SPEC, 10, seed=2, blur_px=0.8, noise=1.0)):
        cv2.imwrite(str(d / f"img{k:02d}.png"), im)
    return d


def _run(args):
    return CliRunner().invoke(cli, args, catch_exceptions=False)


def _images(d):
    return sorted(str(p) for p in d.glob("img*.png"))


def test_calibrate_writes_camera_and_report(image_dir, tmp_path, truth):
    out = tmp_path / "camera.yaml"
    js = tmp_path / "cal.json"
    r = _run(["calibrate", *_images(image_dir), *ARGS, "--out", str(out), "--json", str(js)])
    assert r.exit_code == 0, r.output
    assert "RMS reprojection error" in r.output and "worst first" in r.output and "coverage" in r.output
    cam = read_camera(out)
    assert not cam.has_pose
    assert cam.intrinsics_std is not None and cam.intrinsics_std.shape == (9,)
    assert cam.camera_matrix[0, 0] == pytest.approx(560.0, rel=2e-3)
    assert "calibrated_at" in cam.extra and cam.extra["rms_reprojection_px"] < 0.2
    import json

    rep = json.loads(js.read_text())
    assert rep["images_used"] == 10 and len(rep["worst_images"]) == 3
    # the output exists now: without --force it is refused
    r = _run(["calibrate", *_images(image_dir), *ARGS, "--out", str(out)])
    assert r.exit_code == 2 and "output file exists" in r.output and "--force" in r.output


def test_calibrate_keeps_pose(image_dir, tmp_path, truth):
    old = tmp_path / "old.yaml"
    write_camera(old, truth.with_pose([0.1, 0.2, 0.3], [10, 20, 3000], np.eye(6) * 1e-4))
    out = tmp_path / "new.yaml"
    r = _run(["calibrate", *_images(image_dir), *ARGS, "--keep-pose-from", str(old), "--out", str(out)])
    assert r.exit_code == 0, r.output
    cam = read_camera(out)
    np.testing.assert_allclose(cam.rvec, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(cam.tvec_mm, [10, 20, 3000])
    assert cam.pose_cov is not None
    # an input is never overwritten, even with --force
    r = _run(["calibrate", *_images(image_dir), *ARGS, "--keep-pose-from", str(old), "--out", str(old), "--force"])
    assert r.exit_code == 2 and "refusing to overwrite an input file" in r.output


def test_no_board_found(tmp_path):
    for k in range(3):
        cv2.imwrite(str(tmp_path / f"blank{k}.png"), np.full((480, 640), 128, np.uint8))
    r = _run(["calibrate", *sorted(str(p) for p in tmp_path.glob("blank*.png")), *ARGS, "--out",
              str(tmp_path / "c.yaml")])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.startswith("formcheck: error:")]
    assert len(lines) == 1 and "no board found in any of the 3 images" in lines[0]
    assert not (tmp_path / "c.yaml").exists()


def test_images_of_different_sizes(image_dir, tmp_path):
    small = tmp_path / "small.png"
    im = cv2.imread(_images(image_dir)[0], cv2.IMREAD_GRAYSCALE)
    cv2.imwrite(str(small), cv2.resize(im, (320, 240)))
    r = _run(["calibrate", *_images(image_dir)[:4], str(small), *ARGS, "--out", str(tmp_path / "c.yaml")])
    assert r.exit_code == 2 and "images of different sizes" in r.output and "320x240" in r.output


def test_unknown_dictionary_and_usage(tmp_path, image_dir):
    imgs = _images(image_dir)[:3]
    r = _run(["calibrate", *imgs, "--charuco", "8x6", "--square-mm", "30", "--marker-mm", "22",
              "--dictionary", "DICT_9X9_1", "--out", str(tmp_path / "c.yaml")])
    assert r.exit_code == 2 and "unknown ArUco dictionary 'DICT_9X9_1'" in r.output
    r = _run(["calibrate", *imgs, "--square-mm", "30", "--out", str(tmp_path / "c.yaml")])
    assert r.exit_code == 2 and "exactly one of --charuco" in r.output
    r = _run(["calibrate", *imgs, "--charuco", "8x6", "--square-mm", "30", "--out", str(tmp_path / "c.yaml")])
    assert r.exit_code == 2 and "--marker-mm is required" in r.output
    r = _run(["calibrate", *imgs, "--charuco", "8by6", "--square-mm", "30", "--marker-mm", "22",
              "--out", str(tmp_path / "c.yaml")])
    assert r.exit_code == 2 and "COLSxROWS" in r.output


def test_unreadable_image_is_rejected(image_dir, tmp_path):
    bad = tmp_path / "broken.png"
    bad.write_bytes(b"not an image")
    r = _run(["calibrate", *_images(image_dir), str(bad), *ARGS, "--out", str(tmp_path / "c.yaml")])
    assert r.exit_code == 0, r.output
    assert "broken.png: cannot read" in r.output


def _png_phys(data: bytes):
    i = data.find(b"pHYs")
    return struct.unpack(">IIB", data[i + 4:i + 13]) if i > 0 else None


def test_board_image(tmp_path):
    out = tmp_path / "board.png"
    r = _run(["board", "--charuco", "11x8", "--square-mm", "60", "--marker-mm", "45", "--px-per-mm", "4",
              "--margin-mm", "10", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "660 x 480 mm" in r.output and "2720 x 2000 px" in r.output and "4.0000 px/mm" in r.output
    im = cv2.imread(str(out), cv2.IMREAD_GRAYSCALE)
    assert im.shape == (2000, 2720)
    assert _png_phys(out.read_bytes()) == (4000, 4000, 1)
    # the printed board is detected as the board it says it is
    from formcheck.calibration import detect_board

    spec = BoardSpec("charuco", (11, 8), 60, 45, "DICT_5X5_250")
    d = detect_board(cv2.resize(im, (1360, 1000), interpolation=cv2.INTER_AREA), spec)
    assert d.ok and len(d.ids) == spec.n_corners
    r = _run(["board", "--chessboard", "9x6", "--square-mm", "25", "--dpi", "300", "--out", str(out)])
    assert r.exit_code == 2 and "output file exists" in r.output
    r = _run(["board", "--chessboard", "9x6", "--square-mm", "25", "--dpi", "300", "--out", str(out), "--force"])
    assert r.exit_code == 0 and "adjusted" in r.output


def test_board_needs_a_resolution(tmp_path):
    r = _run(["board", "--chessboard", "9x6", "--square-mm", "25", "--out", str(tmp_path / "b.png")])
    assert r.exit_code == 2 and "exactly one of --dpi or --px-per-mm" in r.output


def test_calibrate_chessboard(tmp_path, truth):
    spec = BoardSpec("chessboard", (8, 6), 25.0)
    for k, (im, _, _) in enumerate(calibration_images(truth, spec, 8, seed=4, fill=0.45)):
        cv2.imwrite(str(tmp_path / f"c{k}.png"), im)
    out = tmp_path / "cam.yaml"
    r = _run(["calibrate", *sorted(str(p) for p in tmp_path.glob("c*.png")), "--chessboard", "8x6",
              "--square-mm", "25", "--dist-coeffs", "4", "--out", str(out)])
    assert r.exit_code == 0, r.output
    # boards cut by the frame are rejected with the reason, and the edges are reported unseen
    assert "whole board must be in view" in r.output and "warning: no board corners within" in r.output
    cam = read_camera(out)
    assert len(cam.dist_coeffs) == 4 and cam.intrinsics_std.shape == (8,)
    assert cam.camera_matrix[0, 0] == pytest.approx(560.0, rel=2e-3)
