"""Deviations of measured contours from the design (the paper's section 3.5, made exact).

Definitions (``docs/conventions.md``): corners run clockwise from the top left; side i runs
from corner i to corner i+1; normals point out of the contour.

- ``offset_i = (measured side midpoint - design side midpoint) · design outward normal``,
  positive outward;
- ``width deviation = offset_left + offset_right``, ``height deviation = offset_top + offset_bottom``;
- ``orientation deviation = angle(measured side) - angle(design side)``, angles in the table
  frame from +x toward +y, wrapped to (-180°, 180°];
- diagonal deviations: measured minus design length of TL→BR and TR→BL;
- an opening's position: its centre (mean of its corners) in the panel frame (origin at the
  panel's top-left corner, x along its top side), measured minus design.

All functions are pure and vectorised enough to be differentiated numerically
(:func:`propagate`) for the uncertainty of every reported value.
"""

from __future__ import annotations

import numpy as np

from .design import contour_sides

__all__ = [
    "wrap_deg", "side_angles_deg", "deviation_vector", "DEVIATION_FIELDS", "position_in_panel",
    "propagate", "line_intersection",
]

#: Layout of :func:`deviation_vector`.
DEVIATION_FIELDS = (
    "offset_top", "offset_right", "offset_bottom", "offset_left",
    "orientation_top", "orientation_right", "orientation_bottom", "orientation_left",
    "width", "height", "diagonal_1", "diagonal_2",
)


def wrap_deg(a):
    """Wrap angles in degrees to (-180, 180]."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + 180.0, 360.0) - 180.0
    return np.where(w == -180.0, 180.0, w)


def side_angles_deg(corners) -> np.ndarray:
    """Angle of each side (corner i → i+1) from +x toward +y, degrees, shape (N,)."""
    c = np.asarray(corners, float)
    d = np.roll(c, -1, axis=0) - c
    return np.degrees(np.arctan2(d[:, 1], d[:, 0]))


def deviation_vector(measured, design) -> np.ndarray:
    """All deviations of a four-sided contour, in the order of :data:`DEVIATION_FIELDS`.

    Parameters
    ----------
    measured, design : array_like, shape (4, 2)
        Corners in the table frame, mm, clockwise from the top left.

    Returns
    -------
    ndarray, shape (12,)
        Offsets (mm, 4), orientation deviations (deg, 4), width and height deviations (mm),
        diagonal deviations (mm, 2).
    """
    m = np.asarray(measured, float)
    d = np.asarray(design, float)
    _, _, n = contour_sides(d)
    mid_m = 0.5 * (m + np.roll(m, -1, axis=0))
    mid_d = 0.5 * (d + np.roll(d, -1, axis=0))
    offsets = np.einsum("ij,ij->i", mid_m - mid_d, n)
    orient = wrap_deg(side_angles_deg(m) - side_angles_deg(d))
    width = offsets[3] + offsets[1]
    height = offsets[0] + offsets[2]
    diag_m = np.array([np.linalg.norm(m[2] - m[0]), np.linalg.norm(m[3] - m[1])])
    diag_d = np.array([np.linalg.norm(d[2] - d[0]), np.linalg.norm(d[3] - d[1])])
    return np.concatenate([offsets, orient, [width, height], diag_m - diag_d])


def position_in_panel(point, outline) -> np.ndarray:
    """A table point in the panel frame of an outline (origin TL, x along the top side), mm."""
    o = np.asarray(outline, float)
    ex = o[1] - o[0]
    ex = ex / np.linalg.norm(ex)
    ey = np.array([-ex[1], ex[0]])
    rel = np.asarray(point, float) - o[0]
    return np.array([rel @ ex, rel @ ey])


def opening_position_deviation(measured_opening, design_opening, measured_outline, design_outline) -> np.ndarray:
    """(dx, dy) of an opening's centre in the panel frame, measured minus design, mm."""
    pm = position_in_panel(np.mean(measured_opening, axis=0), measured_outline)
    pd = position_in_panel(np.mean(design_opening, axis=0), design_outline)
    return pm - pd


def line_intersection(p1, d1, p2, d2) -> np.ndarray:
    """Intersection of lines ``p1 + s d1`` and ``p2 + t d2`` (2-D)."""
    A = np.array([[d1[0], -d2[0]], [d1[1], -d2[1]]], float)
    s, _ = np.linalg.solve(A, np.asarray(p2, float) - np.asarray(p1, float))
    return np.asarray(p1, float) + s * np.asarray(d1, float)


def propagate(f, x, cov_x, rel_step: float = 1e-6, abs_step: float = 1e-6):
    """First-order propagation of a covariance through ``f`` by central differences.

    Parameters
    ----------
    f : callable
        ``f(x) -> ndarray (M,)``.
    x : ndarray, shape (P,)
    cov_x : ndarray, shape (P, P)

    Returns
    -------
    y : ndarray, shape (M,)
    cov_y : ndarray, shape (M, M)
    J : ndarray, shape (M, P)
    """
    x = np.asarray(x, float)
    y = np.asarray(f(x), float)
    J = np.zeros((y.size, x.size))
    for k in range(x.size):
        h = max(abs(x[k]) * rel_step, abs_step)
        xp = x.copy()
        xm = x.copy()
        xp[k] += h
        xm[k] -= h
        J[:, k] = (np.asarray(f(xp), float) - np.asarray(f(xm), float)) / (2 * h)
    return y, J @ cov_x @ J.T, J
