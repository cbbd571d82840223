"""Synthetic scenes: a formwork with known deviations, and its truth.

A scene is built from a design and chosen deviations. Each side's inner line is moved
outward by its offset and rotated about its (moved) midpoint; the whole element is then placed
on the table by a rigid motion about its centre. The true corners are the intersections of
adjacent true lines; the true deviations follow from them by the definitions in
:mod:`formcheck.measure.deviation`, so truth and measurement share one definition. A round
opening is moved by its shift and its diameter changed, then placed with its element. The faces
drawn are :func:`formcheck.synth.faces.scene_faces`'.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import Camera
from ..design import Circle, Design, Pallet, contour_sides
from ..errors import SceneError
from ..measure.deviation import DEVIATION_FIELDS, deviation_vector, opening_position_deviation
from .face import Face
from .faces import DEFAULT_SHADES, scene_faces, side_lines_corners

__all__ = [
    "Deviations",
    "OpeningDeviation",
    "CircleDeviation",
    "TrueElement",
    "Face",
    "true_contour",
    "true_corners",
    "true_circles",
    "true_element",
    "scene_faces",
    "truth_dict",
    "default_camera",
    "DEFAULT_SHADES",
    "per_side",
]


def per_side(values, n: int, name: str) -> np.ndarray:
    """One value per side of an n-sided contour, shape (n,): ``values`` as given when it has n of
    them, zeros when it is empty or all zero (the default of any contour); else SceneError (a ValueError)."""
    v = tuple(float(x) for x in values)
    if len(v) == n:
        return np.asarray(values, float)
    if not any(v):
        return np.zeros(n)
    raise SceneError(f"{name}: {len(v)} values given for a contour of {n} sides")


@dataclass(frozen=True)
class Deviations:
    """Chosen deviations of an element's outline.

    Attributes
    ----------
    offsets_mm : tuple of float
        Outward move of each side (side i from outline vertex i to vertex i + 1: top, right,
        bottom, left for a rectangle), mm; one per side, or all zero (any length).
    rotations_deg : tuple of float
        Rotation of each side about its midpoint, degrees, from +x toward +y; as ``offsets_mm``.
    placement_mm : tuple of 2 float
        Shift of the whole element on the table, mm.
    placement_deg : float
        Rotation of the whole element about its centre (mean of its outline's corners), degrees.
    """

    offsets_mm: tuple = (0.0, 0.0, 0.0, 0.0)
    rotations_deg: tuple = (0.0, 0.0, 0.0, 0.0)
    placement_mm: tuple[float, float] = (0.0, 0.0)
    placement_deg: float = 0.0

    def sides(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Offsets (mm) and rotations (deg) of an n-sided outline, shapes (n,) (:func:`per_side`)."""
        return per_side(self.offsets_mm, n, "offsets_mm"), per_side(self.rotations_deg, n, "rotations_deg")


@dataclass(frozen=True)
class OpeningDeviation:
    """Deviations of a polygonal opening's box-out, before its element is placed.

    Attributes
    ----------
    shift_mm : (float, float)
        Shift of the box-out, table mm.
    offsets_mm : tuple of float
        Outward move of each side (outward of the opening: into the concrete), mm; one per side
        or all zero.
    rotations_deg : tuple of float
        Rotation of each side about its midpoint, degrees (empty: none).
    """

    shift_mm: tuple[float, float] = (0.0, 0.0)
    offsets_mm: tuple = (0.0, 0.0, 0.0, 0.0)
    rotations_deg: tuple = ()


@dataclass(frozen=True)
class CircleDeviation:
    """Deviations of a round opening's box-out: its centre's shift (table mm) and its diameter's change (mm)."""

    shift_mm: tuple[float, float] = (0.0, 0.0)
    diameter_mm: float = 0.0


@dataclass(frozen=True, eq=False)
class TrueElement:
    """An element as it was built: its design and its true geometry (table mm).

    Attributes
    ----------
    design : Design
    corners : dict of str to ndarray, shape (N, 2)
        True corners of the outline (``"outline"``) and of each polygonal opening.
    circles : dict of str to (ndarray (2,), float)
        True centre and diameter of each round opening, mm.
    deviations : Deviations
    openings : dict
        The openings' deviations (:class:`OpeningDeviation` or :class:`CircleDeviation`) by id.
    """

    design: Design
    corners: dict
    circles: dict
    deviations: Deviations
    openings: dict


def _rot(v, deg):
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    v = np.asarray(v, float)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def true_contour(corners, offsets_mm, rotations_deg) -> np.ndarray:
    """Corners of a contour after moving and rotating its sides (no placement).

    Parameters
    ----------
    corners : array_like, shape (N, 2)
        Design corners, table mm.
    offsets_mm, rotations_deg : array_like, shape (N,)
        Outward move (mm) and rotation about the moved midpoint (deg) of each side.

    Returns
    -------
    ndarray, shape (N, 2)
    """
    c, d, n = contour_sides(corners)
    mid = 0.5 * (c + np.roll(c, -1, axis=0)) + np.asarray(offsets_mm, float)[:, None] * n
    dd = np.array([_rot(d[i], rotations_deg[i]) for i in range(len(c))])
    return side_lines_corners(mid, dd)


def _place(points, centre, shift_mm, deg):
    return _rot(np.asarray(points, float) - centre, deg) + centre + np.asarray(shift_mm, float)


def true_corners(design: Design, dev: Deviations, openings: dict | None = None) -> dict:
    """True corners of the outline and of each polygonal opening, table frame, shape (N, 2) each.

    ``openings`` maps an opening's id to its :class:`OpeningDeviation` (the others: none).
    """
    openings = openings or {}
    centre = design.outline.corners_mm.mean(axis=0)
    offs, rots = dev.sides(design.outline.n_sides)
    out = {
        "outline": _place(
            true_contour(design.outline.corners_mm, offs, rots), centre, dev.placement_mm, dev.placement_deg
        )
    }
    for o in design.contours[1:]:
        od = openings.get(o.id, OpeningDeviation())
        k = o.n_sides
        c = true_contour(
            o.corners_mm,
            per_side(od.offsets_mm, k, f"opening {o.id} offsets_mm"),
            per_side(od.rotations_deg, k, f"opening {o.id} rotations_deg"),
        ) + np.asarray(od.shift_mm, float)
        out[o.id] = _place(c, centre, dev.placement_mm, dev.placement_deg)
    return out


def true_circles(design: Design, dev: Deviations, openings: dict | None = None) -> dict:
    """True centre (table mm, (2,)) and diameter (mm) of each round opening: ``{id: (centre, diameter)}``.

    ``openings`` maps an opening's id to its :class:`CircleDeviation` (the others: none).
    """
    openings = openings or {}
    centre = design.outline.corners_mm.mean(axis=0)
    out = {}
    for o in design.circles:
        cd = openings.get(o.id, CircleDeviation())
        if cd.diameter_mm <= -o.diameter_mm:
            raise SceneError(f"opening {o.id}: a diameter change of {cd.diameter_mm:g} mm leaves no opening")
        c = np.asarray(o.center_mm, float) + np.asarray(cd.shift_mm, float)
        out[o.id] = (
            _place(c[None], centre, dev.placement_mm, dev.placement_deg)[0],
            float(o.diameter_mm + cd.diameter_mm),
        )
    return out


def true_element(design: Design, dev: Deviations = Deviations(), openings: dict | None = None) -> TrueElement:
    """The element as built with these deviations (:func:`true_corners`, :func:`true_circles`).

    Raises SceneError (a ValueError) for an opening's deviation of the wrong kind or of an unknown opening.
    """
    openings = dict(openings or {})
    kinds = {o.id: isinstance(o, Circle) for o in design.openings}
    for oid, od in openings.items():
        if oid not in kinds:
            raise SceneError(f"element {design.panel_id}: no opening {oid!r} to deviate")
        if kinds[oid] != isinstance(od, CircleDeviation):
            raise SceneError(
                f"element {design.panel_id}: opening {oid!r} needs a "
                f"{'CircleDeviation' if kinds[oid] else 'OpeningDeviation'}"
            )
    return TrueElement(design, true_corners(design, dev, openings), true_circles(design, dev, openings), dev, openings)


def truth_dict(
    design: Design, corners: dict[str, np.ndarray], dev: Deviations, openings: dict[str, OpeningDeviation] | None = None
) -> dict:
    """The one-panel truth keys of a four-sided element with four-sided openings: true corners and
    deviations by the definitions (:func:`formcheck.measure.deviation.deviation_vector`), the
    inputs. Any element's truth in the definitions of polygons: :func:`formcheck.synth.truth.element_truth`."""
    vec = deviation_vector(corners["outline"], design.outline.corners_mm)
    d = dict(zip(DEVIATION_FIELDS, vec.tolist()))
    out = {
        "corners_mm": {k: v.tolist() for k, v in corners.items()},
        "width_deviation_mm": d["width"],
        "height_deviation_mm": d["height"],
        "diagonal_deviations_mm": [d["diagonal_1"], d["diagonal_2"]],
        "sides": {
            name: {"offset_mm": d[f"offset_{name}"], "orientation_deviation_deg": d[f"orientation_{name}"]}
            for name in ("top", "right", "bottom", "left")
        },
        "inputs": {
            "offsets_mm": list(dev.offsets_mm),
            "rotations_deg": list(dev.rotations_deg),
            "placement_mm": list(dev.placement_mm),
            "placement_deg": dev.placement_deg,
            "openings": {
                k: {"shift_mm": list(v.shift_mm), "offsets_mm": list(v.offsets_mm)} for k, v in (openings or {}).items()
            },
        },
        "openings": {},
    }
    for o in design.contours[1:]:
        v = deviation_vector(corners[o.id], o.corners_mm)
        pos = opening_position_deviation(corners[o.id], o.corners_mm, corners["outline"], design.outline.corners_mm)
        out["openings"][o.id] = {
            "width_deviation_mm": float(v[8]),
            "height_deviation_mm": float(v[9]),
            "position_deviation_mm": pos.tolist(),
        }
    return out


def _framing(target) -> tuple[float, float, np.ndarray, float]:
    """Width and height (mm, with the profiles' 60 mm each side), centre (2,) and thickness (mm) a
    camera frames: a four-sided element's own (its mean side lengths and corners), else the
    bounding box of every outline and the thickest element."""
    if isinstance(target, Design) and target.outline.n_sides == 4:
        return (
            target.outline.width_mm + 2 * 60,
            target.outline.height_mm + 2 * 60,
            target.outline.corners_mm.mean(axis=0),
            target.thickness_mm,
        )
    elements = target.elements if isinstance(target, Pallet) else (target,)
    pts = np.concatenate([e.outline.corners_mm for e in elements])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (
        float(hi[0] - lo[0]) + 2 * 60,
        float(hi[1] - lo[1]) + 2 * 60,
        0.5 * (lo + hi),
        max(e.thickness_mm for e in elements),
    )


def default_camera(
    design: Design | Pallet,
    image_size=(2592, 1944),
    height_mm: float = 4500.0,
    margin: float = 1.25,
    dist=(0.0, 0.0, 0.0, 0.0, 0.0),
    tilt_deg: tuple[float, float] = (0.0, 0.0),
    offset_mm: tuple[float, float] = (0.0, 0.0),
    roll_deg: float = 0.0,
) -> Camera:
    """A camera looking down at the element's (or the pallet's) centre, framing it with a margin.

    Parameters
    ----------
    design : Design or Pallet
        What to frame: one element, or every element of a pallet (their outlines' bounding box).
    image_size : (width_px, height_px)
    height_mm : float
        Height of the camera centre above the table.
    margin : float
        Field of view over the framed size (>1 leaves a margin); sets the focal length.
    tilt_deg : (about x, about y)
        Off-nadir tilt of the camera, degrees.
    offset_mm : (x, y)
        Shift of the camera centre from above the framed centre, mm.
    """
    W, H = image_size
    w_mm, h_mm, centre, thickness = _framing(design)
    f = min(W / (margin * w_mm), H / (margin * h_mm)) * (height_mm - thickness)
    K = np.array([[f, 0, (W - 1) / 2.0], [0, f, (H - 1) / 2.0], [0, 0, 1.0]])
    # camera axes: x_cam = +x_table, y_cam = +y_table, z_cam = +z_table (looking down into the table)
    R_table_cam = np.eye(3)
    Rt, _ = cv2.Rodrigues(np.radians([tilt_deg[0], tilt_deg[1], roll_deg]))
    R_table_cam = R_table_cam @ Rt
    # aim the optical axis at the panel centre (on the table); the camera sits off to the side when tilted
    axis = R_table_cam[:, 2]
    s = height_mm / axis[2]
    C = np.array([centre[0], centre[1], 0.0]) - s * axis + np.array([offset_mm[0], offset_mm[1], 0.0])
    R_cam_table = R_table_cam.T
    tvec = -R_cam_table @ C
    rvec, _ = cv2.Rodrigues(R_cam_table)
    return Camera((W, H), K, np.asarray(dist, float), rvec.ravel(), tvec)
