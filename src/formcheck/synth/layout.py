"""Whether the elements of a scene can be drawn as laid out.

The renderers draw each element's faces in a fixed order (vertical faces far first, then the top
faces lowest first), which is right within one element but not between two whose images overlap.
So a scene is refused unless: every outline is clockwise and its profiles can be mitred around it
(:func:`formcheck.synth.faces.check_outline`); every opening lies inside its outline, clear of the
profiles and of the other openings; no two elements' profiles overlap on the table; and no two
elements overlap in the image (their profiles seen with parallax, from the table up to their tops).
Table mm; image px.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..camera import Camera
from ..errors import SceneError
from ..geometry import to_3d
from .faces import check_outline, circle_polygon, offset_corners
from .polygons import polygon_inside, polygons_overlap
from .scene import TrueElement

__all__ = ["check_layout", "element_image_mask", "opening_polygons"]


def opening_polygons(te: TrueElement) -> dict:
    """The true openings of an element as polygons (circles as circumscribed 96-gons), table mm, by id."""
    out = {o.id: np.asarray(te.corners[o.id], float) for o in te.design.contours[1:]}
    for oid, (c, dia) in te.circles.items():
        out[oid] = circle_polygon(c, 0.5 * dia, 96, circumscribed=True)
    return out


def _check_element(te: TrueElement, widths_mm) -> None:
    """One element's outline and openings (SceneError naming the element and the opening)."""
    eid = te.design.panel_id
    try:
        check_outline(te.corners["outline"], widths_mm)
    except SceneError as exc:
        raise SceneError(f"element {eid}: {exc}") from None
    ops = opening_polygons(te)
    for oid, poly in ops.items():
        if not polygon_inside(poly, te.corners["outline"], 1.0):
            raise SceneError(f"element {eid}: opening {oid} does not lie inside the outline (1 mm clear of it)")
    ids = list(ops)
    for i, a in enumerate(ids):
        for b in ids[i + 1 :]:
            if polygons_overlap(ops[a], ops[b], 0.0):
                raise SceneError(f"element {eid}: openings {a} and {b} overlap")


def element_image_mask(te: TrueElement, widths_mm, camera: Camera, dilate_px: int = 3) -> np.ndarray:
    """Where an element's formwork can show in the image: its outer outline projected at the table
    and at its top, and the profiles' outer walls between, dilated (H, W) bool."""
    W, H = camera.image_size
    t = float(max([te.design.thickness_mm] + [o.thickness_mm or 0.0 for o in te.design.openings]))
    outer = offset_corners(te.corners["outline"], widths_mm)
    mask = np.zeros((H, W), np.uint8)
    lo = camera.project(to_3d(outer, 0.0))
    hi = camera.project(to_3d(outer, -t))
    polys = [lo, hi] + [np.array([lo[i], lo[(i + 1) % len(lo)], hi[(i + 1) % len(hi)], hi[i]]) for i in range(len(lo))]
    for p in polys:
        if np.all(np.isfinite(p)):
            pts = np.clip(np.round(p * 4), -(2**28), 2**28).astype(np.int32)  # 2 fractional bits
            cv2.fillPoly(mask, [pts.reshape(-1, 1, 2)], 1, lineType=cv2.LINE_8, shift=2)
    if dilate_px > 0:
        return cv2.dilate(mask, np.ones((2 * dilate_px + 1, 2 * dilate_px + 1), np.uint8)).astype(bool)
    return mask.astype(bool)


def check_layout(elements, widths_mm, camera: Camera) -> None:
    """Refuse a layout the renderers cannot draw (module docstring).

    Parameters
    ----------
    elements : sequence of TrueElement
    widths_mm : sequence of ndarray, shape (N_k,)
        Each element's profile widths per side, mm.
    camera : Camera

    Raises
    ------
    SceneError
        (a ValueError) Naming the element(s) and what is wrong.
    """
    ids = [te.design.panel_id for te in elements]
    if len(set(ids)) != len(ids):
        raise SceneError(f"element ids must be unique, got {ids}")
    for te, w in zip(elements, widths_mm):
        _check_element(te, w)
    if len(elements) < 2:
        return
    outers = [offset_corners(te.corners["outline"], w) for te, w in zip(elements, widths_mm)]
    for i in range(len(elements)):
        for j in range(i + 1, len(elements)):
            if polygons_overlap(outers[i], outers[j], 0.0):
                raise SceneError(f"elements {ids[i]} and {ids[j]}: their profiles overlap on the table")
    masks = [element_image_mask(te, w, camera) for te, w in zip(elements, widths_mm)]
    for i in range(len(elements)):
        for j in range(i + 1, len(elements)):
            if np.any(masks[i] & masks[j]):
                raise SceneError(
                    f"elements {ids[i]} and {ids[j]} overlap in the image (their profiles, seen "
                    "with parallax, come within 6 px): leave more room between them"
                )
