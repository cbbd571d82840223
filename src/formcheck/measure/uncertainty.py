"""Uncertainty of the deviations: first-order propagation of the detection's covariance and of the
camera's (calibration and pose) into every reported value, and the coverage factor of U.
"""

from __future__ import annotations

import numpy as np

from ..camera import Camera
from ..design import Circle, Contour, Design, edge_height_mm
from ..detect import Detection
from ..geometry import to_3d
from .deviation import (
    CIRCLE_FIELDS,
    circle_deviation,
    contour_deviation,
    contour_fields,
    extent_sides,
    unmeasured_fields,
)

__all__ = ["K_COVERAGE", "propagate", "jacobian", "deviation_covariance", "contour_layout"]

#: Coverage factor of the expanded uncertainty U = k·σ (about 95 % for a normal distribution).
K_COVERAGE = 2.0


def propagate(f, x, cov_x, rel_step: float = 1e-6, abs_step: float = 1e-6):
    """First-order propagation of a covariance through ``f`` by forward differences (a step of
    ``rel_step`` of each value, at least ``abs_step``: the derivative is off by about a step's worth,
    relative, far below what a covariance needs; central ones cost twice the evaluations).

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
    y, J = jacobian([(f, range(x.size))], x, cov_x, rel_step, abs_step)
    return y, J @ cov_x @ J.T, J


def jacobian(parts, x, cov_x, rel_step: float = 1e-6, abs_step: float = 1e-6):
    """Values and Jacobian of a function made of parts that each depend on a few parameters.

    Parameters
    ----------
    parts : sequence of (callable, sequence of int)
        ``(f_k, cols_k)``: ``f_k(x) -> ndarray (M_k,)`` depends on ``x[cols_k]`` only (a contour's
        deviations on its own line parameters and its element's outline), so only those columns
        are differenced.
    x : ndarray, shape (P,)
    cov_x : ndarray, shape (P, P)
        A parameter with zero variance is not differenced (it contributes nothing).

    Returns
    -------
    y : ndarray, shape (sum M_k,)
    J : ndarray, shape (sum M_k, P)
    """
    x = np.asarray(x, float)
    ys = [np.asarray(f(x), float).ravel() for f, _ in parts]
    J = np.zeros((sum(len(y) for y in ys), x.size))
    r = 0
    for (f, cols), y in zip(parts, ys):
        for k in cols:
            if cov_x[k, k] == 0:
                continue
            h = max(abs(x[k]) * rel_step, abs_step)
            xp = x.copy()
            xp[k] += h
            J[r : r + len(y), k] = (np.asarray(f(xp), float).ravel() - y) / h
        r += len(y)
    return np.concatenate(ys) if ys else np.zeros(0), J


def contour_layout(design: Design) -> dict:
    """The deviations of every contour of an element, by contour id: ``(field names, extents)``
    (:func:`~formcheck.measure.deviation.contour_fields`; circles have
    :data:`~formcheck.measure.deviation.CIRCLE_FIELDS` and no extents)."""
    out = {}
    for c in design.contours:
        ext = extent_sides(c.corners_mm)
        out[c.id] = (contour_fields(c.n_sides, ext, opening=c.is_opening), ext)
    for circle in design.circles:
        out[circle.id] = (CIRCLE_FIELDS, {})
    return out


def _circle_points(x) -> np.ndarray:
    """Four points of a circle ``(cx, cy, diameter)``: its ends along x and y (mm)."""
    cx, cy, dia = x
    r = 0.5 * dia
    return np.array([[cx - r, cy], [cx + r, cy], [cx, cy - r], [cx, cy + r]])


def _circle_of(points) -> np.ndarray:
    """``(cx, cy, diameter)`` back from :func:`_circle_points` (after a change of camera)."""
    p = np.asarray(points, float)
    return np.array([*p.mean(axis=0), 0.5 * (np.linalg.norm(p[1] - p[0]) + np.linalg.norm(p[3] - p[2]))])


def deviation_covariance(design: Design, det: Detection, camera: Camera):
    """Values and covariance of all deviations of an element's measured contours.

    Returns ``(ids, values, cov)`` with, per measured contour id, a slice into the joint vector
    whose fields are :func:`contour_layout`'s. The detection's covariance and the camera's
    (calibration and pose, when the camera file has them) are both propagated, to first order.
    A value that rests on a side not measured (:func:`~formcheck.measure.deviation.unmeasured_fields`)
    is NaN, and so are its variance and covariances.
    """
    meas = {cid: m for cid, m in det.contours.items() if m.ok}
    if "outline" not in meas:
        return {}, np.zeros(0), np.zeros((0, 0))
    layout = contour_layout(design)
    shapes: dict[str, Contour | Circle] = {c.id: c for c in design.contours}
    shapes.update({c.id: c for c in design.circles})
    order = [cid for cid in shapes if cid in meas]
    offs = np.cumsum([0, *(len(meas[cid].x) for cid in order)])
    x = np.concatenate([meas[cid].x for cid in order])
    cov = np.zeros((len(x), len(x)))
    for k, cid in enumerate(order):
        cov[offs[k] : offs[k + 1], offs[k] : offs[k + 1]] = meas[cid].cov_x
    out_d = design.outline.corners_mm

    def one(cid, geom):  # a contour's deviations from its geometry and the outline's
        c = shapes[cid]
        if isinstance(c, Circle):
            g = geom[cid]
            return circle_deviation(g[:2], g[2], c.center_mm, c.diameter_mm, geom["outline"], out_d)
        op = (geom["outline"], out_d) if c.is_opening else (None, None)
        return contour_deviation(geom[cid], c.corners_mm, layout[cid][1], *op)

    def values(geom):  # contour id -> measured corners (N, 2), or a circle's (cx, cy, diameter)
        return np.concatenate([one(cid, geom) for cid in order])

    def geometry_of(xx, cids=order):
        return {
            cid: (
                xx[offs[k] : offs[k + 1]]
                if meas[cid].kind == "circle"
                else meas[cid].corners_from(xx[offs[k] : offs[k + 1]])
            )
            for k, cid in enumerate(order)
            if cid in cids
        }

    # each contour rests on its own parameters and (an opening's position) on the outline's only
    k_out = order.index("outline")
    parts = [
        (
            lambda xx, cid=cid: one(cid, geometry_of(xx, (cid, "outline"))),
            sorted({*range(offs[k], offs[k + 1]), *range(offs[k_out], offs[k_out + 1])}),
        )
        for k, cid in enumerate(order)
    ]
    vals, J = jacobian(parts, x, cov)
    cov_y = J @ cov @ J.T
    # calibration / pose: the same image positions seen through a perturbed camera
    cam_cov = camera.param_cov()
    if cam_cov is not None:
        g0 = geometry_of(x)
        zs = {cid: edge_height_mm(design, shapes[cid]) for cid in order}
        px = {
            cid: camera.project(to_3d(_circle_points(g) if meas[cid].kind == "circle" else g, zs[cid]))
            for cid, g in g0.items()
        }

        def g(theta):
            cam = camera.with_params(theta)
            back = {cid: cam.pixel_to_table(p, zs[cid]) for cid, p in px.items()}
            return values({cid: _circle_of(b) if meas[cid].kind == "circle" else b for cid, b in back.items()})

        _, cov_cam, _ = propagate(g, camera.params(), cam_cov, rel_step=1e-7, abs_step=1e-7)
        cov_y = cov_y + cov_cam
    return _slices_and_mask(order, layout, meas, vals, cov_y)


def _slices_and_mask(order, layout, meas, vals, cov_y):
    """``(ids, values, cov)``: each contour's slice of the joint vector, and the values that rest on
    a side not measured set to NaN, with NaN variance and covariances."""
    ids, pos = {}, 0
    lost = []
    for cid in order:
        n = len(layout[cid][0])
        ids[cid] = slice(pos, pos + n)
        pos += n
        frame = meas["outline"].corner_measured if cid != "outline" else None
        lost.append(unmeasured_fields(layout[cid][0], layout[cid][1], meas[cid].side_measured, frame))
    bad = np.concatenate(lost) if lost else np.zeros(0, bool)
    cov_y = cov_y.copy()
    cov_y[bad, :] = np.nan
    cov_y[:, bad] = np.nan
    return ids, np.where(bad, np.nan, vals), cov_y
