"""Calibration against ground truth, on rendered board images and on exact projections."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from formcheck.calibration import (BoardDetection, BoardSpec, board_texture, calibrate, coverage, detect_board,
                                   parse_size, undistortion_difference_px)
from formcheck.camera import Camera
from formcheck.errors import CalibrationError, MarkersError
from formcheck.synth.boards import board_poses, calibration_images, render_board

K_TRUE = np.array([[1100.0, 0, 645.3], [0, 1100.0, 478.1], [0, 0, 1]])
D_TRUE = np.array([-0.15, 0.08, 4e-4, -3e-4, -0.01])
SPEC = BoardSpec("charuco", (11, 8), 60.0, 45.0, "DICT_5X5_250")


@pytest.fixture(scope="module")
def truth():
    return Camera((1280, 960), K_TRUE, D_TRUE)


@pytest.fixture(scope="module")
def rendered(truth):
    """15 board images (1280x960) at varied tilts reaching the frame's edges, with truth poses."""
    return calibration_images(truth, SPEC, 15, seed=0, blur_px=0.7, noise=1.0)


@pytest.fixture(scope="module")
def detections(rendered):
    return [detect_board(im, SPEC, name=f"img{k:02d}.png") for k, (im, _, _) in enumerate(rendered)]


@pytest.fixture(scope="module")
def result(detections):
    return calibrate(detections, SPEC)


def test_board_corners_match_truth(truth, rendered, detections):
    errs = []
    for (im, r, t), d in zip(rendered, detections):
        assert d.ok, d.reason
        p = truth.with_pose(r, t).project(SPEC.corners_mm()[d.ids])
        errs.append(np.linalg.norm(d.points_px - p, axis=1))
    e = np.concatenate(errs)
    # measured: RMS 0.015 px, max 0.07 px
    assert np.sqrt(np.mean(e**2)) < 0.04
    assert e.max() < 0.2


def test_calibration_recovers_intrinsics(truth, result):
    c = result.camera
    K = c.camera_matrix
    # measured: fx, fy within 0.01 %, principal point within 0.06 px, undistortion within 0.05 px
    assert abs(K[0, 0] / K_TRUE[0, 0] - 1) < 1e-3
    assert abs(K[1, 1] / K_TRUE[1, 1] - 1) < 1e-3
    assert abs(K[0, 2] - K_TRUE[0, 2]) < 0.5
    assert abs(K[1, 2] - K_TRUE[1, 2]) < 0.5
    assert undistortion_difference_px(c, truth) < 0.1
    assert result.rms_px < 0.1
    assert not c.has_pose
    assert c.extra["rms_reprojection_px"] == pytest.approx(result.rms_px)


def test_calibration_reports(result):
    assert len(result.per_image) == 15 and result.rejected == ()
    std = result.camera.intrinsics_std
    assert std.shape == (9,) and np.all(std > 0) and np.all(np.isfinite(std))
    # the stated uncertainty is of the right size: the true errors are within 5 sigma
    K = result.camera.camera_matrix
    err = np.array([K[0, 0] - K_TRUE[0, 0], K[1, 1] - K_TRUE[1, 1], K[0, 2] - K_TRUE[0, 2], K[1, 2] - K_TRUE[1, 2]])
    assert np.all(np.abs(err) < 5 * std[:4])
    assert result.coverage["cells_fraction"] == 1.0
    assert all(result.coverage["edges"].values())
    assert result.warnings == ()
    worst = result.worst(3)
    assert worst[0].rms_px >= worst[1].rms_px >= worst[2].rms_px
    d = result.to_dict()
    assert d["worst_images"][0] == worst[0].name and len(d["per_image"]) == 15


def test_board_poses_reach_the_edges(truth):
    poses = board_poses(truth, SPEC, 9, seed=1)
    pts = np.concatenate([truth.with_pose(r, t).project(SPEC.corners_mm()) for r, t in poses])
    assert pts[:, 0].min() < 80 and pts[:, 0].max() > 1200 and pts[:, 1].min() < 80 and pts[:, 1].max() > 880


# --------------------------------------------------- exact projections (no rendering)
def _exact_detections(truth, poses, names=None, size=None):
    out = []
    obj = SPEC.corners_mm()
    W, H = truth.image_size
    for k, (r, t) in enumerate(poses):
        p = truth.with_pose(r, t).project(obj)
        inside = (p[:, 0] > 0) & (p[:, 0] < W - 1) & (p[:, 1] > 0) & (p[:, 1] < H - 1)
        ids = np.nonzero(inside)[0]
        out.append(BoardDetection(names[k] if names else f"v{k}", size or truth.image_size, ids, p[ids]))
    return out


def _central_poses(n=8):
    rng = np.random.default_rng(5)
    out = []
    for k in range(n):
        r = np.radians(rng.uniform(-25, 25, 3)) * [1, 1, 0.3]
        R, _ = cv2.Rodrigues(r)
        t = np.array([0.0, 0.0, 2200.0]) - R @ np.array([330.0, 240.0, 0.0]) + rng.uniform(-100, 100, 3) * [1, 1, 0]
        out.append((r, t))
    return out


def test_coverage_warns_about_unseen_edges(truth):
    dets = _exact_detections(truth, _central_poses())
    res = calibrate(dets, SPEC)
    assert not any(res.coverage["edges"].values())
    assert any("left, right, top, bottom edges" in w and "formwork lies there" in w for w in res.warnings)
    assert any("only 8 images" in w for w in res.warnings)


def test_outlier_image_is_rejected(truth):
    dets = _exact_detections(truth, _central_poses(10))
    rng = np.random.default_rng(1)
    dets = [BoardDetection(d.name, d.image_size, d.ids, d.points_px + rng.normal(0, 0.05, d.points_px.shape))
            for d in dets]
    bad = dets[3]
    dets[3] = BoardDetection(bad.name, bad.image_size, bad.ids, bad.points_px + rng.normal(0, 3.0, bad.points_px.shape))
    res = calibrate(dets, SPEC)
    assert [n for n, _ in res.rejected] == ["v3"]
    assert "outlier" in res.rejected[0][1]
    assert len(res.per_image) == 9


def test_bad_inputs(truth):
    dets = _exact_detections(truth, _central_poses(4))
    with pytest.raises(CalibrationError, match="images of different sizes: v0 is 1280x960, v2 is 640x480"):
        calibrate(dets[:2] + [BoardDetection("v2", (640, 480), dets[2].ids, dets[2].points_px)], SPEC)
    none = [BoardDetection(f"b{k}", (1280, 960), np.zeros(0, int), np.zeros((0, 2)), reason="no ChArUco board found")
            for k in range(3)]
    with pytest.raises(CalibrationError, match="no board found in any of the 3 images"):
        calibrate(none, SPEC)
    with pytest.raises(CalibrationError, match="only 2 usable board images"):
        calibrate(dets[:2] + none, SPEC)
    with pytest.raises(CalibrationError, match="no calibration images"):
        calibrate([], SPEC)


def test_detect_board_without_a_board():
    d = detect_board(np.full((480, 640), 128, np.uint8), SPEC, name="blank.png")
    assert not d.ok and d.reason == "no ChArUco board found"


def test_board_spec_validation():
    with pytest.raises(MarkersError, match="unknown ArUco dictionary"):
        BoardSpec("charuco", (11, 8), 60, 45, "DICT_NOPE")
    with pytest.raises(CalibrationError, match="marker-mm"):
        BoardSpec("charuco", (11, 8), 60, 70, "DICT_5X5_250")
    with pytest.raises(CalibrationError, match="fewer than the 264 markers"):
        BoardSpec("charuco", (24, 22), 60, 45, "DICT_4X4_250")
    with pytest.raises(CalibrationError, match="COLSxROWS"):
        parse_size("11by8")
    assert parse_size("11x8") == (11, 8)


def test_chessboard_detection(truth):
    spec = BoardSpec("chessboard", (9, 7), 50.0)
    R, _ = cv2.Rodrigues(np.radians([10.0, -8.0, 3.0]))
    t = np.array([0.0, 0.0, 1100.0]) - R @ np.array([225.0, 175.0, 0.0])
    im = render_board(truth, spec, cv2.Rodrigues(R)[0].ravel(), t, blur_px=0.8, noise=1.0,
                      rng=np.random.default_rng(0))
    d = detect_board(im, spec)
    assert d.ok and len(d.ids) == spec.n_corners == 48
    p = truth.with_pose(cv2.Rodrigues(R)[0].ravel(), t).project(spec.corners_mm())
    e = np.linalg.norm(d.points_px - p, axis=1)
    assert np.sqrt(np.mean(e**2)) < 0.05  # also checks id order: id 0 at the board's top-left


def test_board_texture_geometry():
    img, s = board_texture(SPEC, 4.0, margin_mm=30)
    assert s == 4.0 and img.shape == (8 * 240 + 240, 11 * 240 + 240)
    m = 120
    # top-left square is black, its right neighbour white (with a marker inside)
    assert img[m + 5, m + 5] == 0 and img[m + 5, m + 240 + 5] == 255
    spec = BoardSpec("chessboard", (4, 3), 10.0)
    img, s = board_texture(spec, 3.05)
    assert s == pytest.approx(3.0) and img.shape == (90, 120)
    with pytest.raises(CalibrationError, match="resolution too low"):
        board_texture(spec, 0.2)


def test_coverage_function():
    pts = np.array([[5, 5], [630, 470], [320, 240]], float)
    cov = coverage(pts, (640, 480), grid=(4, 3))
    assert cov["edges"] == {"left": True, "right": True, "top": True, "bottom": True}
    assert cov["corners"]["top_left"] and cov["corners"]["bottom_right"] and not cov["corners"]["top_right"]
    assert cov["cells_fraction"] == pytest.approx(3 / 12)


# --------------------------------------------------- linear light and 16-bit boards
def _corner_rms(camera, spec, rendered, detections):
    errs = []
    for (im, r, t), d in zip(rendered, detections):
        assert d.ok, d.reason
        p = camera.with_pose(r, t).project(spec.corners_mm()[d.ids])
        errs.append(np.linalg.norm(d.points_px - p, axis=1))
    return float(np.sqrt(np.mean(np.concatenate(errs) ** 2)))


def test_board_corners_are_refined_in_linear_light():
    """The rendered boards are sRGB-encoded. A saddle point hardly moves with the transfer curve
    where the squares are large, but it does where the blur reaches across small, foreshortened
    squares: a small board steeply tilted at the frame's edge."""
    cam = Camera((640, 480), [[560.0, 0, 322.0], [0, 560.0, 238.0], [0, 0, 1]], [-0.1, 0.03, 0, 0, 0])
    spec = BoardSpec("charuco", (8, 6), 30.0, 22.0, "DICT_4X4_50")
    steep = calibration_images(cam, spec, 10, seed=2, blur_px=0.8, noise=1.0)[2:4]
    right = _corner_rms(cam, spec, steep, [detect_board(im, spec) for im, _, _ in steep])
    wrong = _corner_rms(cam, spec, steep, [detect_board(im, spec, transfer="linear") for im, _, _ in steep])
    assert right < 0.06 and wrong > 3 * right  # measured: 0.045 px and 0.43 px


def test_16_bit_linear_board(truth):
    R, _ = cv2.Rodrigues(np.radians([12.0, -9.0, 4.0]))
    rvec = cv2.Rodrigues(R)[0].ravel()
    t = np.array([0.0, 0.0, 1500.0]) - R @ np.array([330.0, 240.0, 0.0])
    im = render_board(truth, SPEC, rvec, t, blur_px=0.8, noise=0.0, transfer="linear").astype(np.float32)
    im16 = np.clip(np.rint(im * 257 + np.random.default_rng(1).normal(0, 257, im.shape)), 0, 65535).astype(np.uint16)
    d = detect_board(im16, SPEC)  # 16-bit data: linear by default
    assert d.ok and len(d.ids) > 50
    p = truth.with_pose(rvec, t).project(SPEC.corners_mm()[d.ids])
    assert np.sqrt(np.mean(np.linalg.norm(d.points_px - p, axis=1) ** 2)) < 0.04


def test_calibration_stores_the_transfer(truth):
    from formcheck.transfer import Transfer

    res = calibrate(_exact_detections(truth, _central_poses()), SPEC, transfer="srgb")
    assert res.camera.transfer == Transfer("srgb") and res.to_dict()["transfer"] == {"kind": "srgb"}
    assert calibrate(_exact_detections(truth, _central_poses()), SPEC).camera.transfer is None


# --------------------------------------------------- degenerate sets of views
def _jitter(dets, sigma=0.05, seed=0):
    rng = np.random.default_rng(seed)
    return [BoardDetection(d.name, d.image_size, d.ids, d.points_px + rng.normal(0, sigma, d.points_px.shape))
            for d in dets]


def _tilted(tilts_deg, z=1300.0, shifts=None):
    out = []
    for k, tl in enumerate(tilts_deg):
        r = np.radians(np.asarray(tl, float))
        R, _ = cv2.Rodrigues(r)
        s = np.zeros(3) if shifts is None else np.asarray(shifts[k], float)
        out.append((r, np.array([0.0, 0.0, z]) - R @ np.array([330.0, 240.0, 0.0]) + s))
    return out


def test_copies_of_one_view_are_refused(truth):
    one = _central_poses(1)
    dets = _jitter(_exact_detections(truth, one * 6, names=[f"copy{k}" for k in range(6)]))
    with pytest.raises(CalibrationError, match="only 1 distinct board view among 6 usable images") as exc:
        calibrate(dets, SPEC)
    assert "add images with the board tilted" in str(exc.value) and "\n" not in str(exc.value)
    two = _central_poses(2)
    with pytest.raises(CalibrationError, match="only 2 distinct board views among 6"):
        calibrate(_jitter(_exact_detections(truth, two * 3)), SPEC)
    # --min-images raises the number of distinct views needed
    with pytest.raises(CalibrationError, match="need at least 9"):
        calibrate(_jitter(_exact_detections(truth, _central_poses(8))), SPEC, min_images=9)


def test_parallel_boards_are_refused(truth):
    poses = _tilted([(0, 0, 3 * k) for k in range(6)], shifts=[(x, y, 0) for x, y in
                                                             [(-150, -100, ), (150, -100), (0, 0), (-150, 100),
                                                              (150, 100), (0, 80)]])
    with pytest.raises(CalibrationError, match="nearly the same orientation in every image"):
        calibrate(_jitter(_exact_detections(truth, poses)), SPEC)


def test_boards_in_a_small_part_of_the_frame_are_refused(truth):
    poses = _tilted([(25, 0, 0), (0, 25, 0), (-25, 0, 0), (0, -25, 0), (15, 15, 0)], z=3600.0)
    with pytest.raises(CalibrationError, match=r"the board corners span only 1\d% x 1\d% of the frame"):
        calibrate(_jitter(_exact_detections(truth, poses)), SPEC)


def test_undetermined_focal_length_is_refused(truth):
    small = [(6, 0, 0), (0, 6, 0), (-6, 0, 0), (0, -6, 0)]
    # slight tilts with noisy corners: fx is not determined (sigma 3 % of its value)
    with pytest.raises(CalibrationError, match=r"fx is not determined by these views \(σ [\d.]+ px, [\d.]+% of its value"):
        calibrate(_jitter(_exact_detections(truth, _tilted(small)), sigma=0.5), SPEC)
    # the same views with good corners, or well tilted views with the same noise, are fine
    assert calibrate(_jitter(_exact_detections(truth, _tilted(small)), sigma=0.05), SPEC).camera is not None
    good = [(25, 0, 0), (0, 25, 0), (-25, 0, 0), (0, -25, 0)]
    res = calibrate(_jitter(_exact_detections(truth, _tilted(good)), sigma=0.5), SPEC)
    assert abs(res.camera.camera_matrix[0, 0] / K_TRUE[0, 0] - 1) < 0.02


def test_repeated_views_are_counted_once_and_warned_about(truth):
    poses = _central_poses(5)
    res = calibrate(_jitter(_exact_detections(truth, poses + poses[:2])), SPEC)
    assert any("2 of the 7 images repeat another image's board pose (only 5 distinct views)" in w for w in res.warnings)
    assert res.to_dict()["distinct_views"] == 5


def test_distinct_views():
    from formcheck.calibration import distinct_views

    r0, t0 = np.radians([20.0, 5.0, 0.0]), np.array([10.0, -20.0, 1000.0])
    dR, _ = cv2.Rodrigues(np.radians([0.0, 2.0, 0.0]))
    r_rot = cv2.Rodrigues(dR @ cv2.Rodrigues(r0)[0])[0].ravel()
    poses = [(r0, t0), (r0 + 1e-4, t0 + 0.5), (r_rot, t0), (r0, t0 + [10.0, 0, 0]), (r0, t0)]
    assert distinct_views(poses) == [0, 0, 2, 3, 0]
