"""Files: images, camera files, design files, JSON, and safe writing.

This is an edge module: it touches the file system; the core modules never do.
Writes are atomic (a temporary file renamed into place), never overwrite an input, and
refuse to replace an existing file unless ``force`` is set.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import cv2
import numpy as np

from .camera import Camera
from .design import Design, design_from_dict
from .errors import CameraError, DesignError, ImageError, InputError, OutputExistsError

__all__ = [
    "read_image", "read_image_hashed", "read_camera", "write_camera", "camera_to_yaml_text", "read_design", "read_json",
    "write_json", "write_image", "sha256_file", "check_output", "check_outputs_distinct", "write_text", "write_bytes",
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
    """Read an image file (any format OpenCV decodes).

    Returns
    -------
    ndarray, shape (H, W) uint8 when ``grayscale``, else (H, W, 3) BGR uint8.
    """
    return read_image_hashed(path, grayscale)[0]


def read_image_hashed(path, grayscale: bool = True) -> tuple[np.ndarray, str]:
    """Read an image file once: the decoded image and the SHA-256 of the file's bytes."""
    p = _need_file(path, "image", ImageError)
    raw = p.read_bytes()
    if not raw:
        raise ImageError(f"image file is empty: {p}")
    flag = cv2.IMREAD_GRAYSCALE if grayscale else cv2.IMREAD_COLOR
    try:
        img = cv2.imdecode(np.frombuffer(raw, dtype=np.uint8), flag)
    except cv2.error:
        img = None
    if img is None or img.size == 0:
        raise ImageError(f"cannot decode image (corrupt, unsupported format, or too many pixels): {p}")
    return img, hashlib.sha256(raw).hexdigest()


def write_image(path, image: np.ndarray, force: bool = False, inputs=()) -> Path:
    p = Path(path)
    ext = p.suffix.lower() or ".png"
    ok, buf = cv2.imencode(ext, image)
    if not ok:
        raise InputError(f"cannot encode image as {ext}: {p}")
    return write_bytes(p, buf.tobytes(), force, inputs)


# ------------------------------------------------------------------ outputs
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


def check_output(path, force: bool = False, inputs=()) -> Path:
    """Refuse an output path that is an input, or an existing file without ``force``."""
    p = Path(path)
    for i in inputs:
        if i is not None and Path(i).exists() and p.exists() and os.path.samefile(p, i):
            raise OutputExistsError(f"refusing to overwrite an input file: {p}")
    if p.exists() and p.is_dir():
        raise OutputExistsError(f"output path is a directory: {p}")
    if p.exists() and not force:
        raise OutputExistsError(f"output file exists: {p} (use --force to replace it)")
    return p


def _atomic_write(p: Path, data: bytes) -> None:
    p.parent.mkdir(parents=True, exist_ok=True)  # only now, when there is something to write
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=p.suffix or ".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_bytes(path, data: bytes, force: bool = False, inputs=()) -> Path:
    """Write bytes atomically, refusing an input or (without ``force``) an existing file."""
    p = check_output(path, force, inputs)
    _atomic_write(p, data)
    return p


def write_text(path, text: str, force: bool = False, inputs=()) -> Path:
    return write_bytes(path, text.encode("utf-8"), force, inputs)


def write_json(path, obj, force: bool = False, inputs=()) -> Path:
    return write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n", force, inputs)


def read_json(path, what: str, error=InputError):
    p = _need_file(path, what, error)
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise error(f"{what} is not UTF-8 text: {p}") from None
    except json.JSONDecodeError as exc:
        raise error(f"{what} is not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}): {p}") from None


# ------------------------------------------------------------------ design
def read_design(path) -> Design:
    data = read_json(path, "design file", DesignError)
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
        m = node.mat() if node.isMap() else None
    except cv2.error:
        m = None
    if m is None:
        raise CameraError(f"camera file: {key} must be an OpenCV matrix (!!opencv-matrix) or a list of numbers: {path}")
    return np.asarray(m, dtype=float)


def _fs_int(fs, key, path) -> int:
    node = fs.getNode(key)
    if node.empty() or not node.isInt():
        raise CameraError(f"camera file: {key} must be a whole number of pixels: {path}")
    return int(node.real())


def read_camera(path) -> Camera:
    """Read a camera file (OpenCV FileStorage YAML, see ``docs/formats.md``)."""
    p = _need_file(path, "camera file", CameraError)
    try:
        fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_FORMAT_YAML)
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
    return Camera(size, K, D, None if rvec is None else rvec.ravel(), None if tvec is None else tvec.ravel(),
                  None if istd is None else istd.ravel(), None if pcov is None else pcov.reshape(6, 6), extra)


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
    for k, v in cam.extra.items():
        if isinstance(v, (int, float)):
            fs.write(k, float(v))
        elif isinstance(v, str):
            fs.write(k, v)
    return fs.releaseAndGetString()


def write_camera(path, cam: Camera, force: bool = False, inputs=()) -> Path:
    return write_text(path, camera_to_yaml_text(cam), force, inputs)
