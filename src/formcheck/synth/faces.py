"""The formwork of one element as 3-D faces: mitred profiles around its outline, box-outs inside its
openings (prisms for polygons, cylinders for circles), each of its own height.

Table frame and units of ``docs/conventions.md`` (mm; z into the table, a point h mm above it has
z = -h). Side i of a contour runs from corner i to corner i + 1; its outward normal points out of
the contour (into the concrete for an opening).
"""

from __future__ import annotations

import numpy as np

from ..camera import Camera
from ..design import Circle, Contour, Design
from ..errors import SceneError
from ..geometry import contour_sides, line_intersection, signed_area
from .face import CYLINDER_KEY, DISC_KEY, SIMPLE_KEY, Face

__all__ = ["DEFAULT_SHADES", "scene_faces", "side_lines_corners", "offset_corners", "is_convex", "circle_polygon"]

#: Grey levels of the formwork faces (sRGB-encoded values, as the camera writes them, of each
#: face under unit light); the renderers convert them to linear light.
DEFAULT_SHADES = {"top": 205.0, "inner": 85.0, "outer": 95.0, "box_top": 190.0, "box_side": 80.0}

_UP = np.array([0.0, 0.0, -1.0])


def side_lines_corners(p, d) -> np.ndarray:
    """Corners of a closed contour from its side lines (a point ``p[i]`` and direction ``d[i]`` of
    side i, shapes (N, 2)): corner i is where sides i - 1 and i meet, shape (N, 2)."""
    n = len(p)
    return np.array([line_intersection(p[i - 1], d[i - 1], p[i], d[i]) for i in range(n)])


def offset_corners(corners, dist_mm) -> np.ndarray:
    """Each side moved outward by ``dist_mm`` (a number, or one per side), mitred corners (N, 2)."""
    c, d, n = contour_sides(corners)
    return side_lines_corners(c + np.asarray(dist_mm, float)[..., None] * n, d)


def is_convex(corners) -> bool:
    """Whether a polygon (N, 2), either orientation, turns the same way at every corner (collinear
    corners allowed)."""
    c = np.asarray(corners, float)
    e = np.roll(c, -1, axis=0) - c
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    eps = 1e-12 * np.max(np.abs(e)) ** 2
    return bool(np.all(cross >= -eps) or np.all(cross <= eps))


def circle_polygon(centre, radius_mm: float, n: int = 96, circumscribed: bool = False) -> np.ndarray:
    """A regular n-gon on a circle, clockwise as seen from the camera (angle from +x toward +y), (n, 2) mm;
    ``circumscribed``: its sides touch the circle (it contains the disc)."""
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = radius_mm / np.cos(np.pi / n) if circumscribed else radius_mm
    return np.column_stack([np.cos(th), np.sin(th)]) * r + np.asarray(centre, float)


def _vertical(C, t: float, a, b, front2, shade: float, kind: str, cover_mm: float, extra=None) -> Face | None:
    """The vertical face from table points ``a`` to ``b`` (mm) up to z = -t, extended upward so that
    in the image it reaches about half of ``cover_mm`` under the top face drawn over it; None when
    its front (``front2``, horizontal) is turned away from the camera centre ``C`` (table mm)."""
    front = np.array([front2[0], front2[1], 0.0])
    if (C - np.array([a[0], a[1], 0.0])) @ front <= 0:
        return None
    Hc = -C[2]
    r = max(np.linalg.norm(C[:2] - a), np.linalg.norm(C[:2] - b))
    w = 0.5 * cover_mm
    e = min(0.5 * (Hc - t), w * (Hc - t) / (r + w))
    v = np.array([[a[0], a[1], 0.0], [b[0], b[1], 0.0], [b[0], b[1], -t - e], [a[0], a[1], -t - e]])
    return Face(v, shade, front, kind, dict(extra or {}))


def _profiles(inner, t: float, C, pw, sh: dict, verticals: list, tops: list) -> None:
    """The outline's profiles (in place): per side its inner and outer vertical faces (if seen)
    and its top face."""
    n_sides = len(inner)
    outer = offset_corners(inner, pw)
    _, _, n = contour_sides(inner)
    for i in range(n_sides):
        j = (i + 1) % n_sides
        for f in (
            _vertical(C, t, inner[i], inner[j], -n[i], sh["inner"], "profile_inner", float(pw[i]), {"side": i}),
            _vertical(C, t, outer[i], outer[j], n[i], sh["outer"], "profile_outer", float(pw[i]), {"side": i}),
        ):
            if f is not None:
                verticals.append(f)
        top = np.array([inner[i], inner[j], outer[j], outer[i]])
        tops.append(Face(np.column_stack([top, np.full(4, -t)]), sh["top"], _UP, "profile_top", {"side": i}))


def _polygon_box(o: Contour, c, t: float, C, sh: dict, verticals: list, tops: list) -> None:
    """A polygonal opening's box-out (in place): a prism of height ``t`` inside its true contour ``c``."""
    _, _, no = contour_sides(c)
    k = len(c)
    if k == 4:
        size = float(min(np.linalg.norm(c[1] - c[0]), np.linalg.norm(c[3] - c[0])))
    else:
        size = float(np.min(np.linalg.norm(np.roll(c, -1, axis=0) - c, axis=1)))
    for i in range(k):
        f = _vertical(C, t, c[i], c[(i + 1) % k], no[i], sh["box_side"], "box_side", size)
        if f is not None:
            verticals.append(f)
    extra = {"opening": o.id} if is_convex(c) else {"opening": o.id, SIMPLE_KEY: True}
    tops.append(Face(np.column_stack([c, np.full(k, -t)]), sh["box_top"], _UP, "box_top", extra))


def _circle_box(o: Circle, centre, diameter_mm: float, t: float, C, sh: dict, verticals: list, tops: list) -> None:
    """A round opening's box-out (in place): an exact cylinder (its wall, if seen, and its top disc)."""
    r = 0.5 * float(diameter_mm)
    c = np.asarray(centre, float)
    bound = circle_polygon(c, r, 96, circumscribed=True)
    dist = float(np.linalg.norm(C[:2] - c))
    if dist > r:  # the camera is outside the cylinder: part of its wall is seen
        Hc = -C[2]
        w = r
        e = min(0.5 * (Hc - t), w * (Hc - t) / (dist + r + w))
        v = np.concatenate(
            [np.column_stack([bound, np.zeros(len(bound))]), np.column_stack([bound, np.full(len(bound), -t - e)])]
        )
        front = np.array([(C[0] - c[0]) / dist, (C[1] - c[1]) / dist, 0.0])  # toward the camera
        verticals.append(
            Face(v, sh["box_side"], front, "box_side", {CYLINDER_KEY: (c, r, 0.0, -t - e, -t), "opening": o.id})
        )
    tops.append(
        Face(
            np.column_stack([bound, np.full(len(bound), -t)]),
            sh["box_top"],
            _UP,
            "box_top",
            {DISC_KEY: (c, r), "opening": o.id},
        )
    )


def scene_faces(
    corners: dict[str, np.ndarray],
    design: Design,
    camera: Camera,
    profile_width_mm=60.0,
    shades: dict | None = None,
    circles: dict | None = None,
) -> list[Face]:
    """The faces of one element's formwork that face the camera, in drawing order.

    The outline gets mitred profiles of height ``design.thickness_mm`` and width
    ``profile_width_mm`` (a number, or one per side) outside the true outline: per side a top face
    (``profile_top``, at z = -thickness, from the inner top edge to the outer top edge), the inner
    face (``profile_inner``, the concrete's boundary; drawn only when the camera is on the
    concrete side of the side's vertical plane, hidden otherwise) and the outer face
    (``profile_outer``; drawn only when the camera is outward of the outer face's plane). Each
    polygonal opening gets a solid box-out inside its true contour (``box_side`` faces and a
    ``box_top``, a simple polygon when not convex), each round one an exact cylinder (one
    ``box_side`` wall face and a disc ``box_top``), of the opening's own height
    (:func:`formcheck.design.edge_height_mm`). Every visible vertical face is extended upward in
    its own plane so far that, in the image, it reaches about half the top face's width under the
    top face (which is drawn after it and covers the extension): along their shared edge the top
    face then blends with the vertical face alone, and the edge lies exactly at its projection,
    whatever the parallax.

    Parameters
    ----------
    corners : dict
        True corners, table mm: ``"outline"`` (N, 2) and each polygonal opening's (K, 2).
    design : Design
    camera : Camera
    profile_width_mm : float or array_like, shape (N,)
    shades : dict, optional
        Overrides :data:`DEFAULT_SHADES` (values are used as given: the caller chooses encoded
        or linear levels).
    circles : dict, optional
        True round openings: ``{id: (centre (2,) mm, diameter mm)}`` (default: as designed).

    Returns
    -------
    list of Face
        Vertical faces, far first; then the top faces, lowest first (profiles before box-outs of
        the same height). Profile faces carry ``extra["side"]``, box-outs ``extra["opening"]``.
    """
    sh = dict(DEFAULT_SHADES)
    sh.update(shades or {})
    t = design.thickness_mm
    C = camera.centre_table_mm
    verticals: list[Face] = []
    tops: list[Face] = []
    inner = corners["outline"]
    pw = np.broadcast_to(np.asarray(profile_width_mm, float), (len(inner),))
    _profiles(inner, t, C, pw, sh, verticals, tops)
    circles = circles or {}
    for o in design.openings:
        to = t if o.thickness_mm is None else float(o.thickness_mm)
        if isinstance(o, Circle):
            centre, dia = circles.get(o.id, (o.center_mm, o.diameter_mm))
            _circle_box(o, centre, dia, to, C, sh, verticals, tops)
        else:
            _polygon_box(o, corners[o.id], to, C, sh, verticals, tops)
    # far vertical faces first: sort by distance from the camera
    verticals.sort(key=lambda f: -np.linalg.norm(f.vertices_mm.mean(axis=0) - C))
    tops.sort(key=lambda f: -float(f.vertices_mm[0, 2]))  # stable: lowest (largest z) first
    return verticals + tops


def check_outline(corners, widths_mm) -> None:
    """Refuse an outline the profiles cannot be mitred around: clockwise, and every side of the
    outer edge (``widths_mm`` outward) running the way of its inner side (a side too short for its
    neighbours' profiles would turn over). Raises SceneError (a ValueError)."""
    c = np.asarray(corners, float)
    if signed_area(c) <= 0:
        raise SceneError("an outline must be clockwise as seen from the camera (positive shoelace sum)")
    outer = offset_corners(c, widths_mm)
    _, d, _ = contour_sides(c)
    e = np.roll(outer, -1, axis=0) - outer
    if np.any(np.einsum("ij,ij->i", e, d) <= 0):
        raise SceneError("a side of the outline is too short for the profiles around it")
