import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formcheck import io as fio
from formcheck.camera import Camera
from formcheck.design import rectangle_design
from formcheck.errors import CameraError
from formcheck.synth import default_camera

D = rectangle_design(3000, 1500, 200)


def cams():
    return [default_camera(D, image_size=(1296, 972)),
            default_camera(D, image_size=(1296, 972), dist=(-0.12, 0.05, 0.001, -0.0005, 0.0), tilt_deg=(6.0, -4.0))]


@settings(max_examples=40, deadline=None)
@given(st.floats(-200, 3200), st.floats(-200, 1700), st.floats(-300, 0), st.integers(0, 1))
def test_project_backproject_round_trip(x, y, z, k):
    cam = cams()[k]
    px = cam.project([[x, y, z]])
    back = cam.pixel_to_table(px, z)[0]
    assert np.allclose(back, [x, y], atol=1e-6)


def test_camera_centre_above_table():
    for cam in cams():
        assert cam.centre_table_mm[2] < -4000


def test_yaml_round_trip(tmp_path):
    cam = cams()[1]
    cam2 = Camera(cam.image_size, cam.camera_matrix, cam.dist_coeffs, cam.rvec, cam.tvec_mm,
                  intrinsics_std=np.arange(9) * 0.1, pose_cov=np.eye(6) * 1e-4)
    p = fio.write_camera(tmp_path / "c.yaml", cam2)
    import cv2

    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)  # must load with plain cv2.FileStorage
    assert fs.getNode("camera_matrix").mat().shape == (3, 3)
    fs.release()
    back = fio.read_camera(p)
    assert back.image_size == cam.image_size
    assert np.allclose(back.camera_matrix, cam.camera_matrix)
    assert np.allclose(back.dist_coeffs, cam.dist_coeffs)
    assert np.allclose(back.rvec, cam.rvec) and np.allclose(back.tvec_mm, cam.tvec_mm)
    assert np.allclose(back.intrinsics_std, cam2.intrinsics_std)
    assert np.allclose(back.pose_cov, cam2.pose_cov)


@pytest.mark.parametrize("text, msg", [
    ("not: [yaml", "FileStorage"),
    ("%YAML:1.0\n---\nimage_width: 100\n", "image_height"),
    ("%YAML:1.0\n---\nimage_width: abc\nimage_height: 100\n", "whole number"),
    ("%YAML:1.0\n---\nimage_width: 100\nimage_height: 100\ncamera_matrix: !!opencv-matrix\n   rows: 2\n   cols: 2\n"
     "   dt: d\n   data: [1., 0., 0., 1.]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n"
     "   dt: d\n   data: [0., 0., 0., 0., 0.]\n", "3x3"),
])
def test_bad_camera_files(tmp_path, text, msg):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(CameraError, match=msg):
        fio.read_camera(p)


def test_missing_camera_file(tmp_path):
    with pytest.raises(CameraError, match="not found"):
        fio.read_camera(tmp_path / "nope.yaml")


def test_param_vector_round_trip():
    cam = cams()[1]
    assert np.allclose(cam.with_params(cam.params()).project([[100, 200, -200]]), cam.project([[100, 200, -200]]))
    assert len(cam.param_names()) == cam.n_params == len(cam.params())
