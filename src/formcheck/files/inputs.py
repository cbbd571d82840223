"""Reading inputs: images (strictly decoded, with their hash), JSON files within a size limit,
design files."""

from __future__ import annotations

import hashlib
import json
import threading
import time
from pathlib import Path

import numpy as np

from .. import readers
from ..design import Design, Pallet, design_from_dict, pallet_from_dict
from ..errors import DesignError, ImageError, InputError
from ..imaging.decode import decode, jpeg_damage, parse_header, row_decoder
from ..schema import LIMITS

__all__ = ["sha256_file", "read_image", "read_image_hashed", "ImageReading", "read_json", "read_design", "read_pallet"]


def sha256_file(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _need_file(path, what: str, error=InputError) -> Path:
    p = Path(path)
    if not p.exists():
        raise error(f"{what} not found: {p}")
    if not p.is_file():
        raise error(f"{what} is not a file: {p}")
    return p


# ------------------------------------------------------------------ images
def read_image(path, grayscale: bool = True) -> np.ndarray:
    """Read an image file (PNG, JPEG, TIFF or BMP), strictly (:func:`read_image_hashed`).

    Returns
    -------
    ndarray, shape (H, W) when ``grayscale`` (colour converted to luma), else (H, W, 3) BGR;
    uint8, or uint16 for 16-bit PNG/TIFF files (kept at their depth).
    """
    return read_image_hashed(path, grayscale)[0]


def _read_limited(p: Path, limit: int, what: str, error) -> bytes:
    """A file's bytes, refused before reading when it is larger than ``limit``."""
    size = p.stat().st_size
    if size > limit:
        raise error(f"{what} is {size} bytes, over the limit of {limit} bytes: {p}")
    with open(p, "rb") as f:
        raw = f.read(limit + 1)
    if len(raw) > limit:
        raise error(f"{what} is over the limit of {limit} bytes: {p}")
    return raw


def read_image_hashed(
    path, grayscale: bool = True, check_size=None, info: dict | None = None, meanwhile=None
) -> tuple[np.ndarray, str]:
    """Read an image file once: the decoded image and the SHA-256 of the file's bytes.

    Strict (:mod:`formcheck.imaging.decode`): a file its decoder reports as damaged is refused, EXIF
    orientation is ignored, and the size the header declares is checked before the pixels are
    decoded: against the limits (``docs/formats.md``) and with ``check_size(width, height)``,
    which raises when the image does not fit (the camera file). ``info`` receives the header's
    facts: ``format``, and ``exif_orientation`` when the file has the tag.

    The pixels decode in a worker thread (:class:`ImageReading`) while this one hashes the bytes and
    then calls ``meanwhile()``, when given (work that needs no pixel; what it raises is raised once
    the decoding has ended, after the image's own errors).
    """
    reading = ImageReading(path, grayscale, check_size, info, meanwhile)
    return reading.finish(), reading.sha256


class ImageReading:
    """An image file read and checked (as :func:`read_image_hashed`), its pixels decoding in a worker
    thread (the decoders release the GIL), its bytes hashed in this one (:attr:`sha256`).

    Then ``meanwhile()`` is called, when given (work that needs no pixel); what it raises is raised
    by :meth:`finish`, after the image's own errors.

    A JPEG read in grey decodes row by row where the compiled decoder is built
    (:func:`formcheck.imaging.decode.row_decoder`): :attr:`rows` is then the image being filled
    from the top, and :meth:`ready` waits for the rows a measurement needs. Otherwise :attr:`rows`
    is None and the image is :meth:`finish`'s. :meth:`finish` must be called in any case: it raises
    the image's errors.
    """

    def __init__(self, path, grayscale: bool = True, check_size=None, info: dict | None = None, meanwhile=None):
        p = self.path = _need_file(path, "image", ImageError)
        raw = _read_limited(p, LIMITS["image_bytes"], "image file", ImageError)
        if not raw:
            raise ImageError(f"image file is empty: {p}")
        try:
            hdr = parse_header(raw)
        except ValueError as exc:
            raise ImageError(f"cannot decode image: {exc}: {p}") from None
        W, H = hdr.width, hdr.height
        if W <= 0 or H <= 0:
            raise ImageError(f"cannot decode image: the header declares {W}x{H} pixels: {p}")
        if LIMITS["image_side_px"] < W or LIMITS["image_side_px"] < H or LIMITS["image_pixels"] < W * H:
            raise ImageError(
                f"image is {W}x{H} pixels, over the limit of {LIMITS['image_pixels'] / 1e6:g} megapixels "
                f"and {LIMITS['image_side_px']} pixels a side: {p}"
            )
        if check_size is not None:
            check_size(W, H)
        if info is not None:
            info["format"] = hdr.format
            if hdr.exif_orientation is not None:
                info["exif_orientation"] = hdr.exif_orientation
                info["exif_orientation_ignored"] = hdr.exif_orientation != 1
        self._got: dict = {}
        self._dec = row_decoder(raw, hdr) if grayscale else None
        self.rows: np.ndarray | None = None if self._dec is None else self._dec.out
        self._done = threading.Event()
        self._worker = threading.Thread(target=self._decoding, args=(raw, hdr, grayscale), daemon=True)
        try:
            self._worker.start()
        except RuntimeError:  # no thread to be had: decode here, first
            self._decoding(raw, hdr, grayscale)
        self.sha256 = hashlib.sha256(raw).hexdigest()
        self._late: Exception | None = None
        if meanwhile is not None:
            try:
                meanwhile()
            except Exception as exc:  # after the image's own errors, which are told first
                self._late = exc

    def _decoding(self, raw: bytes, hdr, grayscale: bool) -> None:
        got = self._got
        try:
            if self._dec is None:
                got["img"] = decode(raw, hdr, grayscale)
            elif self._dec.run():
                got["img"] = self._dec.out
            else:
                got["error"] = jpeg_damage(self._dec.error or "")
        except ValueError as exc:  # damage the decoder reports
            got["error"] = exc
        except BaseException as exc:  # anything else, raised in the caller's thread
            got["raise"] = exc
        finally:
            self._done.set()

    def ready(self, n_rows: int) -> None:
        """Wait until rows ``0 .. n_rows - 1`` of :attr:`rows` hold their final values (all rows where
        it is None); raise the image's error when the decoding stopped before them."""
        if self._dec is None:
            self.finish()
            return
        n = min(int(n_rows), self._dec.out.shape[0])
        while self._dec.rows_done < n and not self._done.is_set():
            time.sleep(0.0002)  # the GIL is released: the rows come from the other core
        if self._dec.rows_done < n:
            self.finish()

    def finish(self) -> np.ndarray:
        """The decoded image, once the decoding has ended; raises :class:`ImageError` when its decoder
        reported damage, then what ``meanwhile()`` raised."""
        if self._worker.ident is not None:
            self._worker.join()
        got, p = self._got, self.path
        if "raise" in got:
            raise got["raise"]
        if "img" not in got:
            raise ImageError(f"cannot decode image: {got.get('error', 'the decoder stopped')}: {p}")
        img = got["img"]
        if img.dtype not in (np.uint8, np.uint16):
            raise ImageError(f"image has {img.dtype} samples; formcheck reads 8-bit and 16-bit images: {p}")
        if self._late is not None:
            raise self._late
        return img


def read_json(path, what: str, error=InputError, max_bytes: int | None = None):
    """A JSON file's content; files over ``max_bytes`` (default: the design file's limit) are not read."""

    p = _need_file(path, what, error)
    raw = _read_limited(p, LIMITS["design_bytes"] if max_bytes is None else max_bytes, what, error)
    try:
        return json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise error(f"{what} is not UTF-8 text: {p}") from None
    except json.JSONDecodeError as exc:
        raise error(f"{what} is not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}): {p}") from None
    except RecursionError:
        raise error(f"{what} is nested too deeply (arrays or objects inside each other): {p}") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        why = "an integer of more than 4300 digits" if "digits" in str(exc) else " ".join(str(exc).split())[:120]
        raise error(f"{what} has a number that cannot be read ({why}): {p}") from None


# ------------------------------------------------------------------ design
def read_pallet(path, frame=None) -> Pallet:
    """A design file as a :class:`~formcheck.design.Pallet`: our JSON (a pallet file or a one-panel
    design file), or a plant's file (PXML, Unitechnik, DXF, IFC: :mod:`formcheck.readers`, which
    maps its pallet coordinates into the table frame with ``frame``, the plant's pallet frame).
    The format comes from the content."""
    p = _need_file(path, "design file", DesignError)
    with open(p, "rb") as fh:
        head = fh.read(64).lstrip(b"\xef\xbb\xbf \t\r\n")
    json_like = head[:1] in (b"{", b"[") or (p.suffix.lower() == ".json" and not head.startswith(b"<"))
    if not json_like:
        return pallet_from_dict(readers.read_pallet(p, frame))
    data = read_json(path, "design file", DesignError, LIMITS["design_bytes"])
    try:
        return pallet_from_dict(data)
    except DesignError as exc:
        raise DesignError(f"{exc} ({path})") from None


def read_design(path) -> Design:

    data = read_json(path, "design file", DesignError, LIMITS["design_bytes"])
    try:
        return design_from_dict(data)
    except DesignError as exc:
        raise DesignError(f"{exc} ({path})") from None
