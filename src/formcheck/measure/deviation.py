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
(:func:`formcheck.measure.uncertainty.propagate`) for the uncertainty of every reported value.
"""

from __future__ import annotations

import numpy as np

from ..design import contour_sides

__all__ = [
    "wrap_deg",
    "deviation_vector",
    "DEVIATION_FIELDS",
    "position_in_panel",
    "opening_position_deviation",
    "extent_sides",
    "contour_fields",
    "unmeasured_fields",
    "contour_deviation",
    "circle_deviation",
    "CIRCLE_FIELDS",
]


#: Layout of :func:`deviation_vector`.
DEVIATION_FIELDS = (
    "offset_top",
    "offset_right",
    "offset_bottom",
    "offset_left",
    "orientation_top",
    "orientation_right",
    "orientation_bottom",
    "orientation_left",
    "width",
    "height",
    "diagonal_1",
    "diagonal_2",
)


def wrap_deg(a):
    """Wrap angles in degrees to (-180, 180]."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + 180.0, 360.0) - 180.0
    return np.where(w == -180.0, 180.0, w)


_NEXT = np.array([1, 2, 3, 0])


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
    _, dd, n = contour_sides(d)
    dm = m[_NEXT] - m
    offsets = ((0.5 * (m + m[_NEXT]) - 0.5 * (d + d[_NEXT])) * n).sum(axis=1)
    orient = wrap_deg(np.degrees(np.arctan2(dm[:, 1], dm[:, 0]) - np.arctan2(dd[:, 1], dd[:, 0])))
    diag_m = np.hypot(*(m[[2, 3]] - m[[0, 1]]).T)
    diag_d = np.hypot(*(d[[2, 3]] - d[[0, 1]]).T)
    return np.concatenate([offsets, orient, [offsets[3] + offsets[1], offsets[0] + offsets[2]], diag_m - diag_d])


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


# ----------------------------------------------------------------- polygons and circles
def extent_sides(corners, max_angle_deg: float = 5.0) -> dict:
    """The sides that bound a contour's extent along each of its own axes.

    The axes are the element frame's (``x`` along side 0, ``y`` at +90° to it: down the table for a
    panel whose side 0 is its top). Along ``x`` the extent lies between the side whose outward
    normal is ``+x`` farthest along ``x`` and the side whose normal is ``-x`` farthest back; likewise
    along ``y``. Returns ``{"x": (i_plus, i_minus, nominal_mm), "y": ...}`` for the axes that have
    such sides (a rectangle has both: x between its right and left sides, its width; y between
    bottom and top, its height). Its deviation is the sum of the two sides' offsets.
    """
    c, d, n = contour_sides(corners)
    mid = 0.5 * (c + np.roll(c, -1, axis=0))
    ex = d[0]
    axes = {"x": ex, "y": np.array([-ex[1], ex[0]])}
    cos = np.cos(np.radians(max_angle_deg))
    out = {}
    for name, e in axes.items():
        pos = mid @ e
        plus = [i for i in range(len(c)) if n[i] @ e >= cos]
        minus = [i for i in range(len(c)) if n[i] @ e <= -cos]
        if plus and minus:
            ip = max(plus, key=lambda i: pos[i])
            im = min(minus, key=lambda i: pos[i])
            out[name] = (ip, im, float(pos[ip] - pos[im]))
    return out


def contour_fields(n_sides: int, extents: dict, *, opening: bool) -> tuple[str, ...]:
    """Names of a polygonal contour's deviations, in the order of :func:`contour_deviation`:
    ``offset_<i>`` and ``orientation_<i>`` per side, ``extent_x``/``extent_y`` where defined,
    ``diagonal_1``/``diagonal_2`` for four sides, and ``position_x``/``position_y`` (the centre in
    the element frame) for an opening."""
    f = [f"offset_{i}" for i in range(n_sides)] + [f"orientation_{i}" for i in range(n_sides)]
    f += [f"extent_{a}" for a in ("x", "y") if a in extents]
    if n_sides == 4:
        f += ["diagonal_1", "diagonal_2"]
    if opening:
        f += ["position_x", "position_y"]
    return tuple(f)


def unmeasured_fields(fields, extents: dict, side_measured, outline_corner_measured=None) -> np.ndarray:
    """Which of a contour's deviations (:func:`contour_fields`, or a circle's
    :data:`CIRCLE_FIELDS`) rest on a side that was not measured, shape (len(fields),) bool.

    A side's offset and orientation need the side; an extent needs both its sides; a diagonal
    needs its two corners (a corner: both sides that meet there); an opening's position needs all
    its corners and the element frame, which is outline corners 0 and 1 (origin and side 0).

    Parameters
    ----------
    fields : sequence of str
    extents : dict
        :func:`extent_sides` of the design.
    side_measured : array_like of bool, shape (N,)
        The contour's sides (empty for a circle).
    outline_corner_measured : array_like of bool, shape (M,), optional
        The element outline's corners, for an opening's position.
    """
    s = np.asarray(side_measured, bool)
    c = s & np.roll(s, 1) if s.size else s
    frame = True if outline_corner_measured is None else bool(np.all(np.asarray(outline_corner_measured)[:2]))
    ok = {}
    for i in range(s.size):
        ok[f"offset_{i}"] = ok[f"orientation_{i}"] = bool(s[i])
    for a, e in extents.items():
        ok[f"extent_{a}"] = bool(s[e[0]] and s[e[1]])
    if s.size == 4:
        ok["diagonal_1"], ok["diagonal_2"] = bool(c[0] and c[2]), bool(c[1] and c[3])
    ok["position_x"] = ok["position_y"] = frame and bool(np.all(c))
    return np.array([not ok.get(f, True) for f in fields], bool)


def contour_deviation(measured, design, extents: dict, outline_measured=None, outline_design=None) -> np.ndarray:
    """A polygonal contour's deviations (:func:`contour_fields`), measured minus design.

    Parameters
    ----------
    measured, design : array_like, shape (N, 2)
        Corners, table frame, mm, in the same order.
    extents : dict
        :func:`extent_sides` of the design.
    outline_measured, outline_design : array_like, shape (M, 2), optional
        The element's outline, for an opening's position in the element frame (origin at outline
        vertex 0, x along side 0: measured in the measured frame, as a plant dimensions it from
        the element's reference edges).

    Returns
    -------
    ndarray
        Offsets (mm) and orientations (deg) per side, extents (mm), diagonals (mm), position (mm).
    """
    m = np.asarray(measured, float)
    d = np.asarray(design, float)
    nxt = (np.arange(len(m)) + 1) % len(m)  # the next corner of each
    _, dd, n = contour_sides(d)
    dm = m[nxt] - m
    offsets = ((0.5 * (m + m[nxt]) - 0.5 * (d + d[nxt])) * n).sum(axis=1)
    orient = wrap_deg(np.degrees(np.arctan2(dm[:, 1], dm[:, 0]) - np.arctan2(dd[:, 1], dd[:, 0])))
    out = [offsets, orient, [offsets[e[0]] + offsets[e[1]] for a, e in extents.items() if a in ("x", "y")]]
    if len(m) == 4:
        out.append(np.hypot(*(m[[2, 3]] - m[[0, 1]]).T) - np.hypot(*(d[[2, 3]] - d[[0, 1]]).T))
    if outline_measured is not None:
        out.append(opening_position_deviation(m, d, outline_measured, outline_design))
    return np.concatenate([np.asarray(o, float).ravel() for o in out])


#: Deviations of a round opening, in the order of :func:`circle_deviation`.
CIRCLE_FIELDS = ("diameter", "position_x", "position_y")


def circle_deviation(
    measured_centre, measured_diameter, design_centre, design_diameter, outline_measured, outline_design
) -> np.ndarray:
    """A round opening's diameter and centre (in the element frame) deviations, mm (:data:`CIRCLE_FIELDS`)."""
    pm = position_in_panel(measured_centre, outline_measured)
    pd = position_in_panel(design_centre, outline_design)
    return np.array([float(measured_diameter) - float(design_diameter), *(pm - pd)])
