"""Reading an image once (:func:`formcheck.files.read_image_hashed`): its pixels decode in a worker
thread while the caller hashes the bytes and does pixel-free work; errors come out in their order."""

import hashlib

import cv2
import numpy as np
import pytest

from formcheck import files as fio
from formcheck.errors import ImageError


@pytest.fixture
def jpeg(tmp_path):
    rng = np.random.default_rng(3)
    img = cv2.GaussianBlur(rng.integers(0, 256, (240, 320), dtype=np.uint8), (0, 0), 2.0)
    path = tmp_path / "scene.jpg"
    path.write_bytes(cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes())
    return path


def test_the_work_meanwhile_runs_and_the_image_and_hash_are_those_of_the_file(jpeg):
    calls = []
    img, digest = fio.read_image_hashed(jpeg, meanwhile=lambda: calls.append("planned"))
    assert calls == ["planned"]
    assert img.shape == (240, 320) and img.dtype == np.uint8
    np.testing.assert_array_equal(img, fio.read_image(jpeg))
    assert digest == hashlib.sha256(jpeg.read_bytes()).hexdigest()


def test_a_damaged_image_is_told_before_what_the_work_meanwhile_raised(jpeg, tmp_path):
    raw = jpeg.read_bytes()
    bad = tmp_path / "cut.jpg"
    bad.write_bytes(raw[: len(raw) // 2])  # the entropy-coded data ends half way

    def fails():
        raise RuntimeError("planning failed")

    with pytest.raises(ImageError, match="cannot decode image"):
        fio.read_image_hashed(bad, meanwhile=fails)
    with pytest.raises(RuntimeError, match="planning failed"):  # a good image: the work's own error
        fio.read_image_hashed(jpeg, meanwhile=fails)
