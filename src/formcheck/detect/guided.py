"""Model-guided sub-pixel edge measurement (formcheck's default detector).

How it works (``docs/detector.md`` explains the choices):

1. **Bands.** For every side of every contour, the design and the camera model predict where
   the side's inner top edge (z = -thickness) must appear. The image is sampled through the
   camera model (lens distortion included) on a grid of table points ``A + u·d + v·m`` on the
   plane z = -thickness, ``u`` along the side, ``v`` across it toward the formwork: the band
   is a rectified strip in table millimetres, so a found edge position is already a table
   coordinate.
2. **Cross-section** (:mod:`formcheck.detect.crosssection`; the panel may stand centimetres off its
   design position, a side may be rotated by a few degrees): each side's band is sampled in log
   linear light on the top plane and on the table; every straight line in either proposes the
   inner top edge (as that edge, its foot or the outer top edge), and the proposal that explains
   most of the profile's edges wins, with the profile width shared by all sides. Priors
   (placement, size) may confirm a choice, never make it: a side they would decide is ambiguous.
3. **Roles**: the side is measured on its inner top edge (averaged with the outer top edge less
   the width where both are clean), else the outer edge, else the foot; the roles must agree
   with each other, and the top edge with the foot gives the profile height.
4. **Fine measurement**: one profile every third pixel along the side, sampled every pixel
   (bicubic, from the Gaussian-smoothed gradient of linear light, σ = 0.7 px) in a narrow
   window around the coarse line, then again around the first fit; the peak of the signed
   derivative is refined by a parabola through the logs of the three samples around it (exact
   for a Gaussian-blurred step).
5. **Robust fit**: a Tukey-weighted line fit, started from the line through the majority of the
   points, rejects what crosses the band (rebar ends, magnets, stains, shadow borders, an
   occluder's edge); a long stretch standing steadily off the line (a bent, split or displaced
   profile) is reported instead of dropped. The inliers' residuals give the line's covariance
   (inflated for their correlation along the side), its RMS, and the straightness.
6. Corners are the intersections of adjacent lines (:func:`formcheck.detect.lines_to_corners`).
7. Round openings, after the polygonal contours: centre and diameter of the box-out's top edge,
   fitted as a circle on its plane (:mod:`formcheck.detect.circle`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..camera import Camera
from ..design import Contour, Design, edge_height_mm
from ..geometry import opposite_sides
from ..imaging.transfer import resolve
from . import width as _width
from .bands import contour_bands, sample_side
from .coarse import gather
from .crosssection import choose_all
from .foreign import foreign_edges
from .guided_plan import MAX_GSD_MM, GuidedPlan, plan, plan_parsed
from .params import GuidedParams, parse_params
from .result import ContourMeasurement, Detection, SideStats
from .side import ambiguity, measure_side
from .subpixel import FineImage, fine_halfwidth_mm, fit_ahead

__all__ = ["detect", "plan", "GuidedPlan", "GuidedParams", "MAX_GSD_MM"]


def detect(
    gray: np.ndarray,
    camera: Camera,
    design: Design,
    plan: GuidedPlan | None = None,
    ready: Callable[[int], None] | None = None,
    **params,
) -> Detection:
    """Measure every contour of the design with guided edge measurement.

    Parameters
    ----------
    gray : ndarray, shape (H, W), uint8 or uint16
        The original image (not undistorted: the camera model handles distortion), encoded
        with the camera's transfer curve (``camera.transfer``; sRGB for 8-bit by default).
    camera : Camera
        Posed camera for this image.
    design : Design
    plan : GuidedPlan, optional
        :func:`plan`'s for this camera, design and parameters (made here when not given).
    ready : callable, optional
        For an image still being decoded from the top (:class:`formcheck.files.ImageReading`):
        ``ready(n)`` returns once rows ``0 .. n - 1`` of ``gray`` hold their final values (or
        raises). The outline's coarse bands are then sampled as their rows arrive, the others once
        all rows have. None: every row is final.
    **params
        Fields of :class:`GuidedParams`.

    Returns
    -------
    Detection
    """
    t_start = time.perf_counter()
    p = parse_params(GuidedParams, params, "guided")
    if plan is None:
        plan = plan_parsed(camera, design, p)
    elif plan.camera is not camera or plan.design is not design or plan.params != p:
        raise ValueError("detect: the plan was made for another camera, design or parameters")
    tr = resolve(camera.transfer, gray.dtype)
    gsd = plan.gsd
    diag: dict = {"gsd_mm": gsd, "transfer": tr.to_dict()}
    if gsd > MAX_GSD_MM:
        why = (
            f"the image is too coarse to measure the formwork: {gsd:.1f} mm per pixel at the profile tops "
            f"(at most {MAX_GSD_MM:g}; a profile's edges must be pixels apart)"
        )
        return Detection("guided", {}, reason=why, diagnostics=diag)
    cs = _coarse_stage(FineImage(gray, tr, camera, {}, ready), plan, p, diag, ready)
    if isinstance(cs, str):
        return Detection("guided", {}, reason=cs, diagnostics=diag)
    t_coarse = time.perf_counter()
    contours = {}
    diag["sides"] = {}
    gsd_foot = plan.gsd_foot
    for c in design.contours:
        contours[c.id] = _measure_contour(
            cs.img,
            c,
            cs.bands[c.id],
            cs.sections[c.id],
            cs.faces[c.id],
            cs.z[c.id],
            gsd,
            gsd_foot,
            cs.fine_width if c.id == "outline" else None,
            p,
            diag,
        )
    if all(sd.get("edges_used") is None for sd in diag["sides"]["outline"].values()):
        return Detection(
            "guided",
            {},
            reason="panel not found: no formwork edge measured on any side within "
            f"±{p.coarse_search_mm:g} mm of the design position",
            diagnostics=diag,
        )
    contours.update(_measure_circles(cs.img, design, p))
    pols = {sd.get("polarity") for sd in diag["sides"].get("outline", {}).values()} - {None}
    diag["polarity"] = pols.pop() if len(pols) == 1 else ("mixed" if pols else None)
    diag["timings_s"] = {"coarse search": t_coarse - t_start, "fine measurement + fits": time.perf_counter() - t_coarse}
    return Detection("guided", contours, diagnostics=diag)


def _measure_circles(img: FineImage, design: Design, p: GuidedParams) -> dict:
    """The round openings, by id: centre and diameter on the plane of their own top edge."""
    if not design.circles:
        return {}
    # lazy: the circle stage brings SciPy's optimize and ndimage (about 0.3 s to import), which a
    # design without round openings, and the CLI's start-up, do not need
    from .circle import measure_circle

    out = {}
    for circ in design.circles:
        zc = edge_height_mm(design, circ)
        others = tuple(o for o in design.circles if o is not circ)
        out[circ.id] = measure_circle(img, circ, zc, img.camera.gsd_mm([*circ.center_mm, zc]), p, others=others)
    return out


@dataclass(frozen=True)
class _Coarse:
    """What the coarse stage found, by contour id: bands, faces (parallax, width px), planes z (mm),
    the chosen sections; and the profile width measured finely (mm, std mm, sides, whether the design
    states it or the fine fits confirmed it) or None."""

    img: FineImage
    bands: dict
    faces: dict
    z: dict
    sections: dict
    fine_width: tuple | None


def _coarse_stage(img: FineImage, plan: GuidedPlan, p: GuidedParams, diag: dict, ready=None) -> _Coarse | str:
    """Sample every side's bands, find their lines, identify each side's cross-section with the
    profile width (the design's, else learned, then measured finely): a :class:`_Coarse`, or why the
    panel is not found. ``ready``: :func:`detect`'s."""
    design, gsd = plan.design, plan.gsd
    width_design = getattr(design, "profile_width_mm", None)
    z_of, bands_of, faces = plan.z, plan.bands, plan.faces
    # widths tried: the design's (within a few mm), else the parameters' range
    w_range = (
        (max(5.0, width_design - 5.0), width_design + 5.0)
        if width_design
        else (p.min_profile_width_mm, p.max_profile_width_mm)
    )
    kw: dict[str, Any] = dict(
        search_mm=p.coarse_search_mm, min_contrast=p.min_contrast, width_range_mm=w_range, strip_mm=p.strip_mm
    )

    def evidence_of(cid, near=None):
        return _evidence(img, plan.grids[cid], faces[cid], gsd, p, kw, near)

    def ahead(k: int, ev) -> None:  # the first side's likely fits, while the other sides' rows decode
        _fits_ahead(img, bands_of["outline"][k], z_of["outline"], gsd, plan.gsd_foot, ev, p)

    evidence = {"outline": _evidence(img, plan.grids["outline"], faces["outline"], gsd, p, kw, None, ready, ahead)}
    if ready is not None:  # all that follows may read any row
        ready(img.gray.shape[0])
    width, width_src, tol = (float(width_design), "design", 2.0) if width_design else (None, None, 3.0)
    pairs = {c.id: opposite_sides(c.corners_mm) for c in design.contours}
    learned = fine_width = None
    confirmed = bool(width_design)  # a width the design states, or one the fine fits confirmed
    if width is None:
        got = _width.learn_width(
            img, evidence["outline"], bands_of["outline"], pairs["outline"], z_of["outline"], gsd, tol, kw, p
        )
        width, learned, fine_width, confirmed = got.width, got.sections, got.fine, got.confirmed
        width_src = (
            None
            if width is None
            else "learned from the sides where both top edges are seen"
            + ("" if got.confirmed else ", not confirmed by the fine fits (the coarse ranking's best)")
        )
    sections = {"outline": learned} if learned is not None else choose_all(evidence, pairs, width, tol, kw)
    diag["profile_width_mm"] = width
    diag["profile_width_source"] = width_src
    if all(sec.line is None for sec in sections["outline"]):
        return (
            f"panel not found: no formwork edge along any side within ±{p.coarse_search_mm:g} mm of the design position"
        )
    if learned is None:  # the learned width's sections were measured finely as they were chosen
        fine_width = _width.fine_width(img, bands_of["outline"], sections["outline"], z_of["outline"], gsd, p)
    if fine_width is not None and (width is None or abs(fine_width[0] - width) > _width.SAME_WIDTH_MM):
        # the coarse width was a few millimetres off: choose again with the measured one
        width, tol = fine_width[0], 2.0
        sections = choose_all(evidence, pairs, width, tol, kw)
        diag["profile_width_mm"] = width
    # the box-outs, of the same profile stock (docs/detector.md), chosen with the outline's width: only
    # the widths that count as it are scored
    rest = {c.id: evidence_of(c.id, None if width is None else (width, tol)) for c in design.contours if c.is_opening}
    sections.update(choose_all(rest, pairs, width, tol, kw, _outline_edges(img, plan, sections["outline"], width)))
    diag["profile_width_fine"] = (
        None if fine_width is None else {"width_mm": fine_width[0], "std_mm": fine_width[1], "sides": fine_width[2]}
    )
    if width_design and (fine_width is None or abs(fine_width[0] - width_design) <= _width.SAME_WIDTH_MM):
        # as designed, a rolled profile's width to a few tenths: the fine fits, which measure it on a
        # few sides with their own errors, only check it (and replace it where it is clearly off)
        n = 1 if fine_width is None else fine_width[2]
        fine_width = (float(width_design), _width.ROLLED_WIDTH_STD_MM, n)
    if fine_width is not None:
        fine_width = (*fine_width[:3], confirmed)
    return _Coarse(img, bands_of, faces, z_of, sections, fine_width)


def _outline_edges(img: FineImage, plan: GuidedPlan, outline: list, width) -> dict:
    """Where the outline's chosen edges appear in each box-out side's band
    (:func:`formcheck.detect.foreign.foreign_edges`): by opening id, per side, ``(edges, length)``."""
    names = plan.design.outline.side_names
    z, faces = plan.z["outline"], plan.faces["outline"]
    # an outline side in doubt says nothing of where its edges are
    src = [
        (f"the outline's {names[k]} side", b, sec.line, z, faces[k][0] is not None, width)
        for k, (b, sec) in enumerate(zip(plan.bands["outline"], outline))
        if sec.line is not None and ambiguity(sec, plan.params) is None
    ]
    C = img.camera.centre_table_mm
    return {
        c.id: [(foreign_edges(b, plan.z[c.id], src, C, 0.5 * b.length), b.length) for b in plan.bands[c.id]]
        for c in plan.design.contours
        if c.is_opening
    }


def _evidence(img: FineImage, grids: list, faces: list, gsd: float, p, kw: dict, near, ready=None, ahead=None):
    """The coarse evidence of a contour's sides (:func:`formcheck.detect.coarse.gather` on their bands,
    sampled on their grids, :class:`~formcheck.detect.bands.SideGrid`); ``near``: the width (mm) and
    tolerance they are chosen with, when known (only the widths that count as it are scored).
    ``ready`` (:func:`detect`'s): the sides are taken in the order their grids' last rows decode,
    each once they have; ``ahead(k, evidence)`` is called with the first one's, while the next ones'
    rows decode."""
    rows = [g.rows_read() for g in grids] if ready is not None else []
    order = sorted(range(len(grids)), key=lambda k: rows[k]) if ready is not None else range(len(grids))
    out: list = [None] * len(grids)
    for i, k in enumerate(order):
        if ready is not None:
            if i == 1 and ahead is not None:
                ahead(order[0], out[order[0]])
            ready(rows[k])
        out[k] = gather(
            sample_side(img.gray, img.tr, grids[k]),
            max_angle_deg=p.max_angle_deg,
            min_support=0.8 * p.min_fraction_seen,
            parallax_mm=faces[k][0],
            min_face_mm=fine_halfwidth_mm(gsd, p) + 2.0 * gsd,
            near=near,
            **kw,
        )
    return out


def _fits_ahead(img: FineImage, band, z, gsd, gsd_foot, ev, p) -> None:
    """The fine fits a side's best proposal (by its edges, with its best width) will likely ask for,
    made ahead (:func:`~formcheck.detect.subpixel.fit_ahead`): its inner top edge, its foot and its
    outer top edge, where the coarse search saw them. A guess: the fits the measurement asks for are
    the same, taken or made, whatever it is."""
    if ev.reason is not None or not ev.proposals:
        return
    best = max(ev.proposals, key=lambda q: q.base + (float(np.max(q.outer_weight)) if len(q.outer_weight) else 0.0))
    for role, zr, g in (("top", z, gsd), ("foot", 0.0, gsd_foot)):
        c = best.contrast.get(role, 0.0)
        if np.isfinite(c) and abs(c) >= p.min_contrast:
            fit_ahead(img, band, zr, g, best.line, 1 if c > 0 else -1, p)
    if len(best.widths):
        k = int(np.argmax(best.outer_weight))
        c = float(best.outer[k])
        if np.isfinite(c) and abs(c) >= p.min_contrast:
            fit_ahead(img, band, z, gsd, best.line.shifted(float(best.widths[k])), 1 if c > 0 else -1, p)


def _measure_contour(img, c: Contour, bands, sections, faces, z, gsd, gsd_foot, width, p, diag):
    """Fine measurement and line fits of one contour's sides."""
    names = c.side_names
    n = len(bands)
    label = "panel" if c.id == "outline" else f"opening {c.id}"
    x = np.zeros(2 * n)
    cov = np.zeros((2 * n, 2 * n))
    sides: list[SideStats] = []
    pts_px: list[np.ndarray] = []
    reasons: list[str] = []
    warnings: list[str] = []
    notes: list[str] = []
    seen_ends = np.zeros((n, 2), bool)
    side_diag = {}
    for i, band in enumerate(bands):
        name = names[i] if c.id == "outline" else f"{c.id} {names[i]}"
        res = measure_side(img, band, sections[i], faces[i], z, gsd, gsd_foot, width, p)
        side_diag[names[i]] = res.diag
        if res.reason is not None:
            why = f"side {name}: {res.reason}"
            reasons.append(why)
            sides.append(SideStats(names[i], **({} if res.stats is None else res.stats), reason=why))
            pts_px.append(np.zeros((0, 2)))
            continue
        if res.stats is None or res.beta is None or res.cov is None or res.points_px is None:
            raise RuntimeError(f"side {name}: measured without its line")  # a bug: measure_side says why
        sides.append(SideStats(names[i], **res.stats))
        seen_ends[i] = res.seen_ends
        x[2 * i : 2 * i + 2] = res.beta
        cov[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = res.cov
        pts_px.append(res.points_px)
        notes.extend(f"side {name}: {w}" for w in res.notes)
    diag["sides"][c.id] = side_diag
    # the estimator's bias does not average out along a side, and may push every side the same
    # way (blur asymmetry): a systematic floor on the offsets, fully correlated between sides
    measured = np.array([s.reason is None for s in sides])
    a_idx = np.arange(0, 2 * n, 2)[measured]
    cov[np.ix_(a_idx, a_idx)] += (p.systematic_px * gsd) ** 2
    # a side not measured stands on its design line, anywhere within the search as far as the image
    # tells: its neighbours end where they cross it, which moves a rotated neighbour's middle a little
    for k in (int(j) for j in np.nonzero(~measured)[0]):
        cov[2 * k, 2 * k] = p.coarse_search_mm**2 / 3.0
        cov[2 * k + 1, 2 * k + 1] = np.tan(np.radians(p.max_angle_deg)) ** 2 / 3.0
    corners_seen = np.array([seen_ends[i - 1, 1] and seen_ends[i, 0] for i in range(n)])
    for i in (int(k) for k in np.nonzero(~corners_seen & measured & np.roll(measured, 1))[0]):
        warnings.append(f"{label} corner {c.corner_names[i]} not seen: its position is extrapolated from the sides")
    diag.setdefault("notes", []).extend(notes)
    if reasons and measured.sum() < max(2, (n + 1) // 2):
        # too little of the contour to stand on: not measured (a side or two of many may be missing,
        # and are reported as not measured, each with its reason, beside the rest)
        return ContourMeasurement(
            c.id,
            reason="; ".join(reasons),
            sides=tuple(sides),
            corners_seen=corners_seen,
            edge_points_px=tuple(pts_px),
            warnings=tuple(warnings),
        )
    return ContourMeasurement(
        c.id,
        x=x,
        cov_x=cov,
        kind="lines",
        ref=_ref(c),
        sides=tuple(sides),
        corners_seen=corners_seen,
        edge_points_px=tuple(pts_px),
        warnings=tuple(warnings),
    )


def _ref(contour: Contour):
    bands = contour_bands(contour)
    return (np.array([b.start for b in bands]), np.array([b.d for b in bands]), np.array([b.m for b in bands]))
