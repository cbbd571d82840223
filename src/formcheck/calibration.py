"""Intrinsic calibration from images of a ChArUco board or a plain chessboard.

Pure functions over arrays: :func:`detect_board` finds the board's corners in one greyscale
image, :func:`calibrate` runs ``cv2.calibrateCameraExtended`` over the detections and returns
a :class:`CalibrationResult` (an unposed :class:`~formcheck.camera.Camera` with its parameter
standard deviations, RMS and per-image reprojection errors, how much of the frame the corners
covered, rejected images and why). Reading images and printing are the CLI's business.

Board corners are found by OpenCV's detectors on the 8-bit image and refined in linear light
(the image mapped through the camera's transfer curve, :mod:`formcheck.transfer`).
:func:`calibrate` refuses degenerate sets of views (too few distinct board poses, too little tilt,
too small a part of the frame, parameters the views do not determine) with a
:class:`CalibrationError` that says which views to add.

Board frame: origin at the board's top-left outer corner, x to the right along the first
row of squares, y down, z = 0 on the board, millimetres. ``--charuco 11x8`` and
``--chessboard 11x8`` both count *squares* (columns x rows); a chessboard of 11x8 squares has
10x7 inner corners.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .camera import Camera, as_points2
from .errors import CalibrationError

__all__ = [
    "BoardSpec", "BoardDetection", "CalibrationResult", "ImageResidual", "detect_board", "calibrate",
    "board_texture", "coverage", "parse_size", "undistortion_difference_px", "distinct_views",
]


def parse_size(text: str, what: str = "size") -> tuple[int, int]:
    """Parse ``"11x8"`` into ``(11, 8)``; :class:`CalibrationError` when malformed."""
    try:
        a, b = str(text).lower().split("x")
        c, r = int(a), int(b)
    except ValueError:
        raise CalibrationError(f"{what} must look like COLSxROWS (e.g. 11x8), got {text!r}") from None
    if c < 2 or r < 2:
        raise CalibrationError(f"{what} needs at least 2 squares each way, got {text!r}")
    return c, r


@dataclass(frozen=True)
class BoardSpec:
    """A calibration board.

    Attributes
    ----------
    kind : str
        ``"charuco"`` or ``"chessboard"``.
    squares : (cols, rows)
        Number of squares across and down.
    square_mm : float
        Side of a square, mm.
    marker_mm : float, optional
        Side of the ArUco markers in the white squares (ChArUco only), mm.
    dictionary : str, optional
        ArUco dictionary name (ChArUco only).
    """

    kind: str
    squares: tuple[int, int]
    square_mm: float
    marker_mm: float | None = None
    dictionary: str | None = None

    def __post_init__(self):
        if self.kind not in ("charuco", "chessboard"):
            raise CalibrationError(f"board kind must be charuco or chessboard, got {self.kind!r}")
        c, r = (int(v) for v in self.squares)
        object.__setattr__(self, "squares", (c, r))
        if c < 2 or r < 2:
            raise CalibrationError(f"a board needs at least 2x2 squares, got {c}x{r}")
        if not self.square_mm > 0:
            raise CalibrationError(f"--square-mm must be positive, got {self.square_mm}")
        if self.kind == "charuco":
            if self.marker_mm is None or not 0 < self.marker_mm < self.square_mm:
                raise CalibrationError(f"--marker-mm must be positive and smaller than --square-mm "
                                       f"({self.square_mm} mm), got {self.marker_mm}")
            from .markers import aruco_dictionary, dictionary_size

            aruco_dictionary(self.dictionary)  # raises MarkersError for an unknown name
            need = (c * r) // 2
            if dictionary_size(self.dictionary) < need:
                raise CalibrationError(f"dictionary {self.dictionary} has fewer than the {need} markers a "
                                       f"{c}x{r} ChArUco board needs")

    @property
    def size_mm(self) -> tuple[float, float]:
        """Width and height of the squared area, mm."""
        return self.squares[0] * self.square_mm, self.squares[1] * self.square_mm

    @property
    def inner_corners(self) -> tuple[int, int]:
        return self.squares[0] - 1, self.squares[1] - 1

    @property
    def n_corners(self) -> int:
        a, b = self.inner_corners
        return a * b

    def describe(self) -> str:
        c, r = self.squares
        if self.kind == "charuco":
            return (f"ChArUco {c}x{r} squares of {self.square_mm:g} mm, markers {self.marker_mm:g} mm, "
                    f"{self.dictionary}")
        return f"chessboard {c}x{r} squares of {self.square_mm:g} mm"

    def cv_board(self):
        """The ``cv2.aruco.CharucoBoard`` (ChArUco only)."""
        import cv2

        from .markers import aruco_dictionary

        return cv2.aruco.CharucoBoard(self.squares, float(self.square_mm), float(self.marker_mm),
                                      aruco_dictionary(self.dictionary))

    def corners_mm(self) -> np.ndarray:
        """All inner corners in the board frame, shape (n_corners, 3), mm, in id order.

        Id ``k`` is at column ``k % (cols - 1)``, row ``k // (cols - 1)`` (OpenCV's ChArUco order;
        the chessboard detector's order is made the same).
        """
        a, b = self.inner_corners
        j, i = np.mgrid[0:b, 0:a]
        return np.column_stack([(i.ravel() + 1) * self.square_mm, (j.ravel() + 1) * self.square_mm,
                                np.zeros(a * b)])


def board_texture(spec: BoardSpec, px_per_mm: float, margin_mm: float = 0.0) -> tuple[np.ndarray, float]:
    """The board as an image, uint8 (0 black, 255 white), with a white margin.

    Parameters
    ----------
    spec : BoardSpec
    px_per_mm : float
        Requested resolution; the square side is rounded to a whole number of pixels.
    margin_mm : float
        White quiet zone around the squares, mm (rounded to whole pixels).

    Returns
    -------
    image : ndarray, shape (H, W) uint8
        Pixel (i, j) covers ``[i, i+1) / s`` mm from the image's top-left corner, ``s`` the
        returned resolution; the squares begin ``margin_px`` pixels in.
    px_per_mm : float
        The resolution actually used (``square_px / square_mm``).
    """
    import cv2

    sq = int(round(spec.square_mm * px_per_mm))
    if sq < 4:
        raise CalibrationError(f"resolution too low: a {spec.square_mm:g} mm square would be {sq} px")
    s = sq / spec.square_mm
    m = int(round(margin_mm * s))
    c, r = spec.squares
    W, H = c * sq + 2 * m, r * sq + 2 * m
    if W * H > 400e6:
        raise CalibrationError(f"board image too large ({W}x{H} px): lower the resolution")
    if spec.kind == "charuco":
        img = spec.cv_board().generateImage((W, H), marginSize=m, borderBits=1)
    else:
        img = np.full((H, W), 255, np.uint8)
        for j in range(r):
            for i in range(c):
                if (i + j) % 2 == 0:
                    img[m + j * sq:m + (j + 1) * sq, m + i * sq:m + (i + 1) * sq] = 0
    return np.ascontiguousarray(img, dtype=np.uint8), s


@dataclass(frozen=True, eq=False)
class BoardDetection:
    """The board's corners found in one image.

    Attributes
    ----------
    name : str
        Where the image came from (a file name), for reports.
    image_size : (width_px, height_px)
    ids : ndarray, shape (M,) int
        Corner ids (see :meth:`BoardSpec.corners_mm`); empty when nothing was found.
    points_px : ndarray, shape (M, 2)
        Corner positions, pixels.
    reason : str, optional
        Why the board was not usable in this image (``None`` when it was).
    """

    name: str
    image_size: tuple[int, int]
    ids: np.ndarray
    points_px: np.ndarray
    reason: str | None = None
    n_markers: int = 0

    @property
    def ok(self) -> bool:
        return self.reason is None


def _collinear(pts: np.ndarray, tol: float = 1e-3) -> bool:
    p = np.asarray(pts, float)
    p = p - p.mean(axis=0)
    s = np.linalg.svd(p, compute_uv=False)
    return len(s) < 2 or s[1] <= tol * max(s[0], 1e-12)


def _square_px(ids: np.ndarray, pts: np.ndarray, spec: BoardSpec) -> float:
    """Median image distance between corners adjacent on the board, pixels (nan if none)."""
    a = spec.inner_corners[0]
    pos = {int(i): p for i, p in zip(ids, pts)}
    d = [np.linalg.norm(pos[i] - pos[j]) for i in pos for j in (i + 1, i + a)
         if j in pos and (j != i + 1 or (i + 1) % a != 0)]
    return float(np.median(d)) if d else float("nan")


def _refine_saddles(g: np.ndarray, ids: np.ndarray, pts: np.ndarray, spec: BoardSpec) -> np.ndarray:
    """Re-refine board corners with ``cv2.cornerSubPix`` on a 2x (bicubic) upsampled image.

    ``g`` is the image in linear light (float32, 0..255 scale) or uint8.

    The window is sized from the corners' spacing so that it stays clear of the markers' edges
    (which would pull the saddle point). Upsampling first removes most of cornerSubPix's
    discretisation error on sharp images (on synthetic boards: 0.026 -> 0.008 px RMS).
    """
    import cv2

    sq = _square_px(ids, pts, spec)
    if not np.isfinite(sq) or len(pts) == 0:
        return pts
    ratio = (spec.marker_mm / spec.square_mm) if spec.kind == "charuco" else 0.0
    gap_px = 0.5 * sq * (1.0 - ratio)
    w = int(np.clip(0.7 * gap_px, 2, 12))
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-4)
    if g.size <= 30_000_000:
        up = cv2.resize(g, None, fx=2, fy=2, interpolation=cv2.INTER_CUBIC)
        p0 = ((pts + 0.5) * 2 - 0.5).astype(np.float32).reshape(-1, 1, 2)
        out = (as_points2(cv2.cornerSubPix(up, p0.copy(), (2 * w, 2 * w), (-1, -1), crit)) + 0.5) / 2 - 0.5
    else:
        out = as_points2(cv2.cornerSubPix(g, pts.astype(np.float32).reshape(-1, 1, 2).copy(), (w, w), (-1, -1), crit))
    # keep the detector's position where the refinement wandered off (a saddle cannot move far)
    bad = np.linalg.norm(out - pts, axis=1) > max(1.0, 0.5 * w)
    out[bad] = pts[bad]
    return out


def detect_board(gray: np.ndarray, spec: BoardSpec, *, name: str = "image", min_corners: int = 8,
                 transfer=None) -> BoardDetection:
    """Find the board's inner corners in a greyscale image.

    Parameters
    ----------
    gray : ndarray, shape (H, W) uint8 or uint16
        OpenCV's detectors run on 8 bits (16-bit data is scaled); the corners are refined on
        the original values mapped to linear light.
    spec : BoardSpec
    name : str
        For messages.
    min_corners : int
        Fewer corners than this (or all on one line) makes the detection unusable.
    transfer : Transfer, str or float, optional
        The camera's transfer curve (:func:`formcheck.transfer.transfer_from_value`); ``None``:
        sRGB for 8-bit images, linear for 16-bit ones.

    Returns
    -------
    BoardDetection
        With ``reason`` set when the board was not found or not usable; never raises for that.
    """
    import cv2

    from .transfer import linearize, resolve, transfer_from_value

    g = np.asarray(gray)
    if g.ndim == 3:
        g = cv2.cvtColor(g, cv2.COLOR_BGR2GRAY)
    tf = resolve(None if transfer is None else transfer_from_value(transfer), g.dtype)
    if g.dtype in (np.uint8, np.uint16):
        lin = np.ascontiguousarray(linearize(g, tf))
    else:  # float: encoded values on the 0..255 scale
        lin = np.ascontiguousarray(linearize(np.clip(np.asarray(g, np.float32), 0, 255), tf))
    if g.dtype == np.uint16:
        g = cv2.convertScaleAbs(g, alpha=1.0 / 257.0)
    elif g.dtype != np.uint8:
        g = np.clip(np.rint(g), 0, 255).astype(np.uint8)
    size = (int(g.shape[1]), int(g.shape[0]))
    empty = (np.zeros(0, int), np.zeros((0, 2)))
    n_markers = 0
    if spec.kind == "charuco":
        params = cv2.aruco.CharucoParameters()
        params.minMarkers = 2
        dparams = cv2.aruco.DetectorParameters()
        dparams.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE
        det = cv2.aruco.CharucoDetector(spec.cv_board(), params, dparams)
        ch_corners, ch_ids, m_corners, m_ids = det.detectBoard(g)
        n_markers = 0 if m_ids is None else int(np.asarray(m_ids).size)
        if ch_ids is None or np.asarray(ch_ids).size == 0:
            why = "no ChArUco board found" if n_markers == 0 else \
                f"{n_markers} markers but no board corners found (check --charuco, --square-mm, --marker-mm)"
            return BoardDetection(name, size, *empty, reason=why, n_markers=n_markers)
        ids = np.asarray(ch_ids, int).ravel()
        pts = _refine_saddles(lin, ids, as_points2(ch_corners), spec)
    else:
        pattern = spec.inner_corners
        ok, corners = cv2.findChessboardCornersSB(g, pattern, flags=cv2.CALIB_CB_ACCURACY | cv2.CALIB_CB_NORMALIZE_IMAGE)
        if not ok:
            ok, corners = cv2.findChessboardCorners(g, pattern, flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
            if ok:
                corners = cv2.cornerSubPix(g, corners, (5, 5), (-1, -1),
                                           (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 1e-3))
        if not ok:
            return BoardDetection(name, size, *empty, reason=f"no {pattern[0]}x{pattern[1]}-corner chessboard found "
                                  "(the whole board must be in view)")
        pts = as_points2(corners)
        ids = np.arange(len(pts))
        # the detector may start from any corner: make id 0 the board's top-left corner as laid out
        # in the image (a symmetric chessboard has no other orientation cue)
        a, b = pattern
        grid = pts.reshape(b, a, 2)
        if grid[0, -1, 0] < grid[0, 0, 0] and grid[-1, 0, 1] < grid[0, 0, 1]:
            grid = grid[::-1, ::-1]
        pts = _refine_saddles(lin, ids, grid.reshape(-1, 2), spec)
    if len(ids) < min_corners:
        return BoardDetection(name, size, ids, pts, reason=f"only {len(ids)} board corners found (need {min_corners})",
                              n_markers=n_markers)
    if _collinear(spec.corners_mm()[ids, :2]):
        return BoardDetection(name, size, ids, pts, reason="the corners found lie on one line", n_markers=n_markers)
    return BoardDetection(name, size, ids, pts, n_markers=n_markers)


@dataclass(frozen=True, eq=False)
class ImageResidual:
    """Per-image reprojection statistics (used image)."""

    name: str
    n_corners: int
    rms_px: float
    max_px: float


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """The outcome of :func:`calibrate`.

    Attributes
    ----------
    camera : Camera
        Unposed, with ``intrinsics_std`` (fx, fy, cx, cy, d0..) and ``extra["rms_reprojection_px"]``.
    rms_px : float
        Overall RMS reprojection error over all used corners, pixels.
    per_image : tuple of ImageResidual
        One per used image, in input order.
    rejected : tuple of (name, reason)
    coverage : dict
        See :func:`coverage`.
    warnings : tuple of str
    board_poses : tuple of (rvec, tvec_mm)
        ``T_cam_board`` of each used image.
    """

    camera: Camera
    rms_px: float
    per_image: tuple
    rejected: tuple
    coverage: dict
    warnings: tuple = ()
    board_poses: tuple = ()
    board: BoardSpec | None = None
    flags: dict = field(default_factory=dict)

    def worst(self, n: int = 3) -> list:
        """The ``n`` used images with the largest RMS error."""
        return sorted(self.per_image, key=lambda e: -e.rms_px)[:n]

    def std_dict(self) -> dict:
        """Parameter standard deviations by name."""
        c = self.camera
        names = ["fx", "fy", "cx", "cy", *(f"d{i}" for i in range(len(c.dist_coeffs)))]
        return dict(zip(names, [float(v) for v in c.intrinsics_std]))

    def to_dict(self) -> dict:
        c = self.camera
        K = c.camera_matrix
        return {
            "board": self.board.describe() if self.board else None,
            "image_size": list(c.image_size),
            "rms_px": self.rms_px,
            "fx": K[0, 0], "fy": K[1, 1], "cx": K[0, 2], "cy": K[1, 2],
            "dist_coeffs": c.dist_coeffs.tolist(),
            "std": self.std_dict(),
            "images_used": len(self.per_image),
            "per_image": [{"image": e.name, "corners": e.n_corners, "rms_px": e.rms_px, "max_px": e.max_px}
                          for e in self.per_image],
            "worst_images": [e.name for e in self.worst()],
            "rejected": [{"image": n, "reason": r} for n, r in self.rejected],
            "coverage": self.coverage,
            "warnings": list(self.warnings),
            "distinct_views": self.flags.get("distinct_views"),
            "transfer": None if c.transfer is None else c.transfer.to_dict(),
        }


def coverage(points_px: np.ndarray, image_size, *, grid: tuple[int, int] = (8, 6), edge_frac: float = 0.1) -> dict:
    """How much of the frame calibration corners covered.

    Parameters
    ----------
    points_px : ndarray, shape (N, 2)
        All corners of all used images.
    image_size : (width_px, height_px)
    grid : (cols, rows)
        Cells the frame is divided into.
    edge_frac : float
        Width of the edge bands (fraction of the image width/height).

    Returns
    -------
    dict
        ``cells_fraction`` (share of grid cells with a corner), ``cells`` (rows of 0/1),
        ``edges`` (``left``/``right``/``top``/``bottom``: whether a corner fell in that band),
        ``corners`` (``top_left``, ... : whether a corner fell in that corner cell), and the
        extremes ``u_range_px``/``v_range_px``.
    """
    W, H = image_size
    p = as_points2(points_px)
    gc, gr = grid
    cells = np.zeros((gr, gc), int)
    if len(p):
        ci = np.clip((p[:, 0] / W * gc).astype(int), 0, gc - 1)
        ri = np.clip((p[:, 1] / H * gr).astype(int), 0, gr - 1)
        cells[ri, ci] = 1
    ew, eh = edge_frac * W, edge_frac * H
    u, v = (p[:, 0], p[:, 1]) if len(p) else (np.zeros(0), np.zeros(0))
    edges = {"left": bool(np.any(u < ew)), "right": bool(np.any(u > W - 1 - ew)),
             "top": bool(np.any(v < eh)), "bottom": bool(np.any(v > H - 1 - eh))}
    corners = {"top_left": bool(cells[0, 0]), "top_right": bool(cells[0, -1]),
               "bottom_left": bool(cells[-1, 0]), "bottom_right": bool(cells[-1, -1])}
    return {"cells_fraction": float(cells.mean()), "grid": [gc, gr], "cells": cells.tolist(), "edges": edges,
            "corners": corners, "edge_frac": edge_frac,
            "u_range_px": [float(u.min()), float(u.max())] if len(u) else None,
            "v_range_px": [float(v.min()), float(v.max())] if len(v) else None}


def _flags_for(n_dist: int) -> tuple[int, int]:
    import cv2

    if n_dist == 4:
        return cv2.CALIB_FIX_K3, 5
    if n_dist == 5:
        return 0, 5
    if n_dist == 8:
        return cv2.CALIB_RATIONAL_MODEL, 8
    raise CalibrationError(f"distortion model must have 4, 5 or 8 coefficients, got {n_dist}")


#: Views whose board poses differ by less than this angle (degrees) and this fraction of the
#: board's distance count as one view.
SAME_VIEW_DEG = 1.0
SAME_VIEW_SHIFT = 0.005
#: The board normals of the distinct views must spread over at least this angle (degrees).
MIN_TILT_SPREAD_DEG = 10.0
#: The corners of all views must span at least this fraction of the image width and of its height.
MIN_SPAN_FRAC = 0.2
#: Corner noise (px per coordinate) assumed, at least, when judging whether the views determine
#: the parameters (otherwise the calibration's own RMS / sqrt(2)).
DETERMINATION_SIGMA_PX = 0.1
#: Largest standard deviation of fx, fy (fraction of the value) and of cx, cy (fraction of the
#: image width / height) at that noise, and largest condition number of their normal matrix.
MAX_REL_STD_F = 0.02
MAX_REL_STD_C = 0.03
MAX_CONDITION = 1e6

_ADD_VIEWS = ("add images with the board tilted 20-45° in different directions (left, right, up, down) and "
              "at the frame's edges and corners (15-30 in all)")


def distinct_views(poses, *, max_angle_deg: float = SAME_VIEW_DEG,
                   max_shift_frac: float = SAME_VIEW_SHIFT) -> list[int]:
    """Group near-identical board poses: for each view, the index of the first view it repeats.

    Two views are the same when their board orientations differ by less than ``max_angle_deg``
    and their board positions by less than ``max_shift_frac`` of the board's distance (e.g. the
    same image twice, or several shots of a board that did not move).

    Parameters
    ----------
    poses : sequence of (rvec, tvec_mm)
        ``T_cam_board`` of each view (from the calibration).
    """
    import cv2

    Rs = [cv2.Rodrigues(np.asarray(r, float).reshape(3))[0] for r, _ in poses]
    ts = [np.asarray(t, float).ravel() for _, t in poses]
    label: list[int] = []
    for i in range(len(Rs)):
        same = i
        for j in sorted(set(label)):
            c = (np.trace(Rs[i] @ Rs[j].T) - 1.0) / 2.0
            ang = float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
            shift = float(np.linalg.norm(ts[i] - ts[j]))
            if ang < max_angle_deg and shift < max_shift_frac * max(np.linalg.norm(ts[j]), 1e-9):
                same = j
                break
        label.append(same)
    return label


def _intrinsics_information(ds, poses, spec: BoardSpec, K, D, fix_aspect: bool) -> np.ndarray:
    """Information (normal) matrix of (fx, fy, cx, cy) -- (f, cx, cy) with ``fix_aspect`` -- at
    unit corner noise, the board poses and the distortion coefficients marginalised out."""
    import cv2

    n_d = len(D)
    n_lin = 3 if fix_aspect else 4
    A = np.zeros((n_lin + n_d, n_lin + n_d))
    for d, (r, t) in zip(ds, poses):
        _, J = cv2.projectPoints(spec.corners_mm()[d.ids], np.asarray(r, float), np.asarray(t, float), K, D)
        J = np.asarray(J, float)
        Jp = J[:, :6]
        Jf = J[:, 6:10]
        if fix_aspect:
            Jf = np.column_stack([Jf[:, 0] * K[0, 0] / K[1, 1] + Jf[:, 1], Jf[:, 2], Jf[:, 3]])
        Ji = np.column_stack([Jf, J[:, 10:10 + n_d]])
        B = Ji.T @ Jp
        A += Ji.T @ Ji - B @ np.linalg.pinv(Jp.T @ Jp) @ B.T
    a, b, c = A[:n_lin, :n_lin], A[:n_lin, n_lin:], A[n_lin:, n_lin:]
    return a - b @ np.linalg.pinv(c) @ b.T


def _degeneracy(used, labels, poses, spec: BoardSpec, image_size, K, D, rms: float, fix_aspect: bool) -> str | None:
    """Why the views do not determine the camera (a one-line message saying what to add), or None."""
    W, H = image_size
    reps = sorted(set(labels))
    ds = [used[i] for i in reps]
    ps = [poses[i] for i in reps]
    import cv2

    normals = np.array([cv2.Rodrigues(np.asarray(r, float))[0][:, 2] for r, _ in ps])
    spread = float(np.degrees(np.arccos(np.clip(normals @ normals.T, -1.0, 1.0))).max())
    if spread < MIN_TILT_SPREAD_DEG:
        return (f"degenerate calibration: the board has nearly the same orientation in every image (board "
                f"normals within {spread:.1f}° of each other), so the focal length cannot be told from the "
                f"distance; add images with the board tilted 20-45° in different directions (left, right, up, "
                f"down)")
    pts = np.concatenate([d.points_px for d in used])
    span_u, span_v = np.ptp(pts[:, 0]) / W, np.ptp(pts[:, 1]) / H
    if min(span_u, span_v) < MIN_SPAN_FRAC:
        return (f"degenerate calibration: the board corners span only {100 * span_u:.0f}% x {100 * span_v:.0f}% of "
                f"the frame (need {100 * MIN_SPAN_FRAC:.0f}% each way); add images with the board nearer, and at "
                "the frame's edges and corners")
    info = _intrinsics_information(ds, ps, spec, K, D, fix_aspect)
    sigma = max(float(rms) / np.sqrt(2.0), DETERMINATION_SIGMA_PX)  # per coordinate (rms is per corner)
    try:
        cov = np.linalg.inv(info) * sigma**2
        dg = np.diag(info)
        cond = float(np.linalg.cond(info / np.sqrt(np.outer(dg, dg)))) if np.all(dg > 0) else float("inf")
    except np.linalg.LinAlgError:
        cov, cond = None, float("inf")
    if cov is None or not np.isfinite(cond) or cond > MAX_CONDITION or np.any(np.diag(cov) < 0):
        return (f"degenerate calibration: these views do not separate the focal length, principal point and "
                f"distortion (condition number {cond:.1e}); {_ADD_VIEWS}")
    std = np.sqrt(np.diag(cov))
    names = ["f", "cx", "cy"] if fix_aspect else ["fx", "fy", "cx", "cy"]
    ref = {"f": K[1, 1], "fx": K[0, 0], "fy": K[1, 1], "cx": W, "cy": H}
    lim = {"f": MAX_REL_STD_F, "fx": MAX_REL_STD_F, "fy": MAX_REL_STD_F, "cx": MAX_REL_STD_C, "cy": MAX_REL_STD_C}
    for name, sd in zip(names, std):
        if sd > lim[name] * ref[name]:
            what = "its value" if name.startswith("f") else ("the image width" if name == "cx" else "the image height")
            return (f"degenerate calibration: {name} is not determined by these views (σ {sd:.3g} px, "
                    f"{100 * sd / ref[name]:.1f}% of {what}, at {sigma:.2g} px corner noise); {_ADD_VIEWS}")
    return None


def calibrate(detections, spec: BoardSpec, *, n_dist: int = 5, min_images: int = 3,
              max_image_rms_px: float | None = None, fix_aspect: bool = False, transfer=None) -> CalibrationResult:
    """Calibrate intrinsics and distortion from board detections.

    Parameters
    ----------
    detections : sequence of BoardDetection
        One per image (unusable ones are reported as rejected).
    spec : BoardSpec
    n_dist : {4, 5, 8}
        Distortion coefficients: (k1, k2, p1, p2), + k3, or the rational model (+ k4, k5, k6).
    min_images : int
        Fewer usable images raise :class:`CalibrationError`.
    max_image_rms_px : float, optional
        Images whose RMS reprojection error exceeds this (default ``max(1.0, 3 x median)``) are
        rejected as outliers and the calibration is repeated once without them.
    fix_aspect : bool
        Keep ``fx / fy`` fixed at 1.
    transfer : Transfer, str or float, optional
        The camera's transfer curve, stored in the returned camera (``None``: none stored, the
        default by bit depth applies).

    Returns
    -------
    CalibrationResult

    Raises
    ------
    CalibrationError
        Images of different sizes, no board in any image, too few usable images, OpenCV failing,
        or a degenerate set of views: fewer than ``max(3, min_images)`` distinct board poses
        (:func:`distinct_views`), board orientations within ``MIN_TILT_SPREAD_DEG`` of each other,
        corners spanning less than ``MIN_SPAN_FRAC`` of the frame's width or height, or fx, fy,
        cx, cy not determined by the distinct views (standard deviation at
        ``max(RMS / sqrt(2), DETERMINATION_SIGMA_PX)`` corner noise above ``MAX_REL_STD_F`` of the value or
        ``MAX_REL_STD_C`` of the image size, or a condition number above ``MAX_CONDITION``).
    """
    import cv2

    dets = list(detections)
    if not dets:
        raise CalibrationError("no calibration images given")
    sizes = {d.image_size for d in dets}
    if len(sizes) > 1:
        first = dets[0]
        other = next(d for d in dets if d.image_size != first.image_size)
        raise CalibrationError(f"images of different sizes: {first.name} is {first.image_size[0]}x{first.image_size[1]}, "
                               f"{other.name} is {other.image_size[0]}x{other.image_size[1]}")
    image_size = dets[0].image_size
    rejected = [(d.name, d.reason) for d in dets if not d.ok]
    used = [d for d in dets if d.ok]
    if not used:
        raise CalibrationError(f"no board found in any of the {len(dets)} images ({spec.describe()}): "
                               f"{dets[0].name}: {dets[0].reason}")
    if len(used) < min_images:
        raise CalibrationError(f"only {len(used)} usable board images (need at least {min_images}; "
                               f"15-30 at varied tilts, covering the frame, are better)")
    obj_all = spec.corners_mm()
    flags, n_solve = _flags_for(n_dist)
    if fix_aspect:
        flags |= cv2.CALIB_FIX_ASPECT_RATIO
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-12)

    def run(ds):
        obj = [obj_all[d.ids].astype(np.float32).reshape(-1, 1, 3) for d in ds]
        img = [d.points_px.astype(np.float32).reshape(-1, 1, 2) for d in ds]
        W, H = image_size
        f0 = max(W, H)
        K0 = np.array([[f0, 0, (W - 1) / 2], [0, f0, (H - 1) / 2], [0, 0, 1]], float)
        D0 = np.zeros(n_solve)
        try:
            out = cv2.calibrateCameraExtended(obj, img, image_size, K0, D0, flags=flags, criteria=crit)
        except cv2.error as exc:
            raise CalibrationError(f"OpenCV calibration failed: {str(exc).strip().splitlines()[-1]}") from None
        rms, K, D, rvecs, tvecs, std_int, _std_ext, per_view = out
        errs = []
        for d, o, r, t in zip(ds, obj, rvecs, tvecs):
            p, _ = cv2.projectPoints(o, r, t, K, D)
            e = np.linalg.norm(as_points2(p) - d.points_px, axis=1)
            errs.append(ImageResidual(d.name, len(e), float(np.sqrt(np.mean(e**2))), float(e.max())))
        return float(rms), K, np.asarray(D, float).ravel(), rvecs, tvecs, np.asarray(std_int, float).ravel(), errs

    rms, K, D, rvecs, tvecs, std, errs = run(used)
    per = np.array([e.rms_px for e in errs])
    thr = max_image_rms_px if max_image_rms_px is not None else max(1.0, 3.0 * float(np.median(per)))
    bad = per > thr
    if np.any(bad) and len(used) - int(bad.sum()) >= min_images:
        for d, e, b in zip(used, errs, bad):
            if b:
                rejected.append((d.name, f"reprojection error {e.rms_px:.2f} px > {thr:.2f} px (outlier)"))
        used = [d for d, b in zip(used, bad) if not b]
        rms, K, D, rvecs, tvecs, std, errs = run(used)
    n_keep = 4 if n_dist == 4 else n_solve
    D = D[:n_keep]
    istd = std[:4 + n_keep].copy()
    if not np.all(np.isfinite(K)) or not np.all(np.isfinite(D)) or K[0, 0] <= 0:
        raise CalibrationError("calibration diverged (non-finite parameters): add images at varied tilts")
    poses = [(np.asarray(r, float).ravel(), np.asarray(t, float).ravel()) for r, t in zip(rvecs, tvecs)]
    labels = distinct_views(poses)
    n_distinct = len(set(labels))
    need_distinct = max(3, int(min_images))
    if n_distinct < need_distinct:
        raise CalibrationError(f"degenerate calibration: only {n_distinct} distinct board "
                               f"view{'s' if n_distinct != 1 else ''} among {len(used)} usable images (near-identical "
                               f"board poses count once; need at least {need_distinct}); {_ADD_VIEWS}")
    why = _degeneracy(used, labels, poses, spec, image_size, K, D, rms, fix_aspect)
    if why is not None:
        raise CalibrationError(why)
    cov = coverage(np.concatenate([d.points_px for d in used]), image_size)
    warnings = []
    if n_distinct < len(used):
        warnings.append(f"{len(used) - n_distinct} of the {len(used)} images repeat another image's board pose "
                        f"(only {n_distinct} distinct views): repeated views add no information")
    missing = [k for k, v in cov["edges"].items() if not v]
    if missing:
        warnings.append(f"no board corners within {int(cov['edge_frac'] * 100)}% of the image's "
                        f"{', '.join(missing)} edge{'s' if len(missing) > 1 else ''}: distortion there is "
                        "extrapolated, and formwork lies there; add images with the board near those edges")
    mc = [k.replace("_", "-") for k, v in cov["corners"].items() if not v]
    if mc:
        warnings.append(f"no board corners in the {', '.join(mc)} corner cell{'s' if len(mc) > 1 else ''} of the frame")
    if cov["cells_fraction"] < 0.7:
        warnings.append(f"corners cover only {cov['cells_fraction'] * 100:.0f}% of the frame's "
                        f"{cov['grid'][0]}x{cov['grid'][1]} cells")
    if len(used) < 10:
        warnings.append(f"only {len(used)} images used: 15-30 at varied tilts give more reliable results")
    if rms > 1.0:
        warnings.append(f"RMS reprojection error {rms:.2f} px is high (expect < 0.5 px): check focus, motion blur, "
                        "and the board's flatness and dimensions")
    from .transfer import transfer_from_value

    cam = Camera(image_size, K, D, intrinsics_std=istd, extra={"rms_reprojection_px": rms},
                 transfer=None if transfer is None else transfer_from_value(transfer))
    poses = tuple((np.asarray(r, float).ravel(), np.asarray(t, float).ravel()) for r, t in zip(rvecs, tvecs))
    return CalibrationResult(cam, rms, tuple(errs), tuple(rejected), cov, tuple(warnings), poses, spec,
                             {"n_dist": n_dist, "fix_aspect": fix_aspect, "distinct_views": n_distinct})


def undistortion_difference_px(cam_a: Camera, cam_b: Camera, step_px: int = 16) -> float:
    """Largest difference between two cameras' undistortion maps over the image, pixels.

    Each camera maps a distorted pixel ``u`` to its undistorted pixel ``K n(u)`` (``n`` the
    normalized coordinates), as ``cv2.undistort`` with the same camera matrix does; the
    maximum over a grid covering the whole frame of ``|K_a n_a(u) - K_b n_b(u)|`` is returned.
    """
    W, H = cam_a.image_size
    gx, gy = np.meshgrid(np.linspace(0, W - 1, W // step_px + 1), np.linspace(0, H - 1, H // step_px + 1))
    u = np.column_stack([gx.ravel(), gy.ravel()])

    def und(c):
        n = c.normalized(u)
        K = c.camera_matrix
        return np.column_stack([K[0, 0] * n[:, 0] + K[0, 1] * n[:, 1] + K[0, 2], K[1, 1] * n[:, 1] + K[1, 2]])

    return float(np.max(np.linalg.norm(und(cam_a) - und(cam_b), axis=1)))


