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


def test_a_grey_jpeg_is_readable_row_by_row_while_it_decodes(jpeg):
    r = fio.ImageReading(jpeg)
    assert r.rows is not None and r.rows.shape == (240, 320)  # the image being filled
    r.ready(100)
    top = r.rows[:100].copy()
    img = r.finish()
    assert img is r.rows  # filled in place: nothing copied
    np.testing.assert_array_equal(top, img[:100])
    np.testing.assert_array_equal(img, fio.read_image(jpeg))
    assert r.sha256 == hashlib.sha256(jpeg.read_bytes()).hexdigest()
    r.ready(10_000)  # past the last row: all of them, at once


def test_rows_past_the_damage_raise_and_finishing_raises_even_when_they_were_never_asked_for(jpeg, tmp_path):
    raw = jpeg.read_bytes()
    bad = tmp_path / "cut.jpg"
    bad.write_bytes(raw[: len(raw) // 2])
    r = fio.ImageReading(bad)
    with pytest.raises(ImageError, match=r"cannot decode image: corrupt or unsupported JPEG \(libjpeg: Premature end"):
        r.ready(240)
    r = fio.ImageReading(bad)
    r.ready(8)  # the first rows are there
    with pytest.raises(ImageError, match="Premature end of JPEG file"):
        r.finish()


def test_other_images_are_read_whole_before_any_row_is_given(jpeg, tmp_path):
    png = tmp_path / "scene.png"
    cv2.imwrite(str(png), fio.read_image(jpeg))
    for path, grey in ((png, True), (jpeg, False)):
        r = fio.ImageReading(path, grayscale=grey)
        assert r.rows is None
        r.ready(10)  # waits for the whole image
        assert r.finish().shape[:2] == (240, 320)
