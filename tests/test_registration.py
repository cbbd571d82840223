"""Registration against ground truth: markers drawn on the table through a distorted camera."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formcheck.camera import Camera
from formcheck.design import rectangle_design
from formcheck.errors import ImageError
from formcheck.markers import Markers, markers_around
from formcheck.registration import (PoseResult, centre_std_mm, detect_markers, pose_change, pose_covariance,
                                    pose_from_points, refine_pose)
from formcheck.synth.boards import draw_markers
from formcheck.synth.scene import default_camera

SIZE = (1296, 972)


@pytest.fixture(scope="module")
def truth_camera():
    design = rectangle_design(3000, 1500, 200)
    return default_camera(design, image_size=SIZE, height_mm=4500, dist=(-0.08, 0.02, 3e-4, -2e-4, 0.0),
                          tilt_deg=(2.0, -3.0))


@pytest.fixture(scope="module")
def markers():
    return markers_around((-250, -250, 3250, 1750), 180, per_side=1)


def _render(camera, markers, seed=0, noise=1.5):
    img = np.full((camera.image_size[1], camera.image_size[0]), 120, np.float32)
    draw_markers(img, camera, markers, blur_px=0.8)
    img += np.random.default_rng(seed).normal(0, noise, img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def image(truth_camera, markers):
    return _render(truth_camera, markers)


def _grid(camera, n=(16, 12)):
    W, H = camera.image_size
    gx, gy = np.meshgrid(np.linspace(0, W - 1, n[0]), np.linspace(0, H - 1, n[1]))
    return np.column_stack([gx.ravel(), gy.ravel()])


def _table_error_mm(a: Camera, b: Camera, z_mm=0.0) -> float:
    px = _grid(a)
    return float(np.max(np.linalg.norm(a.pixel_to_table(px, z_mm) - b.pixel_to_table(px, z_mm), axis=1)))


def test_marker_corners_are_unbiased(truth_camera, markers, image):
    seen = detect_markers(image, markers.dictionary, camera=truth_camera)
    assert set(seen) == set(markers.ids)
    err = np.concatenate([np.linalg.norm(seen[i] - truth_camera.project(markers.corners_of(i)), axis=1)
                          for i in markers.ids])
    # measured: RMS 0.026 px, max 0.04 px (OpenCV's cornerSubPix alone: 0.33 px)
    assert np.sqrt(np.mean(err**2)) < 0.06
    assert err.max() < 0.12


def test_registration_recovers_pose(truth_camera, markers, image):
    unposed = Camera(truth_camera.image_size, truth_camera.camera_matrix, truth_camera.dist_coeffs)
    res = refine_pose(image, unposed, markers)
    assert res.ok and res.reason is None
    assert res.markers_found == markers.ids and res.markers_missing == ()
    assert res.moved_mm is None and res.moved_deg is None
    assert res.rms_px < 0.1 and res.n_points == 4 * len(markers)
    d_mm, d_deg = pose_change(truth_camera, res.camera)
    # measured: rotation 0.003 deg, table positions 0.05 mm, camera centre 0.26 mm
    assert d_deg < 0.01
    assert _table_error_mm(truth_camera, res.camera, 0.0) < 0.5
    assert _table_error_mm(truth_camera, res.camera, -200.0) < 0.5
    assert d_mm < 2.0
    # the pose covariance is a proper covariance and covers the actual centre error
    C = res.camera.pose_cov
    assert np.allclose(C, C.T) and np.all(np.linalg.eigvalsh(C) > 0)
    s = centre_std_mm(res.camera)
    assert np.linalg.norm(res.camera.centre_table_mm - truth_camera.centre_table_mm) < 4 * np.linalg.norm(s)


def test_refine_pose_corrects_a_50_mm_move(truth_camera, markers, image):
    # the camera file says the camera is 50 mm from where it really is (moved between shots)
    C_true = truth_camera.centre_table_mm
    C_file = C_true + np.array([50.0, 0.0, 0.0])
    stale = truth_camera.with_pose(truth_camera.rvec, -truth_camera.R_cam_table @ C_file)
    assert _table_error_mm(truth_camera, stale) > 40  # the stale pose maps the table 50 mm off
    res = refine_pose(image, stale, markers)
    assert res.ok
    assert res.moved_mm == pytest.approx(50.0, abs=0.5)
    assert res.moved_deg < 0.01
    assert _table_error_mm(truth_camera, res.camera) < 0.5
    # intrinsics untouched
    np.testing.assert_array_equal(res.camera.camera_matrix, stale.camera_matrix)


def test_too_few_markers_is_a_reason_not_an_error(truth_camera, markers):
    one = Markers(markers.dictionary, markers.ids[:1], markers.corners_mm[:1])
    img = _render(truth_camera, one, seed=3)
    res = refine_pose(img, truth_camera, markers)
    assert isinstance(res, PoseResult) and not res.ok and res.camera is None
    assert "1 of the 8 markers found" in res.reason and "ambiguous" in res.reason
    assert res.markers_found == markers.ids[:1] and len(res.markers_missing) == 7
    blank = np.full(img.shape, 120, np.uint8)
    res0 = refine_pose(blank, truth_camera, markers)
    assert not res0.ok and res0.markers_found == ()
    # with min_markers=1 a single marker is still refused: fewer than 2 are never used
    assert not refine_pose(img, truth_camera, markers, min_markers=1).ok


def test_missing_and_moved_markers(truth_camera, markers, image):
    # the file lists an extra marker that is not on the table, and one marker was knocked 30 mm
    extra = np.array([[[5000, 0, 0], [5100, 0, 0], [5100, 100, 0], [5000, 100, 0]]], float)
    corners = markers.corners_mm.copy()
    corners[2] += [30.0, 0.0, 0.0]
    mk = Markers(markers.dictionary, markers.ids + (40,), np.concatenate([corners, extra]))
    res = refine_pose(image, truth_camera, mk)
    assert res.ok
    assert res.markers_missing == (40,)
    assert res.markers_rejected == (markers.ids[2],)
    assert markers.ids[2] not in res.markers_found
    assert _table_error_mm(truth_camera, res.camera) < 0.5


def test_image_size_mismatch_raises(truth_camera, markers, image):
    with pytest.raises(ImageError, match="1296x972"):
        refine_pose(image[:, :-2], truth_camera, markers)


def test_intrinsics_uncertainty_widens_pose_cov(truth_camera, markers, image):
    seen = detect_markers(image, markers.dictionary, camera=truth_camera)
    obj = np.concatenate([markers.corners_of(i) for i in markers.ids])
    img = np.concatenate([seen[i] for i in markers.ids])
    c0 = pose_covariance(truth_camera, truth_camera.rvec, truth_camera.tvec_mm, obj, img)
    from dataclasses import replace

    cam_std = replace(truth_camera, intrinsics_std=np.array([2.0, 2.0, 1.0, 1.0, 1e-3, 1e-3, 1e-4, 1e-4, 1e-3]))
    c1 = pose_covariance(cam_std, truth_camera.rvec, truth_camera.tvec_mm, obj, img)
    assert np.all(np.diag(c1) > np.diag(c0))
    assert np.all(np.linalg.eigvalsh(c1 - c0) > -1e-12)


# ------------------------------------------------------------- points
def _camera(tilt, offset, height):
    design = rectangle_design(3000, 1500, 200)
    return default_camera(design, image_size=SIZE, height_mm=height, dist=(-0.05, 0.01, 0, 0, 0), tilt_deg=tilt,
                          offset_mm=offset)


@settings(max_examples=25, deadline=None)
@given(tx=st.floats(-15, 15), ty=st.floats(-15, 15), ox=st.floats(-500, 500), oy=st.floats(-500, 500),
       height=st.floats(2500, 7000), planar=st.booleans(), seed=st.integers(0, 2**31 - 1))
def test_pose_from_points_round_trip(tx, ty, ox, oy, height, planar, seed):
    truth = _camera((tx, ty), (ox, oy), height)
    rng = np.random.default_rng(seed)
    # points spread over the image, on the table or up to 300 mm above it
    px0 = rng.uniform([50, 50], [SIZE[0] - 50, SIZE[1] - 50], size=(8, 2))
    z = np.zeros(8) if planar else -rng.uniform(0, 300, 8)
    xyz = np.column_stack([np.array([truth.pixel_to_table(p[None], zz)[0] for p, zz in zip(px0, z)]), z])
    px = truth.project(xyz)
    unposed = Camera(truth.image_size, truth.camera_matrix, truth.dist_coeffs)
    res = pose_from_points(unposed, px, xyz)
    assert res.ok, res.reason
    d_mm, d_deg = pose_change(truth, res.camera)
    assert d_mm < 1e-3 * height / 1000 + 1e-3
    assert d_deg < 1e-5
    assert res.rms_px < 1e-4


def test_pose_from_points_reasons(truth_camera):
    xyz = np.array([[0, 0, 0], [1000, 0, 0], [2000, 0, 0], [3000, 0, 0], [1500, 0, 0]], float)
    px = truth_camera.project(xyz)
    res = pose_from_points(truth_camera, px, xyz)
    assert not res.ok and "one line" in res.reason
    res = pose_from_points(truth_camera, px[:3], xyz[:3])
    assert not res.ok and "only 3 reference points" in res.reason
    # points that do not belong together
    xyz = np.array([[0, 0, 0], [1000, 0, 0], [1000, 1000, 0], [0, 1000, 0], [500, 500, 0]], float)
    px = truth_camera.project(xyz)
    px[4] += [40, -30]
    res = pose_from_points(truth_camera, px, xyz)
    assert not res.ok and "do not fit" in res.reason and res.rms_px > 3


def test_pose_from_points_reports_motion(truth_camera):
    rng = np.random.default_rng(7)
    xyz = np.column_stack([rng.uniform(0, 3000, 10), rng.uniform(0, 1500, 10), np.zeros(10)])
    px = truth_camera.project(xyz) + rng.normal(0, 0.05, (10, 2))
    R = truth_camera.R_cam_table
    dR, _ = cv2.Rodrigues(np.radians([0.0, 0.0, 0.2]))
    stale = truth_camera.with_pose(cv2.Rodrigues(dR @ R)[0].ravel(), truth_camera.tvec_mm)
    res = pose_from_points(stale, px, xyz)
    assert res.ok and res.moved_deg == pytest.approx(0.2, abs=0.01)


# ------------------------------------------------------------- linear light
from dataclasses import replace  # noqa: E402

from formcheck.transfer import Transfer, transfer_from_value  # noqa: E402


def _corner_errors(image, camera, markers, truth):
    seen = detect_markers(image, markers.dictionary, camera=camera)
    assert set(seen) == set(markers.ids)
    return np.concatenate([np.linalg.norm(seen[i] - truth.project(markers.corners_of(i)), axis=1)
                           for i in markers.ids])


def _rms(e):
    return float(np.sqrt(np.mean(e**2)))


def test_marker_corners_are_refined_in_linear_light(truth_camera, markers, image):
    """The fixture image is sRGB-encoded (the renderer blurs light, then encodes): refined with the
    camera's transfer (default sRGB for 8 bits) the corners are unbiased; on the encoded values
    (a camera file that wrongly says linear) every marker shrinks by about 0.7 px."""
    e = _corner_errors(image, truth_camera, markers, truth_camera)
    assert _rms(e) < 0.04 and e.max() < 0.1  # measured: RMS 0.027 px, max 0.06 px
    wrong = replace(truth_camera, transfer=Transfer("linear"))
    assert _rms(_corner_errors(image, wrong, markers, truth_camera)) > 0.3  # measured: 0.72 px


@pytest.mark.parametrize("kind", ["linear", 2.2])
def test_marker_corners_with_other_transfer_curves(truth_camera, markers, kind):
    tf = transfer_from_value(kind)
    img = np.full((truth_camera.image_size[1], truth_camera.image_size[0]), 120, np.float32)
    draw_markers(img, truth_camera, markers, blur_px=0.8, transfer=tf)
    img += np.random.default_rng(4).normal(0, 1.5, img.shape).astype(np.float32)
    img = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    cam = replace(truth_camera, transfer=tf)
    assert _rms(_corner_errors(img, cam, markers, truth_camera)) < 0.04


def test_16_bit_linear_image(truth_camera, markers):
    """A 16-bit image is linear by default: detected on 8 bits, refined on the 16-bit values."""
    W, H = truth_camera.image_size
    lin = np.full((H, W), 120.0, np.float32)
    draw_markers(lin, truth_camera, markers, blur_px=0.8, transfer="linear")
    img = lin * 257.0 + np.random.default_rng(5).normal(0, 1.5 * 257, lin.shape).astype(np.float32)
    img16 = np.clip(np.rint(img), 0, 65535).astype(np.uint16)
    assert truth_camera.transfer is None
    e = _corner_errors(img16, truth_camera, markers, truth_camera)
    assert _rms(e) < 0.04
    unposed = Camera(truth_camera.image_size, truth_camera.camera_matrix, truth_camera.dist_coeffs)
    res = refine_pose(img16, unposed, markers)
    assert res.ok and pose_change(truth_camera, res.camera)[1] < 0.01
    assert _table_error_mm(truth_camera, res.camera) < 0.5


def test_registration_keeps_the_transfer(truth_camera, markers, image):
    t = Transfer("srgb")
    cam = replace(truth_camera, transfer=t)
    res = refine_pose(image, cam, markers)
    assert res.ok and res.camera.transfer is t
    rng = np.random.default_rng(2)
    xyz = np.column_stack([rng.uniform(0, 3000, 8), rng.uniform(0, 1500, 8), np.zeros(8)])
    res = pose_from_points(cam, truth_camera.project(xyz), xyz)
    assert res.ok and res.camera.transfer is t
