"""Files: images, camera files, design files, JSON, and safe writing.

This is an edge module: it touches the file system; the core modules never do.
Writes are atomic (a temporary file renamed into place), never overwrite an input, and
refuse to replace an existing file unless ``force`` is set.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from pathlib import Path

import cv2
import numpy as np

from .camera import Camera, physical_problem
from .design import Design, design_from_dict
from .errors import CameraError, DesignError, ImageError, InputError, OutputExistsError

__all__ = [
    "read_image", "read_image_hashed", "read_camera", "write_camera", "camera_to_yaml_text", "read_design", "read_json",
    "write_json", "write_image", "sha256_file", "check_output", "check_outputs_distinct", "write_text", "write_bytes",
    "write_files", "image_bytes", "json_bytes", "IMAGE_EXTENSIONS",
]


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


def read_image_hashed(path, grayscale: bool = True, check_size=None, info: dict | None = None) -> tuple[np.ndarray, str]:
    """Read an image file once: the decoded image and the SHA-256 of the file's bytes.

    Strict (:mod:`formcheck.imagefile`): a file its decoder reports as damaged is refused, EXIF
    orientation is ignored, and the size the header declares is checked before the pixels are
    decoded: against the limits (``docs/formats.md``) and with ``check_size(width, height)``,
    which raises when the image does not fit (the camera file). ``info`` receives the header's
    facts: ``format``, and ``exif_orientation`` when the file has the tag.
    """
    from .imagefile import parse_header, decode
    from .schema import LIMITS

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
    if W > LIMITS["image_side_px"] or H > LIMITS["image_side_px"] or W * H > LIMITS["image_pixels"]:
        raise ImageError(f"image is {W}x{H} pixels, over the limit of {LIMITS['image_pixels'] / 1e6:g} megapixels "
                         f"and {LIMITS['image_side_px']} pixels a side: {p}")
    if check_size is not None:
        check_size(W, H)
    if info is not None:
        info["format"] = hdr.format
        if hdr.exif_orientation is not None:
            info["exif_orientation"] = hdr.exif_orientation
            info["exif_orientation_ignored"] = hdr.exif_orientation != 1
    try:
        img = decode(raw, hdr, grayscale)
    except ValueError as exc:
        raise ImageError(f"cannot decode image: {exc}: {p}") from None
    if img.dtype not in (np.uint8, np.uint16):
        raise ImageError(f"image has {img.dtype} samples; formcheck reads 8-bit and 16-bit images: {p}")
    return img, hashlib.sha256(raw).hexdigest()


# ------------------------------------------------------------------ outputs
#: File name endings an image output may have (the format follows the name).
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")


def image_bytes(path, image: np.ndarray) -> bytes:
    """Encode an image in the format its output path names (``.png``, ``.jpg``, ...)."""
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in IMAGE_EXTENSIONS:
        raise InputError(f"an image output must be named {', '.join(IMAGE_EXTENSIONS)}: {p}")
    ok, buf = cv2.imencode(ext, image)
    if not ok:
        raise InputError(f"cannot encode image as {ext}: {p}")
    return buf.tobytes()


def write_image(path, image: np.ndarray, force: bool = False, inputs=()) -> Path:
    """Encode (format from the name) and write an image, like :func:`write_bytes`."""
    return write_bytes(path, image_bytes(path, image), force, inputs)


def check_outputs_distinct(*paths) -> None:
    """Refuse two outputs of one command that name the same file (the second would replace the first)."""
    seen = {}
    for q in paths:
        if q is None:
            continue
        key = os.path.abspath(q)
        if key in seen:
            raise OutputExistsError(f"two outputs name the same file: {q}")
        seen[key] = q


def check_output(path, force: bool = False, inputs=(), image: bool = False) -> Path:
    """Check, before any work, that an output can be written; returns its path.

    Refused: a path that names a folder (an existing one, or ending with ``/``), a symbolic
    link, a device, pipe or socket (even with ``force``: formcheck writes files, not through
    links); one of the ``inputs``; an existing file without ``force``; a place that cannot be
    written (a parent that is a file, no permission). ``image``: the name must end with an
    image extension (the format follows it).
    """
    s = os.fspath(path)
    if not s:
        raise InputError("output path is empty")
    if s.endswith("/") or s.endswith(os.sep):
        raise OutputExistsError(f"output path names a folder, not a file: {s}")
    p = Path(s)
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:  # a parent that is a file, a name too long, ...
        raise InputError(f"cannot write {p}: {exc.strerror}") from None
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            raise OutputExistsError(f"output path is a symbolic link: {p} (formcheck neither writes through "
                                    "nor replaces links, even with --force)")
        if stat.S_ISDIR(st.st_mode):
            raise OutputExistsError(f"output path is a directory: {p}")
        if not stat.S_ISREG(st.st_mode):
            raise OutputExistsError(f"output path is not a regular file (a device, pipe or socket): {p}")
        for i in inputs:
            if i is not None and os.path.exists(i) and os.path.samefile(p, i):
                raise OutputExistsError(f"refusing to overwrite an input file: {p}")
        if not force:
            raise OutputExistsError(f"output file exists: {p} (use --force to replace it)")
    anc = p.absolute().parent
    while not os.path.lexists(anc) and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise InputError(f"cannot write {p}: {anc} is not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise InputError(f"cannot write {p}: no permission to write in {anc}")
    if image and p.suffix.lower() not in IMAGE_EXTENSIONS:
        raise InputError(f"an image output must be named {', '.join(IMAGE_EXTENSIONS)}: {p}")
    return p


def _umask() -> int:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    m = os.umask(0o022)
    os.umask(m)
    return m


def _tmp_name(p: Path) -> Path:
    return p.with_name(f".{p.name}.{os.getpid()}.{os.urandom(4).hex()}.tmp")


class _Staged:
    """An output's bytes on disk in its folder, not yet under its name.

    With Linux's ``O_TMPFILE`` the file has no name at all until it is linked into place (a
    killed run leaves nothing behind); elsewhere it is a hidden temporary file, removed on
    every exit path that runs Python code.
    """

    _FLAGS = os.O_WRONLY | getattr(os, "O_CLOEXEC", 0)
    #: False once linking an unnamed file failed (a sandbox or file system without it): named files then
    unnamed_ok = True

    def __init__(self, p: Path, data: bytes):
        self.path, self.data, self.fd, self.tmp = p, data, None, None
        if hasattr(os, "O_TMPFILE") and _Staged.unnamed_ok:
            try:
                self.fd = os.open(p.parent, os.O_TMPFILE | self._FLAGS, 0o666)  # the umask applies
            except OSError:
                self.fd = None
        try:
            if self.fd is None:
                self._named_copy()
            else:
                self._fill()
        except BaseException:  # not staged yet: nobody else would remove it
            self.close()
            raise

    def _fill(self) -> None:
        view = memoryview(self.data)
        while view:
            n = os.write(self.fd, view)
            view = view[n:]
        os.fsync(self.fd)

    def _named_copy(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        tmp = _tmp_name(self.path)
        self.tmp = tmp  # set first: whatever happens next, close() removes it
        self.fd = os.open(tmp, os.O_CREAT | os.O_EXCL | self._FLAGS, 0o600)
        os.fchmod(self.fd, 0o666 & ~_umask())
        self._fill()

    def _proc_link(self, dst: Path) -> bool:
        try:
            os.link(f"/proc/self/fd/{self.fd}", dst, follow_symlinks=True)
            return True
        except FileExistsError:
            raise
        except OSError:  # no /proc, or a file system that cannot link an unnamed file
            _Staged.unnamed_ok = False
            return False

    def link(self, dst: Path) -> None:
        """Give the file the name ``dst``; FileExistsError when it exists (exclusive)."""
        if self.tmp is None:
            if self._proc_link(dst):
                return
            self._named_copy()
        os.link(self.tmp, dst)

    def named(self) -> Path:
        """A (temporary) name of the file, made when it has none."""
        if self.tmp is None:
            tmp = _tmp_name(self.path)
            if self._proc_link(tmp):
                self.tmp = tmp
            else:
                self._named_copy()
        return self.tmp

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        if self.tmp is not None and os.path.lexists(self.tmp):
            os.unlink(self.tmp)
        self.tmp = None


_MAGIC = {"PNG": (b"\x89PNG\r\n\x1a\n",), "JPEG": (b"\xff\xd8\xff",), "TIFF": (b"II*\x00", b"MM\x00*"),
          "BMP": (b"BM",)}
_EXT_FORMAT = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".tif": "TIFF", ".tiff": "TIFF", ".bmp": "BMP"}


def _check_format(p: Path, data: bytes) -> None:
    """Refuse image bytes under a name of another format (PNG bytes in ``board.jpg`` or ``board.txt``)."""
    fmt = next((f for f, sigs in _MAGIC.items() if f != "BMP" and data.startswith(sigs)), None)
    want = _EXT_FORMAT.get(p.suffix.lower())
    if fmt is not None and want != fmt:
        names = " or ".join(e for e, f in _EXT_FORMAT.items() if f == fmt)
        raise InputError(f"refusing to write {fmt} data into a file named {p.name}: name it {names}")
    if want is not None and want != "BMP" and fmt != want:
        raise InputError(f"refusing to write data that is not {want} into a file named {p.name}")


def _regular_or_absent(p: Path) -> bool:
    """True when ``p`` exists as a regular file; False when absent; refuses anything else."""
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return False
    if not stat.S_ISREG(st.st_mode):
        raise OutputExistsError(f"output path is no longer a regular file: {p}")
    return True


class Terminated(KeyboardInterrupt):
    """SIGTERM received while files were being written: raised there, so that the cleanup runs."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _sigterm_raises():
    """While files are written, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt), so that
    temporary files are removed as on Ctrl-C. Returns the previous handler (None: unchanged).
    Elsewhere SIGTERM keeps its default: immediate, with nothing to clean up."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None
    try:
        return signal.signal(signal.SIGTERM, _on_sigterm)
    except (ValueError, OSError):
        return None


def write_files(items, force: bool = False, inputs=()) -> list[Path]:
    """Write several files as one: all of them or, on any failure, none.

    ``items``: ``(path, bytes)`` pairs. Every path is checked (:func:`check_output`), the
    bytes are written to unnamed (or hidden temporary) files in the target folders and
    synced, then put in place: without ``force`` by a hard link, which fails when the name
    exists (so of several runs writing one path exactly one wins, and no file is replaced);
    with ``force`` by an atomic rename, after keeping a link to the old file so that a later
    failure can put it back. Files are created with the mode the umask gives (0666 & ~umask).
    """
    items = list(items)
    paths = [check_output(p, force, inputs) for p, _ in items]
    check_outputs_distinct(*paths)
    for p, (_, data) in zip(paths, items):
        _check_format(p, data)
    staged, done = [], []  # done: (path, backup name or None, created)
    old_handler = _sigterm_raises()
    try:
        for p, (_, data) in zip(paths, items):
            p.parent.mkdir(parents=True, exist_ok=True)
            staged.append(_Staged(p, data))
        for p, s in zip(paths, staged):
            if force and _regular_or_absent(p):
                backup = _tmp_name(p)
                os.link(p, backup)
                done.append((p, backup, False))
                os.replace(s.named(), p)
                s.tmp = None
            else:
                try:
                    s.link(p)
                except FileExistsError:
                    raise OutputExistsError(f"output file exists: {p} (written meanwhile by another run; "
                                            "use --force to replace it)") from None
                done.append((p, None, True))
        for _, backup, _ in done:
            if backup is not None:
                os.unlink(backup)
        done = []
    except BaseException:
        for p, backup, created in reversed(done):
            try:
                if created:
                    os.unlink(p)
                elif backup is not None:
                    os.replace(backup, p)
            except OSError:
                pass
        raise
    finally:
        for s in staged:
            s.close()
        for _, backup, _ in done:
            if backup is not None and os.path.lexists(backup):
                os.unlink(backup)
        if old_handler is not None:
            import signal

            signal.signal(signal.SIGTERM, old_handler)
    return paths


def write_bytes(path, data: bytes, force: bool = False, inputs=()) -> Path:
    """Write bytes atomically (:func:`write_files`), refusing an input or (without ``force``) an existing file."""
    return write_files([(path, data)], force, inputs)[0]


def write_text(path, text: str, force: bool = False, inputs=()) -> Path:
    return write_bytes(path, text.encode("utf-8"), force, inputs)


def json_bytes(obj) -> bytes:
    """A JSON output's bytes (indented, no NaN or Infinity)."""
    return (json.dumps(obj, indent=2, allow_nan=False) + "\n").encode("utf-8")


def write_json(path, obj, force: bool = False, inputs=()) -> Path:
    return write_bytes(path, json_bytes(obj), force, inputs)


def read_json(path, what: str, error=InputError, max_bytes: int | None = None):
    """A JSON file's content; files over ``max_bytes`` (default: the design file's limit) are not read."""
    from .schema import LIMITS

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
def read_design(path) -> Design:
    from .schema import LIMITS

    data = read_json(path, "design file", DesignError, LIMITS["design_bytes"])
    try:
        return design_from_dict(data)
    except DesignError as exc:
        raise DesignError(f"{exc} ({path})") from None


# ------------------------------------------------------------------ camera
def _fs_mat(fs, key, path, required=True):
    """A numeric matrix (an ``!!opencv-matrix``, a number, or a list of numbers) from a FileStorage node."""
    node = fs.getNode(key)
    if node.empty() or node.isNone():
        if required:
            raise CameraError(f"camera file: missing {key}: {path}")
        return None
    if node.isInt() or node.isReal():
        return np.array([[node.real()]])
    if node.isSeq():
        vals = [node.at(i) for i in range(node.size())]
        if not all(v.isInt() or v.isReal() for v in vals):
            raise CameraError(f"camera file: {key} must be a list of numbers or an OpenCV matrix: {path}")
        return np.array([v.real() for v in vals], float)
    try:
        m = node.mat() if node.isMap() and _matrix_node_ok(node) else None
    except cv2.error:
        m = None
    if m is None:
        raise CameraError(f"camera file: {key} must be an OpenCV matrix (!!opencv-matrix) or a list of numbers: {path}")
    return np.asarray(m, dtype=float)


def _matrix_node_ok(node) -> bool:
    """An ``!!opencv-matrix`` node that OpenCV can read safely: rows, cols, dt and exactly rows x cols x
    channels numbers. (OpenCV's own reader writes the data before it checks the count: a matrix
    without ``cols`` corrupts memory and later crashes the process.)"""
    import re

    r, c, dt, data = (node.getNode(k) for k in ("rows", "cols", "dt", "data"))
    if any(n.empty() for n in (r, c, dt, data)) or not (r.isInt() and c.isInt() and dt.isString() and data.isSeq()):
        return False
    rows, cols = int(r.real()), int(c.real())
    mt = re.fullmatch(r"([1-4]?)([ucwsifdh])", dt.string().strip())
    if mt is None or not (0 <= rows <= 100_000 and 0 <= cols <= 100_000):
        return False
    if data.size() != rows * cols * int(mt.group(1) or 1):
        return False
    return all(data.at(i).isInt() or data.at(i).isReal() for i in range(data.size()))


def _fs_int(fs, key, path) -> int:
    node = fs.getNode(key)
    if node.empty() or not node.isInt():
        raise CameraError(f"camera file: {key} must be a whole number of pixels: {path}")
    return int(node.real())


def read_camera(path) -> Camera:
    """Read a camera file (OpenCV FileStorage YAML, see ``docs/formats.md``)."""
    from .schema import LIMITS

    p = _need_file(path, "camera file", CameraError)
    raw = _read_limited(p, LIMITS["camera_bytes"], "camera file", CameraError)  # refused before reading
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise CameraError(f"camera file is not text (UTF-8): {p}") from None
    if "\x00" in text:
        raise CameraError(f"camera file is not text (it holds NUL bytes): {p}")
    try:
        fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY | cv2.FILE_STORAGE_FORMAT_YAML)
    except (cv2.error, SystemError):
        raise CameraError(f"camera file is not OpenCV FileStorage YAML: {p}") from None
    if not fs.isOpened():
        raise CameraError(f"camera file cannot be opened as OpenCV FileStorage YAML: {p}")
    try:
        return _camera_from_fs(fs, p)
    except cv2.error:
        raise CameraError(f"camera file: unexpected structure (not the keys of docs/formats.md): {p}") from None
    finally:
        fs.release()


def _camera_from_fs(fs, p) -> Camera:
    size = (_fs_int(fs, "image_width", p), _fs_int(fs, "image_height", p))
    if size[0] <= 0 or size[1] <= 0:
        raise CameraError(f"camera file: image size must be positive, got {size[0]}x{size[1]}: {p}")
    K = _fs_mat(fs, "camera_matrix", p)
    if K.shape != (3, 3):
        raise CameraError(f"camera file: camera_matrix must be 3x3, got {K.shape[0]}x{K.shape[1] if K.ndim > 1 else 1}: {p}")
    if not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0 or K[2, 2] != 1:
        raise CameraError(f"camera file: camera_matrix needs positive focal lengths and K[2][2] = 1: {p}")
    D = _fs_mat(fs, "distortion_coefficients", p).ravel()
    if len(D) not in (4, 5, 8, 12, 14):
        raise CameraError(f"camera file: distortion_coefficients must have 4, 5, 8, 12 or 14 values, got {len(D)}: {p}")
    rvec = _fs_mat(fs, "rvec", p, required=False)
    tvec = _fs_mat(fs, "tvec", p, required=False)
    if (rvec is None) != (tvec is None):
        raise CameraError(f"camera file: rvec and tvec must be given together: {p}")
    if rvec is not None and (rvec.size != 3 or tvec.size != 3):
        raise CameraError(f"camera file: rvec and tvec must be 3x1: {p}")
    istd = _fs_mat(fs, "intrinsics_std", p, required=False)
    if istd is not None and (istd.size != 4 + D.size or not np.all(np.isfinite(istd)) or np.any(istd < 0)):
        raise CameraError(f"camera file: intrinsics_std must hold {4 + D.size} standard deviations >= 0 "
                          f"(fx, fy, cx, cy, then one per distortion coefficient): {p}")
    pcov = _fs_mat(fs, "pose_covariance", p, required=False)
    if pcov is not None:
        if pcov.size != 36 or not np.all(np.isfinite(pcov)):
            raise CameraError(f"camera file: pose_covariance must be a finite 6x6 matrix: {p}")
        pcov = pcov.reshape(6, 6)
        if not np.allclose(pcov, pcov.T, rtol=1e-6, atol=1e-12) or np.linalg.eigvalsh(0.5 * (pcov + pcov.T)).min() < -1e-9 * max(1.0, np.abs(pcov).max()):
            raise CameraError(f"camera file: pose_covariance must be symmetric positive semi-definite: {p}")
    extra = {}
    for key in ("rms_reprojection_px", "calibrated_at", "registered_at"):
        n = fs.getNode(key)
        if not n.empty():
            extra[key] = n.real() if (n.isReal() or n.isInt()) else n.string()
    for name, arr in (("distortion_coefficients", D), ("rvec", rvec), ("tvec", tvec)):
        if arr is not None and not np.all(np.isfinite(arr)):
            raise CameraError(f"camera file: {name} has non-finite values: {p}")
    transfer = _fs_transfer(fs, p)
    cam = Camera(size, K, D, None if rvec is None else rvec.ravel(), None if tvec is None else tvec.ravel(),
                 None if istd is None else istd.ravel(), None if pcov is None else pcov.reshape(6, 6), extra,
                 transfer=transfer)
    why = physical_problem(cam)
    if why is not None:
        raise CameraError(f"camera file: {why}: {p}")
    return cam


def _fs_transfer(fs, p):
    """The camera's transfer curve (``transfer``, ``transfer_curve``), or None when the file gives none."""
    from .transfer import Transfer, transfer_from_value

    node, cnode = fs.getNode("transfer"), fs.getNode("transfer_curve")
    has_t = not (node.empty() or node.isNone())
    has_c = not (cnode.empty() or cnode.isNone())
    if not has_t and not has_c:
        return None
    word = node.string().strip().lower() if has_t and node.isString() else None
    try:
        if has_c:
            if has_t and word != "curve":
                raise CameraError("transfer_curve is given, so transfer must be curve (or left out)")
            return Transfer("curve", curve=tuple(_fs_mat(fs, "transfer_curve", p).ravel()))
        if word == "curve":
            raise CameraError("transfer: curve needs transfer_curve, the linear light of each code value")
        if word is not None:
            return transfer_from_value(word)
        if node.isInt() or node.isReal():
            return transfer_from_value(node.real())
        return transfer_from_value(_fs_mat(fs, "transfer", p).ravel())
    except CameraError as exc:
        msg = str(exc)
        if msg.startswith("camera file:"):
            raise
        raise CameraError(f"camera file: {msg} (see docs/formats.md): {p}") from None


def camera_to_yaml_text(cam: Camera) -> str:
    """Serialise a camera with cv2.FileStorage (in memory)."""
    fs = cv2.FileStorage("camera.yaml", cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY | cv2.FILE_STORAGE_FORMAT_YAML)
    fs.write("image_width", int(cam.image_size[0]))
    fs.write("image_height", int(cam.image_size[1]))
    fs.write("camera_matrix", np.asarray(cam.camera_matrix, float))
    fs.write("distortion_coefficients", np.asarray(cam.dist_coeffs, float).reshape(1, -1))
    if cam.has_pose:
        fs.write("rvec", np.asarray(cam.rvec, float).reshape(3, 1))
        fs.write("tvec", np.asarray(cam.tvec_mm, float).reshape(3, 1))
    if cam.intrinsics_std is not None:
        fs.write("intrinsics_std", np.asarray(cam.intrinsics_std, float).reshape(1, -1))
    if cam.pose_cov is not None:
        fs.write("pose_covariance", np.asarray(cam.pose_cov, float))
    t = cam.transfer
    if t is not None:
        if t.kind == "gamma":
            fs.write("transfer", float(t.gamma))
        elif t.kind == "curve":
            fs.write("transfer", "curve")
            fs.write("transfer_curve", np.asarray(t.curve, float).reshape(1, -1))
        else:
            fs.write("transfer", t.kind)
    for k, v in cam.extra.items():
        if isinstance(v, (int, float)):
            fs.write(k, float(v))
        elif isinstance(v, str):
            fs.write(k, v)
    return fs.releaseAndGetString()


def write_camera(path, cam: Camera, force: bool = False, inputs=()) -> Path:
    return write_text(path, camera_to_yaml_text(cam), force, inputs)
