"""The row-by-row JPEG decoder (:mod:`formcheck.imaging._jpegrows`): the grey values of simplejpeg's
strict decoding byte for byte, the rows published as they decode, libjpeg's warnings as errors."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import simplejpeg

if Path("/usr/include/jpeglib.h").is_file():  # built wherever the header is (setup.py): a missing build is a failure
    from formcheck.imaging._jpegrows import RowDecoder
else:  # pragma: no cover
    RowDecoder = pytest.importorskip("formcheck.imaging._jpegrows").RowDecoder


def _image(h, w, colour, seed=0):
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, (h, w, 3) if colour else (h, w), dtype=np.uint8)
    return cv2.GaussianBlur(img, (0, 0), 1.5)


def _jpeg(img, *params) -> bytes:
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 90, *params])
    assert ok
    return buf.tobytes()


def _decode(data: bytes, h: int, w: int) -> RowDecoder:
    dec = RowDecoder(data, w, h)
    assert dec.rows_done == 0
    return dec


KINDS = {
    "grey": (False, ()),
    "colour 4:2:0": (True, ()),
    "colour 4:4:4": (True, (cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444)),
    "progressive": (True, (cv2.IMWRITE_JPEG_PROGRESSIVE, 1)),
    "restart markers": (True, (cv2.IMWRITE_JPEG_RST_INTERVAL, 3)),
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("size", [(1, 1), (13, 7), (17, 333), (240, 320)])
def test_the_grey_values_are_simplejpegs(kind, size):
    colour, params = KINDS[kind]
    h, w = size
    data = _jpeg(_image(h, w, colour, seed=h * w), *params)
    dec = _decode(data, h, w)
    assert dec.run() and dec.error is None
    assert dec.rows_done == h
    ref = simplejpeg.decode_jpeg(data, colorspace="GRAY", strict=True)[:, :, 0]
    assert dec.out.shape == (h, w) and dec.out.dtype == np.uint8
    np.testing.assert_array_equal(dec.out, ref)


@pytest.mark.parametrize(
    "damage, message",
    [
        ("truncated", "Premature end of JPEG file"),
        ("marker in the data", "Corrupt JPEG data: premature end of data segment"),
        ("not a JPEG", "Not a JPEG file: starts with 0x89 0x50"),
    ],
)
def test_damage_is_an_error_with_libjpegs_message(damage, message):
    h, w = 240, 320
    raw = _jpeg(_image(h, w, True))
    if damage == "truncated":
        bad = raw[: len(raw) // 2]
    elif damage == "marker in the data":
        m = bytearray(raw)
        m[len(raw) // 2 : len(raw) // 2 + 2] = b"\xff\xd3"
        bad = bytes(m)
    else:
        bad = cv2.imencode(".png", _image(h, w, False))[1].tobytes()
    dec = _decode(bad, h, w)
    assert not dec.run()
    assert dec.error == message
    if damage != "not a JPEG":  # (which formcheck's header check refuses first)
        with pytest.raises(ValueError) as exc:  # simplejpeg, strict, says the same
            simplejpeg.decode_jpeg(bad, colorspace="GRAY", strict=True)
        assert message in str(exc.value)
        assert 0 < dec.rows_done < h  # the rows before the damage were published, not all of them


def test_a_size_other_than_the_headers_is_refused_and_a_decoder_runs_once():
    data = _jpeg(_image(24, 40, False))
    dec = RowDecoder(data, 40, 23)
    assert not dec.run() and dec.error == "the pixels are not of the header's size (40x23)" and dec.rows_done == 0
    dec = RowDecoder(data, 40, 24)
    assert dec.run()
    with pytest.raises(RuntimeError, match="already run"):
        dec.run()
    with pytest.raises(ValueError, match="must be positive"):
        RowDecoder(data, 0, 24)
