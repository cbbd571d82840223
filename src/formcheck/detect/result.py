"""What a detector returns: per contour, a parameter vector with its covariance and the function
that turns it into corners (so uncertainties propagate into every deviation), or the reason it
could not be measured."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry import line_intersection

__all__ = ["SideStats", "ContourMeasurement", "Detection", "lines_to_corners", "circle_from"]


@dataclass(frozen=True)
class SideStats:
    """Evidence behind one measured side.

    Attributes
    ----------
    name : str
    n_points : int
        Edge points used in the fit (inliers).
    fraction_seen : float
        Fraction of the side's length (0..1) where the edge was found and used.
    rms_mm : float
        RMS residual of the inliers about the fitted line, mm.
    straightness_mm : float
        Largest deviation of the (smoothed) edge from its fitted line, mm: a bowed profile.
    reason : str or None
        Why the side could not be measured, if it could not.
    """

    name: str
    n_points: int = 0
    fraction_seen: float = 0.0
    rms_mm: float = float("nan")
    straightness_mm: float = float("nan")
    reason: str | None = None


def lines_to_corners(x, ref_start, ref_dir, ref_normal) -> np.ndarray:
    """Corners from the side lines of an N-sided contour, in band coordinates.

    Side i is the line ``ref_start[i] + a_i·m_i + u·(ref_dir[i] + b_i·m_i)`` where
    ``x = [a_0, b_0, ..., a_(N-1), b_(N-1)]`` and ``m_i = ref_normal[i]``; corner i is the
    intersection of sides i-1 and i. Shapes: x (2N,), refs (N, 2); returns (N, 2).
    """
    x = np.asarray(x, float).reshape(-1, 2)
    p = ref_start + x[:, :1] * ref_normal
    d = ref_dir + x[:, 1:] * ref_normal
    prev = (np.arange(len(x)) - 1) % len(x)  # the previous side of each
    return line_intersection(p[prev], d[prev], p, d)


def circle_from(x) -> tuple[np.ndarray, float]:
    """A round opening's centre (2,) and diameter, mm, from its parameter vector
    ``x = [cx_mm, cy_mm, diameter_mm]`` (``kind="circle"``: table frame, on the plane of its top edge)."""
    x = np.asarray(x, float).ravel()
    if x.shape != (3,):
        raise ValueError(f"a circle's parameters are (cx_mm, cy_mm, diameter_mm), got {x.shape[0]} values")
    return x[:2].copy(), float(x[2])


@dataclass(frozen=True, eq=False)
class ContourMeasurement:
    """One measured contour (outline or opening).

    Attributes
    ----------
    id : str
    reason : str or None
        None when measured; otherwise why not (the corners are then None).
    x, cov_x : ndarray
        Parameters and their covariance (``kind`` says which).
    kind : str
        ``"lines"``: x are (a, b) per side for :func:`lines_to_corners` with ``ref``;
        ``"corners"``: x are the four corners (x0, y0, ..., x3, y3), mm;
        ``"circle"``: x are ``(cx, cy, diameter)``, mm, on the plane of the opening's top edge
        (:func:`circle_from`); a circle has no corners.
    ref : tuple of ndarray or None
        ``(start, dir, normal)`` of the band frames for ``"lines"``.
    sides : tuple of SideStats
    corners_seen : ndarray of bool, shape (N,)
        Whether the edge points reach each corner (shape (0,) for a circle); see also
        :attr:`side_measured` and :attr:`corner_measured`.
    edge_points_px : tuple of ndarray
        Per side (a circle: one array), the image positions (M, 2) of the edge points used (for
        the overlay).
    """

    id: str
    reason: str | None = None
    x: np.ndarray | None = None
    cov_x: np.ndarray | None = None
    kind: str = "corners"
    ref: tuple | None = None
    sides: tuple[SideStats, ...] = ()
    corners_seen: np.ndarray = field(default_factory=lambda: np.ones(4, bool))
    edge_points_px: tuple = ()
    warnings: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.reason is None

    @property
    def side_measured(self) -> np.ndarray:
        """Which sides were measured, shape (N,) bool: a measured contour may have sides that are
        not (hidden, too short: their :class:`SideStats` say why), whose line parameters are then the
        design's (zero), with the variance of a line anywhere within the search, so that their
        neighbours end where they cross it and the uncertainty of that end is in theirs."""
        if self.kind == "circle":
            return np.ones(0, bool)
        if self.kind == "lines" and self.sides:
            return np.array([s.reason is None for s in self.sides])
        n = len(self.sides) if self.x is None else len(self.x) // 2  # corners: all measured together
        return np.ones(n, bool)

    @property
    def corner_measured(self) -> np.ndarray:
        """Which corners were measured, shape (N,) bool: corner i where sides i-1 and i both were."""
        s = self.side_measured
        return s & np.roll(s, 1)

    def corners_from(self, x) -> np.ndarray:
        """Corners (N, 2) in mm for a parameter vector (the measured one or a perturbed one).

        Raises ValueError for a circle (``kind="circle"``), which has none: :func:`circle_from`
        gives its centre and diameter."""
        if self.kind == "circle":
            raise ValueError(
                f"contour {self.id!r} is a circle and has no corners: use circle_from(x) for its centre and diameter"
            )
        if self.kind == "lines":
            if self.ref is None:
                raise ValueError(f"contour {self.id!r} has no band frames")
            return lines_to_corners(x, *self.ref)
        return np.asarray(x, float).reshape(-1, 2)

    @property
    def corners_mm(self) -> np.ndarray | None:
        return None if self.x is None else self.corners_from(self.x)


@dataclass(frozen=True, eq=False)
class Detection:
    """What a detector found.

    Attributes
    ----------
    detector : str
    contours : dict of str to ContourMeasurement
        Keyed by contour id (``"outline"`` and each opening's id).
    reason : str or None
        A global failure (e.g. panel not found); None otherwise.
    diagnostics : dict
        Detector-specific facts for the report and overlay (JSON-serialisable values or arrays).
    """

    detector: str
    contours: dict
    reason: str | None = None
    diagnostics: dict = field(default_factory=dict)
