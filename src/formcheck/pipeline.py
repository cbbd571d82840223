"""The inspection pipeline, end to end (the paper's Fig. 1).

load and check inputs → (register the camera from markers) → detect (each detector does its
own preprocessing) → project / match (inside the detector) → deviations and uncertainty →
tolerance decision → report. The overlay is drawn on request by :mod:`formcheck.overlay`.
"""

from __future__ import annotations

import hashlib
import json
import platform
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from . import __version__
from . import files as fio
from .camera import Camera, physical_problem
from .design import Design, Pallet, edge_height_mm, pallet_from_dict
from .detect import Detection, check_detector_params, get_detector, get_planner, reads_rows
from .errors import CameraError, ImageError, InputError
from .geometry import to_3d
from .imaging.preprocess import to_gray
from .imaging.transfer import resolve
from .measure import Tolerances, tolerances_from_dict
from .registration import Markers, markers_from_dict, read_markers, refine_pose
from .report import InspectionResult, build_pallet_report

__all__ = ["inspect", "load_inputs", "check_fit"]


def check_size(W: int, H: int, camera: Camera) -> None:
    """Raise if an image of W x H pixels is not of the size the camera file is for."""
    cw, ch = camera.image_size
    if (cw, ch) != (W, H):
        if (cw, ch) == (H, W):
            raise CameraError(
                f"the camera file is for {cw}x{ch} images but the image is {W}x{H}: the image is rotated by 90°"
            )
        raise CameraError(f"the camera file is for {cw}x{ch} images but the image is {W}x{H}")


def check_fit(gray: np.ndarray, camera: Camera, pallet: Pallet) -> None:
    """Raise if the camera file does not fit the image or cannot see the design (no element's corner
    projects into the image)."""
    H, W = gray.shape[:2]
    check_size(W, H, camera)
    if not camera.has_pose:
        raise CameraError(
            "camera file has no pose (rvec, tvec): register the camera to the table first "
            "(formcheck register) or pass --markers"
        )
    why = physical_problem(camera)
    if why is not None:
        raise CameraError(f"camera: {why}")

    c = camera.centre_table_mm
    top = max(pallet.elements, key=lambda e: e.thickness_mm)
    if c[2] >= edge_height_mm(top):
        raise CameraError(
            f"the camera pose puts the camera {-c[2]:.0f} mm above the table, not above the "
            f"formwork tops ({top.thickness_mm:g} mm): check rvec/tvec and their units (mm)"
        )
    if not any(np.any(_in_image(camera, e, W, H)) for e in pallet.elements):
        raise CameraError(
            "none of the design's corners projects into the image: the camera pose does not look at this design"
        )


def _in_image(camera: Camera, element: Design, W: int, H: int) -> np.ndarray:
    """Which corners of an element's outline project into a W x H image, shape (N,) bool."""
    px = camera.project(to_3d(element.outline.corners_mm, edge_height_mm(element)))
    return (px[:, 0] >= 0) & (px[:, 0] <= W - 1) & (px[:, 1] >= 0) & (px[:, 1] <= H - 1)


def _outside(camera: Camera, element: Design, W: int, H: int) -> str | None:
    """Why an element cannot be judged from this image (its outline reaches out of it), or None."""
    inside = _in_image(camera, element, W, H)
    if inside.all():
        return None
    names = ", ".join(element.outline.corner_names[i] for i in np.nonzero(~inside)[0])
    return f"element {element.panel_id} lies partly outside the image (corners {names})"


def load_inputs(
    image, design, camera, grayscale: bool = True, pallet_frame=None, while_decoding=None, progressive: bool = False
):
    """Resolve paths or objects into (gray image, Pallet, Camera, input hashes, pending); a plant's
    design file is read with ``pallet_frame`` (:func:`formcheck.files.read_pallet`).
    ``while_decoding(pallet, camera)`` is called while the image's pixels decode (work that needs
    none of them). ``pending`` is None, or with ``progressive`` for an image file that decodes row
    by row, its :class:`~formcheck.files.ImageReading`: the gray image is then still being filled
    (``pending.ready(n)`` waits for its first n rows, ``pending.finish()`` for all, and raises the
    image's errors: it must be called)."""
    # the image first in the report; it is read last, when its size can be checked
    hashes: dict[str, Any] = {"image": None}
    if not isinstance(image, (str, Path, np.ndarray)):
        raise ImageError(f"image must be a path or a numpy array, got {type(image).__name__}")
    if isinstance(design, (str, Path)):
        des = fio.read_pallet(design, pallet_frame)  # read (size-limited) before hashing: a huge file is refused
        hashes["design"] = {"path": str(design), "sha256": fio.sha256_file(design)}
    elif isinstance(design, dict):
        des = pallet_from_dict(design)
        hashes["design"] = {"path": None, "sha256": _json_hash(design)}
    elif isinstance(design, Design):
        des = Pallet(design.panel_id, (design,))
        hashes["design"] = {"path": None, "sha256": _json_hash(design.to_dict())}
    elif isinstance(design, Pallet):
        des = design
        hashes["design"] = {"path": None, "sha256": _json_hash(design.to_dict())}
    else:
        raise InputError(f"design must be a path, a dict, a Design or a Pallet, got {type(design).__name__}")
    if isinstance(camera, (str, Path)):
        cam = fio.read_camera(camera)
        hashes["camera"] = {"path": str(camera), "sha256": fio.sha256_file(camera)}
    elif isinstance(camera, Camera):
        cam = camera
        hashes["camera"] = {
            "path": None,
            "sha256": _json_hash(
                {
                    "K": cam.camera_matrix.tolist(),
                    "d": cam.dist_coeffs.tolist(),
                    "r": None if cam.rvec is None else cam.rvec.tolist(),
                    "t": None if cam.tvec_mm is None else cam.tvec_mm.tolist(),
                }
            ),
        }
    else:
        raise InputError(f"camera must be a path or a Camera, got {type(camera).__name__}")
    pending = None
    if isinstance(image, (str, Path)):
        info: dict[str, Any] = {}
        # the header's size is checked against the camera file before any pixel is decoded
        reading = fio.ImageReading(
            image,
            grayscale=grayscale,
            check_size=lambda W, H: check_size(W, H, cam),
            info=info,
            meanwhile=None if while_decoding is None else lambda: while_decoding(des, cam),
        )
        if progressive and reading.rows is not None:
            img, pending = reading.rows, reading
        else:
            img = reading.finish()
        digest = reading.sha256
        hashes["image"] = {
            "path": str(image),
            "sha256": digest,
            **{k: info[k] for k in ("exif_orientation", "exif_orientation_ignored") if k in info},
        }
    else:
        img = image
        if img.dtype not in (np.uint8, np.uint16):
            raise ImageError(f"an image array must be uint8 or uint16, got {img.dtype}")
        hashes["image"] = {"path": None, "sha256": _array_hash(image)}
    if img.size == 0 or img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] not in (1, 3, 4)):
        raise ImageError("image is empty or has an unsupported shape")
    if while_decoding is not None and not isinstance(image, (str, Path)):  # an array: nothing to wait for
        while_decoding(des, cam)
    gray = to_gray(img)
    return gray, des, cam, hashes, pending


def _array_hash(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def _json_hash(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def inspect(
    image,
    design,
    camera,
    *,
    detector: str = "guided",
    tolerances: Tolerances | dict | None = None,
    markers=None,
    camera_moves: bool = True,
    detector_params: dict | None = None,
    command: str | None = None,
    extra_hashes: dict | None = None,
    pallet_frame=None,
) -> InspectionResult:
    """Measure a formwork in an image against its design.

    Parameters
    ----------
    image : str, Path or ndarray
        Image file, or an image array (H, W) grey or (H, W, 3) BGR, uint8.
    design : str, Path, dict, Design or Pallet
        A design file (a pallet file, or a one-panel design file), its parsed JSON, or the model.
    camera : str, Path or Camera
        Calibrated camera posed over the table (``T_cam_table``).
    detector : str
        ``"guided"`` (default) or ``"harris"`` (the reference paper's method).
    tolerances : Tolerances or dict, optional
        Defaults: the paper's tolerances.
    markers : Markers or path, optional
        Table markers: the camera pose is re-estimated from them in this image.
    camera_moves : bool
        With markers: when too few are visible, a moving camera (crane) makes the
        inspection inconclusive; a fixed one falls back to the camera file's pose.
    detector_params : dict, optional
        Parameters of the detector (see :class:`formcheck.detect.guided.GuidedParams` and
        :func:`formcheck.detect.harris.detect`).
    command : str, optional
        Recorded in the provenance.
    extra_hashes : dict, optional
        More inputs for the provenance (path and sha256).
    pallet_frame : PalletFrame, dict or path, optional
        The plant's pallet frame, for a plant's design file (PXML, Unitechnik, DXF, IFC).

    Returns
    -------
    InspectionResult
    """
    # what can be checked without reading a file is checked first: nothing runs on a bad option
    detect, detector_params, tolerances, markers = _checked_options(detector, detector_params, tolerances, markers)
    plans = _Plans(get_planner(detector) if markers is None else None, detector_params)  # markers re-pose
    # the detector may start on the rows decoded so far (the markers' search reads the whole image)
    progressive = markers is None and reads_rows(detector)
    gray, des, cam, hashes, pending = load_inputs(
        image, design, camera, pallet_frame=pallet_frame, while_decoding=plans.make, progressive=progressive
    )
    hashes.update(extra_hashes or {})
    try:
        dets, registration, cam, unmeasurable = _detect_all(
            gray, des, cam, hashes, detect, detector, detector_params, markers, camera_moves, plans, pending
        )
    finally:
        if pending is not None:  # every row final, and the image's errors raised before any other
            pending.finish()
    sub = gray[::16, ::16]
    if int(sub.max()) - int(sub.min()) < (3 * 257 if gray.dtype == np.uint16 else 3) and unmeasurable is None:
        # the blank image's reason replaces what was measured on it (nothing)
        dets = {
            el.panel_id: Detection(detector, {}, reason="the image is blank (no contrast at all)")
            for el in des.elements
        }
    prov = _provenance(command, hashes, detector, detector_params, cam, gray)
    return build_pallet_report(des, cam, dets, tolerances or Tolerances(), prov, registration)


def _detect_all(gray, des, cam, hashes, detect, detector, detector_params, markers, camera_moves, plans, pending):
    """Every element's detection (:func:`inspect`'s): ``(detections by id, registration, camera,
    reason or None)``; ``pending`` (:func:`load_inputs`'): the detector reads rows as they decode."""
    registration = {"pose_source": "camera file"}
    unmeasurable = None
    if markers is not None:
        cam, registration, unmeasurable = _register(gray, cam, markers, camera_moves, hashes)
    if cam.has_pose or unmeasurable is None:
        check_fit(gray, cam, des)  # without a pose (and no markers) this raises
    H, W = gray.shape[:2]
    rows = {} if pending is None else {"ready": pending.ready}
    dets = {}
    for el in des.elements:  # each element measured on its own, at its own height
        why = unmeasurable or (_outside(cam, el, W, H) if cam.has_pose else None)
        dets[el.panel_id] = (
            Detection(detector, {}, reason=why)
            if why is not None
            else detect(gray, cam, el, **plans.of(el, cam), **rows, **(detector_params or {}))
        )
    return dets, registration, cam, unmeasurable


class _Plans:
    """The detector's pixel-free work for every element (``plan=``, :func:`formcheck.detect.get_planner`),
    made while the image decodes. Where it cannot be made (no planner, no pose, an error), the detector
    does that work itself, and raises there what it raises."""

    def __init__(self, planner, params):
        self.planner, self.params, self.plans = planner, dict(params or {}), {}

    def make(self, pallet: Pallet, cam: Camera) -> None:
        if self.planner is None or not cam.has_pose:
            return
        try:
            self.plans = {id(el): self.planner(cam, el, **self.params) for el in pallet.elements}
        except Exception:  # the detector meets it again, where it is reported
            self.plans = {}

    def of(self, element: Design, cam: Camera) -> dict:
        plan = self.plans.get(id(element))
        return {} if plan is None or plan.camera is not cam else {"plan": plan}


def _checked_options(
    detector, detector_params, tolerances, markers
) -> tuple[Callable[..., Detection], dict, Tolerances | None, Markers | str | Path | None]:
    """The options of :func:`inspect`, checked and normalised: ``(detect function, detector
    parameters, Tolerances or None, markers or None)``."""
    if not isinstance(detector, str):
        raise InputError(f"detector must be a name (guided or harris), got {type(detector).__name__}")
    detect = get_detector(detector)
    detector_params = check_detector_params(detector, detector_params)
    if isinstance(tolerances, dict):
        tolerances = tolerances_from_dict(tolerances)
    elif isinstance(tolerances, Tolerances):
        tolerances = tolerances_from_dict(tolerances.to_dict())  # the same ranges as a tolerance file
    elif tolerances is not None:
        raise InputError(f"tolerances must be a Tolerances or a dict, got {type(tolerances).__name__}")
    if isinstance(markers, dict):
        markers = markers_from_dict(markers)
    elif markers is not None and not isinstance(markers, (str, Path, Markers)):
        raise InputError(f"markers must be a path, a dict or a Markers, got {type(markers).__name__}")
    return detect, detector_params, tolerances, markers


def _provenance(command, hashes, detector, detector_params, cam, gray) -> dict:
    """What produced a report: the version, the command, the inputs' hashes, the detector and its
    parameters, the libraries and the transfer curve."""
    return {
        "formcheck_version": __version__,
        "command": command if command is not None else "formcheck.inspect (Python API)",
        "inputs": hashes,
        "detector": detector,
        "detector_params": dict(detector_params or {}),
        "python": platform.python_version(),
        "opencv": cv2.__version__,
        "numpy": np.__version__,
        "transfer": _transfer_record(cam, gray),
    }


def _transfer_record(cam, gray) -> dict:
    """The transfer curve used to linearise the image, for the provenance."""
    rec = resolve(cam.transfer, gray.dtype).to_dict()
    rec["source"] = "camera file" if cam.transfer is not None else f"default for {gray.dtype.itemsize * 8}-bit images"
    return rec


def _register(gray, cam, markers, camera_moves, hashes):
    """Re-estimate the pose from table markers; returns (camera, registration dict, reason or None)."""
    if isinstance(markers, (str, Path)):
        m = read_markers(markers)  # checks that the file exists and is valid first
        hashes["markers"] = {"path": str(markers), "sha256": fio.sha256_file(markers)}
        markers = m
    res = refine_pose(gray, cam, markers)
    reg = {
        "pose_source": "markers",
        "markers_found": list(res.markers_found),
        "markers_missing": list(res.markers_missing),
        "rms_px": res.rms_px,
        "moved_mm": res.moved_mm,
        "moved_deg": res.moved_deg,
    }
    if res.camera is not None:
        return res.camera, reg, None
    reg["reason"] = res.reason
    if camera_moves or not cam.has_pose:
        return cam, reg, f"camera pose unknown: {res.reason}"
    reg["pose_source"] = "camera file (markers failed)"
    return cam, reg, None
