"""Registration: the camera's pose over the table from markers or surveyed points.

Pure functions over arrays. The pose ``T_cam_table`` (``X_cam = R(rvec) X_table + tvec_mm``)
is estimated from *all* reference corners together: ``cv2.solvePnP`` (SQPnP, plus IPPE for
planar sets and the previous pose as a starting guess when there is one), the best start
refined by ``cv2.solvePnPRefineLM``. A single marker seen from above has an ambiguous pose, so
at least ``min_markers`` (default 2) markers and 8 corners that are not all on one line are
required.

Uncertainty: ``pose_cov`` (6 x 6, rvec in rad then tvec in mm) is
``s^2 (J^T J)^-1 + A C_int A^T``: ``J`` the Jacobian of the reprojections with respect to the
pose, ``s^2`` the residual variance per coordinate (``sum r^2 / (2N - 6)``, but at least
``sigma_floor_px^2``), ``C_int = diag(intrinsics_std^2)`` and ``A = (J^T J)^-1 J^T J_int`` the
sensitivity of the pose to the intrinsics (zero when the camera carries no ``intrinsics_std``).

:func:`refine_pose` is what ``inspect --markers`` calls on each image: it never raises for
too few markers, it returns a :class:`PoseResult` with a ``reason``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .camera import Camera, as_points2, as_points3
from .errors import ImageError
from .markers import Markers, aruco_dictionary

__all__ = ["PoseResult", "detect_markers", "refine_marker_corners", "refine_pose", "pose_from_markers", "pose_from_points",
           "pose_covariance", "pose_change"]


@dataclass(frozen=True, eq=False)
class PoseResult:
    """The outcome of a registration.

    Attributes
    ----------
    camera : Camera or None
        The input camera with the new pose and ``pose_cov``; ``None`` when it could not be
        estimated (then ``reason`` says why).
    reason : str or None
        Why there is no pose (too few markers, collinear corners, reprojection too large, ...).
    markers_found : tuple of int
        Ids of the file's markers detected (and used) in the image.
    markers_missing : tuple of int
        Ids of the file's markers not detected.
    markers_rejected : tuple of int
        Detected markers dropped as outliers (their corners did not fit the others').
    rms_px : float or None
        RMS reprojection error of the used corners, pixels.
    max_px : float or None
        Largest reprojection error of a used corner, pixels.
    n_points : int
        Corners or points used.
    moved_mm : float or None
        Distance between the new and the input camera centre, mm (None if the input had no pose).
    moved_deg : float or None
        Rotation angle between the new and the input camera orientation, degrees.
    """

    camera: Camera | None
    reason: str | None = None
    markers_found: tuple[int, ...] = ()
    markers_missing: tuple[int, ...] = ()
    markers_rejected: tuple[int, ...] = ()
    rms_px: float | None = None
    max_px: float | None = None
    n_points: int = 0
    moved_mm: float | None = None
    moved_deg: float | None = None

    @property
    def ok(self) -> bool:
        return self.camera is not None

    def to_dict(self) -> dict:
        """A JSON-ready summary (pose as camera centre and rotation, with 1-sigma values)."""
        d = {"ok": self.ok, "reason": self.reason, "markers_found": list(self.markers_found),
             "markers_missing": list(self.markers_missing), "markers_rejected": list(self.markers_rejected),
             "rms_px": self.rms_px, "max_px": self.max_px, "n_points": self.n_points,
             "moved_mm": self.moved_mm, "moved_deg": self.moved_deg}
        if self.camera is not None:
            c = self.camera
            d["rvec"] = c.rvec.tolist()
            d["tvec_mm"] = c.tvec_mm.tolist()
            d["centre_table_mm"] = c.centre_table_mm.tolist()
            s = centre_std_mm(c)
            d["centre_std_mm"] = None if s is None else s.tolist()
            d["tilt_deg"] = tilt_deg(c)
        return d


def tilt_deg(camera: Camera) -> float:
    """Angle between the optical axis and the table normal, degrees (0: looking straight down)."""
    axis_table = camera.R_cam_table[2]  # optical axis (camera z) in the table frame
    return float(np.degrees(np.arccos(np.clip(axis_table[2], -1.0, 1.0))))


def centre_std_mm(camera: Camera) -> np.ndarray | None:
    """1-sigma uncertainty of the camera centre in the table frame, shape (3,), mm."""
    if camera.pose_cov is None:
        return None
    import cv2

    # C = -R^T t: numeric Jacobian w.r.t. (rvec, tvec)
    p0 = np.concatenate([camera.rvec, camera.tvec_mm])

    def centre(p):
        R, _ = cv2.Rodrigues(p[:3])
        return -R.T @ p[3:]

    c0 = centre(p0)
    J = np.zeros((3, 6))
    for i in range(6):
        h = 1e-7 if i < 3 else 1e-4
        dp = np.zeros(6)
        dp[i] = h
        J[:, i] = (centre(p0 + dp) - c0) / h
    return np.sqrt(np.diag(J @ camera.pose_cov @ J.T))


def pose_change(before: Camera, after: Camera) -> tuple[float, float]:
    """How far the camera centre moved (mm) and the camera rotated (degrees) between two poses."""
    moved = float(np.linalg.norm(after.centre_table_mm - before.centre_table_mm))
    dR = after.R_cam_table @ before.R_cam_table.T
    ang = float(np.degrees(np.arccos(np.clip((np.trace(dR) - 1.0) / 2.0, -1.0, 1.0))))
    return moved, ang


# ------------------------------------------------------------------ detection
def detect_markers(gray: np.ndarray, dictionary: str, *, refine: str = "lines",
                   camera: Camera | None = None) -> dict[int, np.ndarray]:
    """Detect ArUco markers in a greyscale image.

    Parameters
    ----------
    gray : ndarray, shape (H, W) uint8 or uint16
        The detector runs on 8 bits (16-bit data is scaled); the ``"lines"`` refinement uses the
        original values, linearised with the camera's transfer curve.
    dictionary : str
        OpenCV dictionary name.
    refine : {"lines", "subpix", "contour", "none"}
        Corner refinement: ``"lines"`` (default, needs ``camera``) fits the marker's sides with
        :func:`refine_marker_corners`; the others are OpenCV's ``CORNER_REFINE_*``.
    camera : Camera, optional
        For ``"lines"``: the camera's intrinsics and distortion. Without it, ``"subpix"``.

    Returns
    -------
    dict
        id -> corners, shape (4, 2) pixels, OpenCV order. A marker id seen twice is left out
        (it is ambiguous).
    """
    import cv2

    g = np.asarray(gray)
    if g.ndim == 3:
        g = cv2.cvtColor(g, cv2.COLOR_BGR2GRAY)
    orig = g  # refined at its own depth, in linear light
    if g.dtype == np.uint16:
        g = cv2.convertScaleAbs(g, alpha=1.0 / 257.0)
    elif g.dtype != np.uint8:
        g = np.clip(np.rint(g), 0, 255).astype(np.uint8)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = {"subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
                                     "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
                                     "none": cv2.aruco.CORNER_REFINE_NONE,
                                     "lines": cv2.aruco.CORNER_REFINE_SUBPIX}[refine]
    params.cornerRefinementWinSize = 5
    params.cornerRefinementMaxIterations = 100
    params.cornerRefinementMinAccuracy = 0.001
    det = cv2.aruco.ArucoDetector(aruco_dictionary(dictionary), params)
    corners, ids, _rej = det.detectMarkers(g)
    out: dict[int, np.ndarray] = {}
    dup = set()
    if ids is None:
        return out
    for c, i in zip(corners, np.asarray(ids).ravel()):
        i = int(i)
        if i in out:
            dup.add(i)
        out[i] = as_points2(c).reshape(4, 2)
    for i in dup:
        del out[i]
    if refine == "lines" and camera is not None:
        cells = int(aruco_dictionary(dictionary).markerSize) + 2
        for i in list(out):
            r = refine_marker_corners(orig, camera, out[i], cells=cells)
            if r is not None and np.all(np.isfinite(r)) and np.max(np.linalg.norm(r - out[i], axis=1)) < 3.0:
                out[i] = r
    return out


def refine_marker_corners(gray: np.ndarray, camera: Camera, corners_px: np.ndarray, *, cells: int = 7,
                          iterations: int = 2) -> np.ndarray | None:
    """Refine a marker's four outer corners by fitting its straight sides.

    Along each side (its middle 76 %) the black border's edge is located to sub-pixel accuracy
    on many profiles across it, as the crossing of the half level between the black border and
    the white surround, in linear light (the grey values mapped through the camera's transfer
    curve, :mod:`formcheck.transfer`: the blur acts on light, so only there is the half level of
    a symmetric blur unbiased; on sRGB-encoded values it shifts the edge by about half a pixel).
    The edge points are undistorted with the camera, where the marker's sides are straight
    lines; a total-least-squares line is fitted to each side and adjacent lines are intersected,
    and the intersections are distorted back into pixels. Unlike ``cornerSubPix`` (biased at the L-shaped corner of a blurred square by a
    good fraction of a pixel) this is unbiased.

    Parameters
    ----------
    gray : ndarray, shape (H, W) uint8 or uint16 (float: encoded values on the 0..255 scale)
    camera : Camera
        For its intrinsics, distortion and transfer curve (``None``: sRGB for 8-bit data,
        linear for 16-bit, :func:`formcheck.transfer.resolve`).
    corners_px : ndarray, shape (4, 2)
        Detected corners, OpenCV order.
    cells : int
        Cells across the marker including the black border (``markerSize + 2``).

    Returns
    -------
    ndarray, shape (4, 2) or None
        ``None`` when a side has too few usable edge points (too small, low contrast).
    """
    import cv2

    from .transfer import linearize, resolve

    raw = np.asarray(gray)
    if raw.ndim == 3:
        raw = cv2.cvtColor(raw, cv2.COLOR_BGR2GRAY)
    # channel 0: linear light, where the edge is located; channel 1: the encoded values on the
    # 0..255 scale, where the contrast test keeps its meaning (noise is about even there)
    enc = raw.astype(np.float32) * np.float32(255.0 / 65535.0 if raw.dtype == np.uint16 else 1.0)
    g = np.ascontiguousarray(np.dstack([linearize(raw, resolve(camera.transfer, raw.dtype)), enc]))
    c = as_points2(corners_px).reshape(4, 2).copy()
    K, D = camera.camera_matrix, camera.dist_coeffs
    for _ in range(iterations):
        side_px = float(np.mean(np.linalg.norm(np.roll(c, -1, axis=0) - c, axis=1)))
        cell_px = side_px / cells
        R = float(np.clip(0.5 * cell_px, 2.0, 6.0))
        if cell_px < 2.5:
            return None
        offs = np.arange(-R, R + 1e-9, 0.25)
        lines = []
        centre = c.mean(axis=0)
        for k in range(4):
            p0, p1 = c[k], c[(k + 1) % 4]
            d = p1 - p0
            L = np.linalg.norm(d)
            d /= L
            n = np.array([d[1], -d[0]])
            if (p0 - centre) @ n < 0:
                n = -n  # outward
            m = int(max(8, L / 1.5))
            t = np.linspace(0.12, 0.88, m)
            q = p0[None] + (t * L)[:, None] * d[None]
            S = q[:, None, :] + offs[None, :, None] * n[None, None, :]
            both = cv2.remap(g, S[..., 0].astype(np.float32), S[..., 1].astype(np.float32), cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_REPLICATE)
            prof, prof_enc = both[..., 0], both[..., 1]
            lo = prof[:, :3].mean(axis=1)  # inside: the black border
            hi = prof[:, -3:].mean(axis=1)  # outside: the white surround
            contrast = prof_enc[:, -3:].mean(axis=1) - prof_enc[:, :3].mean(axis=1)
            level = 0.5 * (lo + hi)
            # the upward crossing of the half level nearest the side's current position
            above = prof >= level[:, None]
            cross = above[:, 1:] & ~above[:, :-1]
            dist = np.where(cross, np.abs(offs[:-1] + 0.125)[None, :], np.inf)
            i = np.argmin(dist, axis=1)
            good = np.isfinite(dist[np.arange(m), i]) & (contrast >= 15) & (hi > lo)
            if good.sum() < 5:
                return None
            j = np.nonzero(good)[0]
            i = i[good]
            a, b = prof[j, i], prof[j, i + 1]
            f = np.where(b != a, (level[j] - a) / np.where(b != a, b - a, 1.0), 0.5)
            sj = offs[i] + f * (offs[i + 1] - offs[i])
            pts = q[j] + sj[:, None] * n[None, :]
            und = as_points2(cv2.undistortPoints(pts.reshape(-1, 1, 2), K, D, None, None,
                                                 criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)))
            mu = und.mean(axis=0)
            _, _, Vt = np.linalg.svd(und - mu)
            normal = Vt[1]
            res = (und - mu) @ normal
            keep = np.abs(res) <= max(3.0 * np.median(np.abs(res)) * 1.4826, 1e-9)
            if keep.sum() >= 5 and not keep.all():
                mu = und[keep].mean(axis=0)
                _, _, Vt = np.linalg.svd(und[keep] - mu)
                normal = Vt[1]
            lines.append((normal, float(normal @ mu)))
        new = []
        for k in range(4):
            (n1, d1), (n2, d2) = lines[k - 1], lines[k]
            A = np.array([n1, n2])
            if abs(np.linalg.det(A)) < 1e-9:
                return None
            new.append(np.linalg.solve(A, [d1, d2]))
        xy = np.column_stack([np.asarray(new), np.ones(4)])
        px, _ = cv2.projectPoints(xy, np.zeros(3), np.zeros(3), K, D)
        c = as_points2(px)
    return c


# ------------------------------------------------------------------ pose
def _rms(camera: Camera, rvec, tvec, obj, img):
    import cv2

    p, _ = cv2.projectPoints(obj, rvec, tvec, camera.camera_matrix, camera.dist_coeffs)
    e = np.linalg.norm(as_points2(p) - img, axis=1)
    return float(np.sqrt(np.mean(e**2))), e


def pose_covariance(camera: Camera, rvec, tvec_mm, points_table_mm, points_px, *,
                    sigma_floor_px: float = 0.05) -> np.ndarray:
    """Covariance of a pose estimated from correspondences, shape (6, 6) (rvec rad, tvec mm).

    See the module docstring for the model.
    """
    import cv2

    obj = np.ascontiguousarray(as_points3(points_table_mm))
    img = np.ascontiguousarray(as_points2(points_px))
    n_d = len(camera.dist_coeffs)
    p, J = cv2.projectPoints(obj, np.asarray(rvec, float), np.asarray(tvec_mm, float), camera.camera_matrix,
                             camera.dist_coeffs)
    J = np.asarray(J, float)
    Jp = J[:, :6]
    Ji = J[:, 6:10 + n_d]  # fx, fy, cx, cy, d0..: the order of intrinsics_std
    r = (as_points2(p) - img).ravel()
    dof = max(len(r) - 6, 1)
    s2 = max(float(r @ r) / dof, sigma_floor_px**2)
    N = Jp.T @ Jp
    Ninv = np.linalg.pinv(N)
    cov = s2 * Ninv
    if camera.intrinsics_std is not None:
        std = np.zeros(4 + n_d)
        m = min(len(camera.intrinsics_std), 4 + n_d)
        std[:m] = camera.intrinsics_std[:m]
        A = Ninv @ Jp.T @ Ji
        cov = cov + A @ np.diag(std**2) @ A.T
    return 0.5 * (cov + cov.T)


def _solve_pose(camera: Camera, obj: np.ndarray, img: np.ndarray, guess: Camera | None):
    """Best pose over several starts, refined with solvePnPRefineLM: (rvec, tvec, rms, errors)."""
    import cv2

    K, D = camera.camera_matrix, camera.dist_coeffs
    starts = []
    # contiguous copies: OpenCV misreads some strided views (e.g. column slices of one array)
    obj = np.ascontiguousarray(obj, dtype=np.float64)
    img = np.ascontiguousarray(img, dtype=np.float64)
    o32, i32 = obj.reshape(-1, 1, 3).copy(), img.reshape(-1, 1, 2).copy()
    methods = [cv2.SOLVEPNP_SQPNP]
    if np.ptp(obj[:, 2]) < 1e-6 * max(np.ptp(obj[:, :2]), 1.0):
        methods.append(cv2.SOLVEPNP_IPPE)
    for m in methods:
        try:
            ok, r, t = cv2.solvePnP(o32, i32, K, D, flags=m)
        except cv2.error:
            ok = False
        if ok:
            starts.append((np.asarray(r, float).ravel(), np.asarray(t, float).ravel()))
    if guess is not None and guess.has_pose:
        try:
            ok, r, t = cv2.solvePnP(o32, i32, K, D, guess.rvec.copy().reshape(3, 1),
                                    guess.tvec_mm.copy().reshape(3, 1), True, cv2.SOLVEPNP_ITERATIVE)
        except cv2.error:
            ok = False
        if ok:
            starts.append((np.asarray(r, float).ravel(), np.asarray(t, float).ravel()))
    best = None
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 200, 1e-12)
    for r, t in starts:
        r, t = r.reshape(3, 1).copy(), t.reshape(3, 1).copy()
        try:
            r, t = cv2.solvePnPRefineLM(o32, i32, K, D, r, t, criteria=crit)
        except cv2.error:
            pass
        r, t = np.asarray(r, float).ravel(), np.asarray(t, float).ravel()
        # the table must be in front of the camera
        R, _ = cv2.Rodrigues(r)
        if np.any((obj @ R.T + t)[:, 2] <= 0):
            continue
        rms, e = _rms(camera, r, t, obj, img)
        if best is None or rms < best[2]:
            best = (r, t, rms, e)
    return best


def _spread_ok(obj: np.ndarray) -> bool:
    p = obj - obj.mean(axis=0)
    s = np.linalg.svd(p, compute_uv=False)
    return len(s) >= 2 and s[1] > 1e-3 * max(s[0], 1e-12) and s[1] > 1e-6


def _finish(camera: Camera, rvec, tvec, obj, img, sigma_floor_px, found=(), missing=(), rejected=()) -> PoseResult:
    cov = pose_covariance(camera, rvec, tvec, obj, img, sigma_floor_px=sigma_floor_px)
    rms, e = _rms(camera, rvec, tvec, obj, img)
    new = camera.with_pose(rvec, tvec, cov)
    moved = pose_change(camera, new) if camera.has_pose else (None, None)
    return PoseResult(new, None, tuple(found), tuple(missing), tuple(rejected), rms, float(e.max()), len(obj),
                      moved[0], moved[1])


def pose_from_points(camera: Camera, points_px, points_table_mm, *, min_points: int = 4,
                     max_rms_px: float = 3.0, sigma_floor_px: float = 0.05) -> PoseResult:
    """Pose from surveyed reference points (pixel/table pairs).

    Parameters
    ----------
    camera : Camera
        Calibrated camera; a pose it has is used as an extra starting guess and for
        ``moved_mm``/``moved_deg``.
    points_px : array_like, shape (N, 2)
        Pixel positions in the (distorted) image.
    points_table_mm : array_like, shape (N, 3)
        The same points in the table frame, mm.
    min_points : int
        At least this many (and at least 4), not all on one line.
    max_rms_px : float
        A larger RMS reprojection error means the points do not fit: no pose.
    sigma_floor_px : float
        Lower bound of the per-coordinate residual standard deviation used for the covariance.

    Returns
    -------
    PoseResult
        With ``reason`` set (and no camera) when there are too few or collinear points or they
        do not fit; never raises for that.
    """
    img = np.ascontiguousarray(as_points2(points_px))
    obj = np.ascontiguousarray(as_points3(points_table_mm))
    if len(img) != len(obj):
        raise ValueError("points_px and points_table_mm must have the same length")
    need = max(4, int(min_points))
    if len(obj) < need:
        return PoseResult(None, f"only {len(obj)} reference points (need at least {need}, not all on one line)",
                          n_points=len(obj))
    if not _spread_ok(obj):
        return PoseResult(None, "the reference points lie on one line: the pose is undetermined", n_points=len(obj))
    best = _solve_pose(camera, obj, img, camera if camera.has_pose else None)
    if best is None:
        return PoseResult(None, "no pose puts the reference points in front of the camera", n_points=len(obj))
    r, t, rms, e = best
    if rms > max_rms_px:
        return PoseResult(None, f"the reference points do not fit one pose: RMS reprojection error {rms:.2f} px "
                          f"> {max_rms_px:g} px (check pixel/table pairs)", rms_px=rms, max_px=float(e.max()),
                          n_points=len(obj))
    return _finish(camera, r, t, obj, img, sigma_floor_px)


def pose_from_markers(gray: np.ndarray, camera: Camera, markers: Markers, *, min_markers: int = 2,
                      max_rms_px: float = 2.0, outlier_px: float = 1.5, refine: str = "lines",
                      sigma_floor_px: float = 0.05) -> PoseResult:
    """Pose from the markers of ``markers`` detected in an image (see :func:`refine_pose`)."""
    g = np.asarray(gray)
    H, W = g.shape[:2]
    if (W, H) != tuple(camera.image_size):
        raise ImageError(f"image is {W}x{H} but the camera file is for {camera.image_size[0]}x{camera.image_size[1]}")
    need = max(2, int(min_markers))
    seen = detect_markers(g, markers.dictionary, refine=refine, camera=camera)
    found = [i for i in markers.ids if i in seen]
    missing = tuple(i for i in markers.ids if i not in seen)
    if len(found) < need:
        return PoseResult(None, f"{len(found)} of the {len(markers)} markers found (need at least {need}; a single "
                          "marker seen from above gives an ambiguous pose)", tuple(found), missing)
    rejected: list[int] = []
    while True:
        obj = np.concatenate([markers.corners_of(i) for i in found])
        img = np.concatenate([seen[i] for i in found])
        if len(obj) < 8 or not _spread_ok(obj):
            return PoseResult(None, "the markers' corners found lie on one line (or fewer than 8): the pose is "
                              "undetermined", tuple(found), missing, tuple(rejected))
        best = _solve_pose(camera, obj, img, camera if camera.has_pose else None)
        if best is None:
            return PoseResult(None, "no pose puts the markers in front of the camera (wrong markers file?)",
                              tuple(found), missing, tuple(rejected))
        r, t, rms, e = best
        per_marker = np.sqrt(np.mean(e.reshape(-1, 4) ** 2, axis=1))
        worst = int(np.argmax(per_marker))
        if per_marker[worst] > outlier_px and len(found) - 1 >= need:
            rejected.append(found.pop(worst))
            continue
        break
    if rms > max_rms_px:
        return PoseResult(None, f"the markers do not fit one pose: RMS reprojection error {rms:.2f} px > "
                          f"{max_rms_px:g} px (markers moved, or the markers file or camera file is wrong)",
                          tuple(found), missing, tuple(rejected), rms, float(e.max()), len(obj))
    return _finish(camera, r, t, obj, img, sigma_floor_px, found, missing, rejected)


def refine_pose(gray: np.ndarray, camera: Camera, markers: Markers, *, min_markers: int = 2) -> PoseResult:
    """Re-estimate the camera pose from the table markers visible in an image.

    Parameters
    ----------
    gray : ndarray, shape (H, W) uint8 or uint16
        The image (greyscale; BGR is converted). The marker corners are refined in linear light
        with ``camera.transfer`` (:func:`refine_marker_corners`).
    camera : Camera
        Calibrated camera, posed or not; its pose (if any) is the reference for
        ``moved_mm``/``moved_deg`` and a starting guess.
    markers : Markers
        The markers' table coordinates (:func:`formcheck.markers.read_markers`).
    min_markers : int
        Fewer markers found (or fewer than 8 corners, or all on one line) gives no pose.

    Returns
    -------
    PoseResult
        ``camera`` is the input camera with the new pose and ``pose_cov`` (intrinsics and their
        ``intrinsics_std`` unchanged), or ``None`` with a ``reason``. Markers whose corners
        miss the others' pose by more than 1.5 px RMS are dropped (``markers_rejected``) while
        enough remain.

    Raises
    ------
    ImageError
        Only when the image size does not match the camera's.
    """
    return pose_from_markers(gray, camera, markers, min_markers=min_markers)
