"""The camera model: OpenCV pinhole with distortion, posed over the table.

Frames (see ``docs/conventions.md``): the table frame is in millimetres, x along the fixed
steel edge, y across the table (down in the image), z = x × y into the table; the table
surface is z = 0 and a point h mm above it has z = -h. ``T_cam_table`` maps table
coordinates into the camera frame: ``X_cam = R(rvec) @ X_table + tvec_mm``.
Pixels follow OpenCV: the centre of the top-left pixel is (0, 0).

Every array-shape normalisation for OpenCV calls lives in :func:`as_points2` and
:func:`as_points3`, so the rest of the code sees ``(N, 2)`` and ``(N, 3)`` float64 arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from ..imaging.transfer import Transfer

__all__ = ["Camera", "as_points2", "as_points3", "PARAM_NAMES_FIXED", "physical_problem", "MAX_TVEC_MM"]

#: Names of the leading camera parameters, in the order of :meth:`Camera.params`;
#: the distortion coefficients ``d0..dN-1`` follow, then rvec (3) and tvec (3, mm).
PARAM_NAMES_FIXED = ("fx", "fy", "cx", "cy")

_VALID_DIST_LENGTHS = (4, 5, 8, 12, 14)


def as_points2(a) -> np.ndarray:
    """Return any OpenCV-style 2-D point array as ``(N, 2)`` float64.

    Accepts ``(N, 2)``, ``(N, 1, 2)``, ``(1, N, 2)``, ``(2,)`` and ``None`` (as ``(0, 2)``).
    The result is C-contiguous: OpenCV misreads strided views (a column slice) silently.
    """
    if a is None:
        return np.zeros((0, 2))
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(-1, 2))


def as_points3(a) -> np.ndarray:
    """Return any OpenCV-style 3-D point array as ``(N, 3)`` float64."""
    if a is None:
        return np.zeros((0, 3))
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(-1, 3))


def _frozen(a, shape=None) -> np.ndarray:
    arr = np.array(a, dtype=np.float64)
    if shape is not None:
        arr = arr.reshape(shape)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Camera:
    """A calibrated camera, optionally posed over the table.

    Parameters
    ----------
    image_size : tuple of int
        ``(width_px, height_px)`` of the images this calibration is for.
    camera_matrix : ndarray, shape (3, 3)
        Intrinsic matrix K in pixels.
    dist_coeffs : ndarray, shape (N,)
        OpenCV distortion coefficients (k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tx, ty]]]]).
    rvec : ndarray, shape (3,), optional
        Rotation (Rodrigues vector) of ``T_cam_table``; ``None`` for an unposed camera.
    tvec_mm : ndarray, shape (3,), optional
        Translation of ``T_cam_table`` in millimetres.
    intrinsics_std : ndarray, shape (4 + N,), optional
        Standard deviations of (fx, fy, cx, cy, d0..dN-1), as from calibration.
    pose_cov : ndarray, shape (6, 6), optional
        Covariance of (rvec [rad], tvec [mm]) as from registration.
    transfer : Transfer, optional
        The camera's transfer curve (:mod:`formcheck.imaging.transfer`); ``None``: sRGB for 8-bit
        images, linear for 16-bit ones (:func:`formcheck.imaging.transfer.resolve`).
    """

    image_size: tuple[int, int]
    camera_matrix: np.ndarray
    dist_coeffs: np.ndarray
    rvec: np.ndarray | None = None
    tvec_mm: np.ndarray | None = None
    intrinsics_std: np.ndarray | None = None
    pose_cov: np.ndarray | None = None
    extra: dict = field(default_factory=dict)
    transfer: Transfer | None = None

    def __post_init__(self):
        object.__setattr__(self, "image_size", (int(self.image_size[0]), int(self.image_size[1])))
        object.__setattr__(self, "camera_matrix", _frozen(self.camera_matrix, (3, 3)))
        object.__setattr__(self, "dist_coeffs", _frozen(self.dist_coeffs).ravel())
        if (self.rvec is None) != (self.tvec_mm is None):
            raise ValueError("rvec and tvec_mm must both be given or both be None")
        if self.rvec is not None:
            object.__setattr__(self, "rvec", _frozen(self.rvec, (3,)))
            object.__setattr__(self, "tvec_mm", _frozen(self.tvec_mm, (3,)))
        if self.intrinsics_std is not None:
            object.__setattr__(self, "intrinsics_std", _frozen(self.intrinsics_std).ravel())
        if self.pose_cov is not None:
            object.__setattr__(self, "pose_cov", _frozen(self.pose_cov, (6, 6)))

    # ------------------------------------------------------------------ pose
    @property
    def has_pose(self) -> bool:
        return self.rvec is not None

    @property
    def R_cam_table(self) -> np.ndarray:
        """Rotation matrix of ``T_cam_table``, shape (3, 3)."""
        rvec, _ = self.pose()
        R, _ = cv2.Rodrigues(rvec)
        return R

    @property
    def T_cam_table(self) -> np.ndarray:
        """Homogeneous transform table → camera, shape (4, 4), translation in mm."""
        T = np.eye(4)
        T[:3, :3] = self.R_cam_table
        T[:3, 3] = self.tvec_mm
        return T

    @property
    def centre_table_mm(self) -> np.ndarray:
        """Camera centre in the table frame, shape (3,), mm (z < 0: above the table)."""
        return -self.R_cam_table.T @ self.tvec_mm

    def with_pose(self, rvec, tvec_mm, pose_cov=None) -> Camera:
        return replace(
            self, rvec=np.asarray(rvec, float).ravel(), tvec_mm=np.asarray(tvec_mm, float).ravel(), pose_cov=pose_cov
        )

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """``(rvec, tvec_mm)``, or CameraError for an unposed camera."""
        if self.rvec is None or self.tvec_mm is None:
            from .errors import CameraError

            raise CameraError("camera file has no pose (rvec, tvec): register the camera to the table first")
        return self.rvec, self.tvec_mm

    # ------------------------------------------------------------ projection
    def project(self, points_table_mm) -> np.ndarray:
        """Project table points into the image.

        Parameters
        ----------
        points_table_mm : array_like, shape (N, 3)
            Points in the table frame, mm.

        Returns
        -------
        ndarray, shape (N, 2)
            Pixel coordinates (OpenCV convention), distortion included.
        """
        rvec, tvec = self.pose()
        pts = as_points3(points_table_mm)
        if len(pts) == 0:
            return np.zeros((0, 2))
        px, _ = cv2.projectPoints(pts, rvec, tvec, self.camera_matrix, self.dist_coeffs)
        return as_points2(px)

    def normalized(self, points_px) -> np.ndarray:
        """Undistort pixels to normalized image coordinates, shape (N, 2)."""
        px = as_points2(points_px)
        if len(px) == 0:
            return np.zeros((0, 2))
        if not np.any(self.dist_coeffs):
            K = self.camera_matrix
            return np.column_stack(
                [
                    (px[:, 0] - K[0, 2] - K[0, 1] * (px[:, 1] - K[1, 2]) / K[1, 1]) / K[0, 0],
                    (px[:, 1] - K[1, 2]) / K[1, 1],
                ]
            )
        # iterate to convergence: the default 5 iterations leave errors toward the corners
        und = cv2.undistortPoints(
            px.reshape(-1, 1, 2),
            self.camera_matrix,
            self.dist_coeffs,
            None,
            None,
            criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12),
        )
        return as_points2(und)

    def rays_table(self, points_px) -> np.ndarray:
        """Unit ray directions in the table frame for pixels, shape (N, 3)."""
        xy = self.normalized(points_px)
        d_cam = np.column_stack([xy, np.ones(len(xy))])
        d = d_cam @ self.R_cam_table  # R^T d for each row
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def pixel_to_table(self, points_px, z_mm: float = 0.0) -> np.ndarray:
        """Back-project pixels onto the plane ``z = z_mm`` of the table frame.

        Parameters
        ----------
        points_px : array_like, shape (N, 2)
            Pixel coordinates (OpenCV convention, distorted image).
        z_mm : float
            Height of the plane: 0 for the table surface, ``-h`` for h mm above it.

        Returns
        -------
        ndarray, shape (N, 2)
            (x, y) in mm on that plane.
        """
        d = self.rays_table(points_px)
        c = self.centre_table_mm
        s = (z_mm - c[2]) / d[:, 2]
        return c[:2] + s[:, None] * d[:, :2]

    def undistorted(self) -> Camera:
        """The same camera without lens distortion (for an undistorted image)."""
        return replace(self, dist_coeffs=np.zeros(5), intrinsics_std=None)

    def gsd_mm(self, point_table_mm) -> float:
        """Ground sampling distance (mm per pixel) at a table point, shape (3,); infinite where a
        millimetre there images to no pixel distance at all (a pose kilometres away)."""
        p = as_points3(point_table_mm)[0]
        q = self.project(np.array([p, p + [1.0, 0, 0], p + [0, 1.0, 0]]))
        px_per_2mm = float(np.linalg.norm(q[1] - q[0]) + np.linalg.norm(q[2] - q[0]))
        return 2.0 / px_per_2mm if px_per_2mm != 0.0 else float("inf")

    # --------------------------------------------------------- uncertainty
    @property
    def n_params(self) -> int:
        return 4 + len(self.dist_coeffs) + 6

    def param_names(self) -> list[str]:
        return [
            *PARAM_NAMES_FIXED,
            *(f"d{i}" for i in range(len(self.dist_coeffs))),
            "rx",
            "ry",
            "rz",
            "tx_mm",
            "ty_mm",
            "tz_mm",
        ]

    def params(self) -> np.ndarray:
        """All parameters as one vector (fx, fy, cx, cy, d..., rvec, tvec_mm)."""
        rvec, tvec = self.pose()
        K = self.camera_matrix
        return np.concatenate([[K[0, 0], K[1, 1], K[0, 2], K[1, 2]], self.dist_coeffs, rvec, tvec])

    def with_params(self, p) -> Camera:
        """A copy with the parameter vector of :meth:`params` replaced."""
        p = np.asarray(p, dtype=float)
        n = len(self.dist_coeffs)
        K = self.camera_matrix.copy()
        K[0, 0], K[1, 1], K[0, 2], K[1, 2] = p[:4]
        return replace(
            self, camera_matrix=K, dist_coeffs=p[4 : 4 + n], rvec=p[4 + n : 7 + n], tvec_mm=p[7 + n : 10 + n]
        )

    def param_cov(self) -> np.ndarray | None:
        """Covariance of :meth:`params`, or None when the file gives no uncertainty."""
        if self.intrinsics_std is None and self.pose_cov is None:
            return None
        n = len(self.dist_coeffs)
        C = np.zeros((self.n_params, self.n_params))
        if self.intrinsics_std is not None:
            s = np.zeros(4 + n)
            m = min(len(self.intrinsics_std), 4 + n)
            s[:m] = self.intrinsics_std[:m]
            C[: 4 + n, : 4 + n] = np.diag(s**2)
        if self.pose_cov is not None:
            C[4 + n :, 4 + n :] = self.pose_cov
        return C


#: Largest distance between the camera and the table frame's origin a camera file may give, mm.
MAX_TVEC_MM = 100_000.0


def physical_problem(camera: Camera) -> str | None:
    """Why a camera cannot be a real camera looking down at the table, or ``None``.

    Checked (``docs/formats.md``, "Physical ranges"): focal lengths from 0.1 to 100 times the
    larger image side and an aspect ``fy / fx`` from 0.5 to 2; skew at most 0.1 fx; the principal
    point inside the image widened by 10 % of its size on each side; finite distortion
    coefficients; and for a posed camera ``|rvec|`` at most 2π, ``|tvec|`` at most
    :data:`MAX_TVEC_MM`, the camera centre above the table (z < 0) and its optical axis pointing
    toward the table (the table in front of the camera, its upper face toward it).
    """
    W, H = camera.image_size
    K = camera.camera_matrix
    fx, fy, s, cx, cy = K[0, 0], K[1, 1], K[0, 1], K[0, 2], K[1, 2]
    side = max(W, H)
    if not np.all(np.isfinite(K)) or K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0 or K[2, 2] != 1:
        return "camera_matrix must be finite, of the form [[fx, s, cx], [0, fy, cy], [0, 0, 1]]"
    for name, f in (("fx", fx), ("fy", fy)):
        if not 0.1 * side <= f <= 100.0 * side:
            return (
                f"focal length {name} = {f:g} px is outside 0.1 to 100 times the image's larger side "
                f"({0.1 * side:g} to {100.0 * side:g} px for {W}x{H}): is the camera file for this image size?"
            )
    if not 0.5 <= fy / fx <= 2.0:
        return f"focal lengths fx = {fx:g} and fy = {fy:g} px differ by more than a factor 2"
    if abs(s) > 0.1 * fx:
        return f"camera_matrix skew K[0][1] = {s:g} is larger than 0.1 fx"
    if not (-0.1 * W <= cx <= 1.1 * W and -0.1 * H <= cy <= 1.1 * H):
        return (
            f"principal point ({cx:g}, {cy:g}) px lies outside the {W}x{H} image (widened by 10 %): "
            "is the camera file for this image size?"
        )
    if not np.all(np.isfinite(camera.dist_coeffs)):
        return "distortion_coefficients has non-finite values"
    r, t = camera.rvec, camera.tvec_mm
    if r is None or t is None:  # unposed (both or neither, as Camera checks)
        return None
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(t))):
        return "rvec and tvec must be finite"

    def norm(v):  # without overflow for huge values
        m = float(np.max(np.abs(v)))
        return m * float(np.linalg.norm(v / m)) if m > 0 else 0.0

    if norm(r) > 2 * np.pi + 1e-6:
        return f"|rvec| = {norm(r):g} rad is more than 2π: rvec is a rotation vector in radians"
    if norm(t) > MAX_TVEC_MM:
        return (
            f"|tvec| = {norm(t):.3g} mm is more than {MAX_TVEC_MM / 1000:g} m: tvec is in millimetres, "
            "from the camera to the table frame's origin"
        )
    c = camera.centre_table_mm
    if c[2] >= 0:
        return (
            f"the pose puts the camera {c[2]:.0f} mm below the table surface (the camera centre -R(rvec)^T tvec "
            "must have z < 0, above the table): check rvec/tvec"
        )
    axis_z = camera.R_cam_table[2, 2]  # table-frame z of the optical axis: > 0 looks down at the table
    if axis_z <= 0:
        tilt = float(np.degrees(np.arccos(np.clip(axis_z, -1.0, 1.0))))
        return (
            f"the pose looks away from the table (optical axis {tilt:.0f}° from straight down: the table is "
            "behind the camera); a camera looking straight down has rvec near [0, 0, θ], not [π, 0, 0]"
        )
    return None
