"""Image files read strictly: the header first, then the pixels, and nothing that is corrupt.

A measurement is only as good as the pixels it was made on, so an image is refused when its
decoder reports damage, not only when it gives up:

- PNG: every chunk's CRC is checked and the file must end with ``IEND``, with nothing after it;
- JPEG: decoded with libjpeg-turbo in strict mode, so that libjpeg's warnings ("Corrupt JPEG
  data: ...", "Premature end of JPEG file") are errors; OpenCV only prints them and returns an
  image made partly of guesses. Colour: :mod:`simplejpeg`. Grey: row by row where the compiled
  decoder was built (:func:`row_decoder`, :mod:`formcheck.imaging._jpegrows`, the same values),
  so that the rows decoded so far can be measured while the rest decodes; else :mod:`simplejpeg`;
- TIFF, BMP: decoded by OpenCV after their header was read.

The image size is read from the header (:func:`parse_header`) before any pixel is decoded, so a
file too large, or of the wrong size for the camera, costs nothing. EXIF orientation is never
applied: a calibration is of the sensor's pixels; the tag is reported (``exif_orientation``).
Pure functions on bytes: :mod:`formcheck.files` reads the files.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

__all__ = ["ImageHeader", "parse_header", "decode", "row_decoder", "jpeg_damage", "FORMATS"]

#: Formats formcheck reads, for messages.
FORMATS = "PNG, JPEG, TIFF or BMP"


@dataclass(frozen=True)
class ImageHeader:
    """What an image file declares before its pixels.

    Attributes
    ----------
    format : str
        ``"png"``, ``"jpeg"``, ``"tiff"`` or ``"bmp"``.
    width, height : int
        Pixels.
    exif_orientation : int or None
        The EXIF orientation tag (1..8) when the file has one; never applied.
    """

    format: str
    width: int
    height: int
    exif_orientation: int | None = None


def _u(b, order="big") -> int:
    return int.from_bytes(b, order)


def _tiff_tags(t: bytes, wanted: set[int]) -> dict[int, int]:
    """Integer values of some tags of a TIFF structure's first IFD (EXIF is one); {} when malformed."""
    if len(t) < 8 or t[:2] not in (b"II", b"MM"):
        return {}
    o = "little" if t[:2] == b"II" else "big"
    if _u(t[2:4], o) != 42:
        return {}
    off = _u(t[4:8], o)
    if off + 2 > len(t):
        return {}
    n = _u(t[off : off + 2], o)
    out = {}
    for i in range(min(n, 4096)):
        e = off + 2 + 12 * i
        if e + 12 > len(t):
            break
        tag, typ, count = _u(t[e : e + 2], o), _u(t[e + 2 : e + 4], o), _u(t[e + 4 : e + 8], o)
        if tag in wanted and count >= 1:
            if typ == 3:  # SHORT
                out[tag] = _u(t[e + 8 : e + 10], o)
            elif typ == 4:  # LONG
                out[tag] = _u(t[e + 8 : e + 12], o)
    return out


def _orientation(tiff: bytes) -> int | None:
    return _tiff_tags(tiff, {0x0112}).get(0x0112)


def _png(raw: bytes) -> ImageHeader:
    mv = memoryview(raw)
    pos, w, h, orient, end = 8, None, None, None, False
    while pos + 12 <= len(raw):
        n = _u(mv[pos : pos + 4])
        typ = bytes(mv[pos + 4 : pos + 8])
        if n > 2**31 - 1 or pos + 12 + n > len(raw):
            raise ValueError("corrupt PNG: truncated")
        data = mv[pos + 8 : pos + 8 + n]
        if zlib.crc32(data, zlib.crc32(typ)) != _u(mv[pos + 8 + n : pos + 12 + n]):
            raise ValueError(f"corrupt PNG: CRC error in a {typ.decode('latin-1')!r} chunk")
        if pos == 8:
            if typ != b"IHDR" or n != 13:
                raise ValueError("corrupt PNG: no IHDR header")
            w, h = _u(data[0:4]), _u(data[4:8])
        elif typ == b"eXIf":
            orient = _orientation(bytes(data))
        elif typ == b"IEND":
            end = True
            if pos + 12 + n != len(raw):
                raise ValueError(f"corrupt PNG: {len(raw) - pos - 12 - n} bytes after the IEND chunk")
            break
        pos += 12 + n
    if w is None or h is None:
        raise ValueError("corrupt PNG: no IHDR header")
    if not end:
        raise ValueError("corrupt PNG: truncated (no IEND chunk)")
    return ImageHeader("png", w, h, orient)


_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}


def _jpeg(raw: bytes) -> ImageHeader:
    pos, size, orient, n = 2, None, None, len(raw)
    while True:
        if pos >= n or raw[pos] != 0xFF:
            raise ValueError("corrupt JPEG: bad marker structure" if pos < n else "corrupt JPEG: truncated")
        while pos < n and raw[pos] == 0xFF:
            pos += 1
        if pos >= n:
            raise ValueError("corrupt JPEG: truncated")
        marker = raw[pos]
        pos += 1
        if marker == 0x01 or 0xD0 <= marker <= 0xD8:
            continue
        if marker == 0xD9:
            raise ValueError("corrupt JPEG: no image data")
        if pos + 2 > n:
            raise ValueError("corrupt JPEG: truncated")
        L = _u(raw[pos : pos + 2])
        if L < 2 or pos + L > n:
            raise ValueError("corrupt JPEG: truncated")
        seg = raw[pos + 2 : pos + L]
        pos += L
        if marker in _SOF:
            if len(seg) < 6:
                raise ValueError("corrupt JPEG: short frame header")
            size = (_u(seg[3:5]), _u(seg[1:3]))
        elif marker == 0xE1 and seg[:6] == b"Exif\x00\x00" and orient is None:
            orient = _orientation(seg[6:])
        elif marker == 0xDA:
            break
    if size is None:
        raise ValueError("corrupt JPEG: no frame header before the image data")
    return ImageHeader("jpeg", size[0], size[1], orient)


def _tiff(raw: bytes) -> ImageHeader:
    tags = _tiff_tags(raw, {256, 257, 0x0112})
    if 256 not in tags or 257 not in tags:
        raise ValueError("corrupt TIFF: no image width and length in the first directory")
    return ImageHeader("tiff", tags[256], tags[257], tags.get(0x0112))


def _bmp(raw: bytes) -> ImageHeader:
    if len(raw) < 26:
        raise ValueError("corrupt BMP: truncated header")
    hdr = _u(raw[14:18], "little")
    if hdr == 12:
        w, h = _u(raw[18:20], "little"), _u(raw[20:22], "little")
    else:
        w = int.from_bytes(raw[18:22], "little", signed=True)
        h = abs(int.from_bytes(raw[22:26], "little", signed=True))
    return ImageHeader("bmp", w, h)


def parse_header(raw: bytes) -> ImageHeader:
    """The format and declared size of an image file's bytes.

    Raises
    ------
    ValueError
        Unsupported format, or a header that is damaged (the message says which).
    """
    if raw[:8] == b"\x89PNG\r\n\x1a\n":
        return _png(raw)
    if raw[:3] == b"\xff\xd8\xff":
        return _jpeg(raw)
    if raw[:4] in (b"II*\x00", b"MM\x00*"):
        return _tiff(raw)
    if raw[:2] == b"BM":
        return _bmp(raw)
    raise ValueError(f"not an image formcheck reads ({FORMATS})")


def decode(raw: bytes, header: ImageHeader, grayscale: bool = True) -> np.ndarray:
    """Decode the pixels, strictly; EXIF orientation ignored.

    Returns (H, W) when ``grayscale``, else (H, W, 3) BGR; uint8, or uint16 for 16-bit PNG and
    TIFF files. Raises ValueError when the decoder reports damage.
    """
    if header.format == "jpeg":
        import simplejpeg

        try:
            img = simplejpeg.decode_jpeg(raw, colorspace="GRAY" if grayscale else "BGR", strict=True)
        except ValueError as exc:
            raise ValueError(jpeg_damage(str(exc))) from None
        img = img[:, :, 0] if grayscale else img
    else:
        import cv2

        flag = (
            (cv2.IMREAD_GRAYSCALE if grayscale else cv2.IMREAD_COLOR)
            | cv2.IMREAD_ANYDEPTH
            | cv2.IMREAD_IGNORE_ORIENTATION
        )
        try:
            img = cv2.imdecode(np.frombuffer(raw, dtype=np.uint8), flag)
        except cv2.error:
            img = None
        if img is None:
            raise ValueError(f"corrupt {header.format.upper()}: the decoder gave up")
    if img.size == 0 or img.shape[:2] != (header.height, header.width):
        raise ValueError(
            f"corrupt {header.format.upper()}: decoded {img.shape[1]}x{img.shape[0]} pixels, "
            f"the header says {header.width}x{header.height}"
        )
    return np.ascontiguousarray(img)


def jpeg_damage(message: str) -> str:
    """The one-line account of a JPEG libjpeg refused, from its message."""
    msg = " ".join(message.split()) or "libjpeg error"
    return f"corrupt or unsupported JPEG (libjpeg: {msg})"


def row_decoder(raw: bytes, header: ImageHeader):
    """A :class:`formcheck.imaging._jpegrows.RowDecoder` for a JPEG's grey pixels, not yet run, or
    None for another format or where the compiled decoder was not built (``setup.py``)."""
    if header.format != "jpeg":
        return None
    try:
        from ._jpegrows import RowDecoder
    except ImportError:
        return None
    return RowDecoder(raw, header.width, header.height)
