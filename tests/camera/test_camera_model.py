"""The camera model (:mod:`formcheck.camera.model`): pose, parameter vector, copies, and the
physical ranges a real camera over the table keeps."""

from dataclasses import replace

import numpy as np
import pytest

from formcheck import files as fio
from formcheck.camera import Camera, physical_problem
from formcheck.design import rectangle_design
from formcheck.errors import CameraError
from formcheck.imaging.transfer import Transfer
from formcheck.synth import default_camera

D = rectangle_design(3000, 1500, 200)


def cams():
    return [
        default_camera(D, image_size=(1296, 972)),
        default_camera(D, image_size=(1296, 972), dist=(-0.12, 0.05, 0.001, -0.0005, 0.0), tilt_deg=(6.0, -4.0)),
    ]


def test_camera_centre_above_table():
    for cam in cams():
        assert cam.centre_table_mm[2] < -4000


def test_camera_centre_is_minus_R_transpose_t():
    cam = cams()[1]
    R = cam.R_cam_table
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(cam.centre_table_mm, -R.T @ cam.tvec_mm, atol=1e-9)
    # the centre maps to the camera frame's origin
    np.testing.assert_allclose(cam.T_cam_table @ np.r_[cam.centre_table_mm, 1.0], [0, 0, 0, 1], atol=1e-6)


def test_param_vector_round_trip():
    cam = cams()[1]
    assert np.allclose(cam.with_params(cam.params()).project([[100, 200, -200]]), cam.project([[100, 200, -200]]))
    assert len(cam.param_names()) == cam.n_params == len(cam.params())


def test_camera_copies_keep_the_transfer():
    t = Transfer("gamma", gamma=1.9)
    cam = replace(cams()[1], transfer=t)
    assert cam.with_pose([0.01, 0.02, 0.3], [1, 2, 4000]).transfer is t
    assert cam.undistorted().transfer is t
    assert cam.with_params(cam.params()).transfer is t


# ------------------------------------------------------------------ physical ranges
def _posed(**kw):
    c = cams()[1]
    args = dict(
        image_size=c.image_size,
        camera_matrix=c.camera_matrix,
        dist_coeffs=c.dist_coeffs,
        rvec=c.rvec,
        tvec_mm=c.tvec_mm,
    )
    args.update(kw)
    return Camera(**args)


def _K(fx=1400.0, fy=None, cx=647.5, cy=485.5, s=0.0):
    return [[fx, s, cx], [0, fx if fy is None else fy, cy], [0, 0, 1]]


BAD_CAMERAS = [
    (dict(camera_matrix=_K(fx=50.0)), "focal length fx = 50 px is outside 0.1 to 100 times"),
    (dict(camera_matrix=_K(fx=2e6)), "focal length fx = 2e+06 px"),
    (dict(camera_matrix=_K(fy=3500.0)), "differ by more than a factor 2"),
    (dict(camera_matrix=_K(s=500.0)), "skew"),
    (dict(camera_matrix=_K(cx=2000.0)), "principal point (2000, 485.5) px lies outside the 1296x972 image"),
    (dict(camera_matrix=_K(cy=-200.0)), "principal point"),
    (dict(rvec=[np.pi, 0, 0], tvec_mm=[0, 0, -4500.0]), "looks away from the table"),
    (dict(rvec=[np.pi, 0, 0], tvec_mm=[0, 0, 4500.0]), "below the table surface"),
    (dict(rvec=[0, 0, 0], tvec_mm=[0, 0, -4500.0]), "below the table surface"),
    (dict(tvec_mm=[0, 0, 1e300]), "|tvec| = 1e+300 mm is more than 100 m"),
    (dict(tvec_mm=[0, 0, 2e5]), "more than 100 m"),
    (dict(rvec=[7.0, 0, 0]), "more than 2π"),
]


def _literal(words):
    return words.replace("(", r"\(").replace(")", r"\)").replace("|", r"\|").replace("+", r"\+")


@pytest.mark.parametrize("kw, words", BAD_CAMERAS)
def test_impossible_camera_file_is_refused(tmp_path, kw, words):
    p = fio.write_camera(tmp_path / "c.yaml", _posed(**kw))
    with pytest.raises(CameraError, match=_literal(words)) as exc:
        fio.read_camera(p)
    assert "\n" not in str(exc.value) and str(exc.value).startswith("camera file:")


def test_physical_ranges_accept_real_cameras():
    for c in cams():
        assert physical_problem(c) is None
        assert physical_problem(Camera(c.image_size, c.camera_matrix, c.dist_coeffs)) is None
    # steep but still looking down at the table, principal point a little outside the image
    assert physical_problem(_posed(rvec=[np.radians(80), 0, 0], tvec_mm=[0, 0, 3000.0])) is None
    assert physical_problem(_posed(camera_matrix=_K(cx=-100.0))) is None


@pytest.mark.parametrize("kw, words", BAD_CAMERAS[6:10])
def test_check_fit_refuses_an_impossible_pose(kw, words):
    import formcheck
    from formcheck.pipeline import check_fit

    cam = _posed(**kw)
    gray = np.full((972, 1296), 120, np.uint8)
    with pytest.raises(CameraError, match=_literal(words)):
        check_fit(gray, cam, D)
    with pytest.raises(CameraError, match="camera: "):
        formcheck.inspect(gray, D, cam)


def test_inspect_cli_exits_2_for_a_pose_looking_away(tmp_path):
    import json

    import cv2
    from click.testing import CliRunner

    from formcheck.cli import cli

    cam = cams()[0]
    im = tmp_path / "im.png"
    cv2.imwrite(str(im), np.full((972, 1296), 120, np.uint8))
    (tmp_path / "d.json").write_text(json.dumps(D.to_dict()))
    fio.write_camera(tmp_path / "c.yaml", _posed(rvec=[np.pi, 0, 0], tvec_mm=[0, 0, -4500.0]))
    r = CliRunner().invoke(
        cli,
        ["inspect", str(im), "--design", str(tmp_path / "d.json"), "--camera", str(tmp_path / "c.yaml")],
        catch_exceptions=False,
    )
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.startswith("formcheck: error:")]
    assert (
        lines
        == r.output.splitlines()
        == [
            "formcheck: error: camera file: the pose looks away from the table (optical axis 180° from straight down: "
            "the table is behind the camera); a camera looking straight down has rvec near [0, 0, θ], not [π, 0, 0]: "
            f"{tmp_path / 'c.yaml'}"
        ]
    )
    assert cam.has_pose


def test_the_ground_sampling_of_a_pose_kilometres_away_is_infinite_without_a_warning():
    import warnings

    cam = _posed(tvec_mm=[0, 0, 1e300])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a division by zero would raise here
        assert cam.gsd_mm([0.0, 0.0, 0.0]) == float("inf")
    assert np.isfinite(_posed().gsd_mm([0.0, 0.0, 0.0]))
