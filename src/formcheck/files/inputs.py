"""Reading inputs: images (strictly decoded, with their hash), JSON files within a size limit,
design files."""

from __future__ import annotations

import hashlib
import json
import threading
from pathlib import Path

import numpy as np

from .. import readers
from ..design import Design, Pallet, design_from_dict, pallet_from_dict
from ..errors import DesignError, ImageError, InputError
from ..imaging.decode import decode, parse_header
from ..schema import LIMITS

__all__ = ["sha256_file", "read_image", "read_image_hashed", "read_json", "read_design", "read_pallet"]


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

    The pixels decode in a worker thread (the decoders release the GIL) while this one hashes the
    bytes and then calls ``meanwhile()``, when given (work that needs no pixel; what it raises is
    raised once the decoding has ended).
    """

    p = _need_file(path, "image", ImageError)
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
    got: dict = {}

    def decoding():
        try:
            got["img"] = decode(raw, hdr, grayscale)
        except ValueError as exc:  # damage the decoder reports
            got["error"] = exc
        except BaseException as exc:  # anything else, raised in the caller's thread
            got["raise"] = exc

    worker = threading.Thread(target=decoding, daemon=True)
    try:
        worker.start()
    except RuntimeError:  # no thread to be had: decode here, first
        decoding()
    late = None
    try:
        digest = hashlib.sha256(raw)
        if meanwhile is not None:
            try:
                meanwhile()
            except Exception as exc:  # after the image's own errors, which are told first
                late = exc
    finally:
        if worker.ident is not None:
            worker.join()
    if "raise" in got:
        raise got["raise"]
    if "img" not in got:
        raise ImageError(f"cannot decode image: {got.get('error', 'the decoder stopped')}: {p}")
    img = got["img"]
    if img.dtype not in (np.uint8, np.uint16):
        raise ImageError(f"image has {img.dtype} samples; formcheck reads 8-bit and 16-bit images: {p}")
    if late is not None:
        raise late
    return img, digest.hexdigest()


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
