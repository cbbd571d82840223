"""Measure one side on the edge or edges its cross-section identified, with its uncertainty.

Roles are tried top → outer → foot: the inner top edge (averaged with the outer top edge less the
width where both are clean), else the outer edge less the width, else the inner foot (among
magnets, grime and shadows, last, and only when the cross-section is well seen). The roles must
agree with each other; the top edge with the foot gives the profile height.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..geometry import to_3d
from .bands import Band, coarse_step_mm
from .coarse import edge_weight
from .combine import Fit, combine, edge_on_pull_px, fit_stats, local_effects, lone_check, profile_height, width_gap
from .crosssection import ROLE_NAMES, Section
from .explanation import (
    SideResult,
    disagreement,
    face_hides,
    foot_alone_doubt,
    height_mismatch,
    not_one_profile,
    one_profile,
    outer_unconfirmed,
    seen_alike,
    unconfirmed_outer_choice,
    unevenly_seen,
    unfound_share,
    whole_profile,
)
from .params import GuidedParams
from .subpixel import FineImage, fine_halfwidth_mm, fine_two_pass, fit_problem

__all__ = ["SideResult", "ambiguity", "measure_side"]


def measure_side(
    img: FineImage, band: Band, sec: Section, face, z, gsd, gsd_foot, width, p: GuidedParams
) -> SideResult:
    """Measure one side on the edge(s) its cross-section identified.

    Parameters
    ----------
    img : FineImage
    band : Band
        The side's frame on the table (mm).
    sec : Section
        The side's cross-section, from :func:`formcheck.detect.crosssection.choose`.
    face : tuple
        ``(parallax_mm, width_px)`` of its inner face (:func:`formcheck.detect.bands.face_geometry`).
    z : float
        Plane of the inner top edge, mm (negative: above the table).
    gsd, gsd_foot : float
        mm per pixel on that plane and on the table.
    width : tuple or None
        ``(width_mm, std_mm, n_sides, confirmed)`` of the profile, measured finely, or None;
        ``confirmed``: stated by the design or confirmed by the fine fits (a side carried by its
        outer top edge alone needs it).
    p : GuidedParams

    Returns
    -------
    SideResult
        ``beta`` (a, b) of the inner top edge's line ``v = a + b·u`` and its covariance, or the
        reason the side is not measured.
    """
    d = _side_diag(sec, face)
    why = _refusal(sec, p)
    if why is not None and sec.alternative is not None and why == ambiguity(sec, p):
        return _by_fine_fits(img, band, sec, sec.alternative, face, z, gsd, gsd_foot, width, p, why, d)
    if why is not None:
        return SideResult(why, diag=d)
    res = _measure_section(img, band, sec, face, z, gsd, gsd_foot, width, p, dict(d))
    if sec.alternative is None:
        return res
    why = _outer_elsewhere(sec, sec.alternative, res)
    if why is not None:
        return _by_fine_fits(img, band, sec, sec.alternative, face, z, gsd, gsd_foot, width, p, why, d)
    why = _unconfirmed(sec, res)
    if why is not None:  # ambiguous only if the other explanation's edges make a profile and its own do not
        return _by_fine_fits(img, band, sec, sec.alternative, face, z, gsd, gsd_foot, width, p, why, d, res)
    return res


def _outer_elsewhere(sec: Section, alt: Section, res: SideResult) -> str | None:
    """Why a measured side is ambiguous after all: the outer top edge the coarse search credited to
    its cross-section stands, finely, clearly off the profile's width from its measured edge (more
    than twice what one profile's two edges may; :func:`not_one_profile`), and that edge's share of
    the score is what set it above the other explanation; else None.

    The coarse windows reach millimetres either way, so they can credit an explanation with an edge
    standing that far from where its profile puts it (the top edge behind the inner face's image,
    taken for the outer top edge of a profile one parallax short); the fine fit finds where it is."""
    gap = (res.diag or {}).get("outer_elsewhere")
    if res.reason is not None or gap is None or sec.line is None or alt.line is None:
        return None
    if float(edge_weight(sec.contrast.get("outer", 0.0))) < sec.score - sec.runner_up:  # it did not decide
        return None
    return (
        f"ambiguous: its outer top edge, which set it above another explanation {alt.line.v0 - sec.line.v0:+.0f} mm "
        f"away (scores {sec.score:.2f} and {sec.runner_up:.2f}), stands {gap[0]:+.1f} mm off the profile's width "
        f"from its measured edge (limit ±{2 * gap[1]:.1f} mm): another edge; not measured"
    )


def _unconfirmed(sec: Section, res: SideResult) -> str | None:
    """Why a measured side is ambiguous after all: edges its cross-section was credited with by the
    coarse search are not found by the fine fits (none, or none clean), and their share of the score
    is what set it above the other explanation; else None.

    The coarse windows average millimetres of band, so a texture step, a flange's end or a shadow
    can pass there for an edge the model puts at that place; the fine fit, one pixel across, finds
    that no straight edge is there. Without that edge's share the other explanation is as good."""
    missing = (res.diag or {}).get("not_found_finely") or []
    if res.reason is not None or not missing:
        return None
    if unfound_share(sec, res) < sec.score - sec.runner_up:  # it did not decide
        return None
    names = " and ".join(ROLE_NAMES[r] for r in missing)
    return (
        f"ambiguous: its {names}, credited by the coarse search (scores {sec.score:.2f} and {sec.runner_up:.2f}), "
        "not found by the fine fit, while the other explanation's edges make one profile; not measured"
    )


def _by_fine_fits(
    img,
    band,
    sec: Section,
    alt: Section,
    face,
    z,
    gsd,
    gsd_foot,
    width,
    p,
    why: str,
    d: dict,
    kept: SideResult | None = None,
) -> SideResult:
    """An ambiguous side decided by the fine fits, or refused with ``why``.

    The coarse windows reach millimetres either way, so another structure (the pallet's fixed steel
    edge with the gap before it) can pass there for the profile's cross-section. The fine fits can
    tell: the top edge and the foot of one profile make a face of the design's height, and its two
    top edges stand the profile's width apart. The side is measured on one explanation when the
    other, which makes no profile, has an inner face that would hide one of its edges, and its own
    hides none of the other's (:func:`_hidden_by`), else when its edges make one profile (:func:`one_profile`) and the
    other's clearly do not (:func:`not_one_profile`); else it stays ambiguous. ``kept``: the side's
    own measurement, kept unless the other explanation's edges make one profile and its own do not,
    or the fine fits leave the two about as well seen (:func:`~formcheck.detect.explanation.seen_alike`;
    a side whose credited edges were not all found finely, :func:`_unconfirmed`)."""
    if alt.line is None or sec.line is None:  # a bug: choose() gives an alternative only to a line
        raise RuntimeError("_by_fine_fits: an explanation without its line")

    def measured(s: Section, dd: dict) -> SideResult:  # an explanation of the other sign than forced is none
        refused = _polarity_refusal(s, p)
        if refused is not None:
            return SideResult(refused, diag={**dd, "other_polarity": True})
        return _measure_section(img, band, s, face, z, gsd, gsd_foot, width, p, dd)

    mine = kept if kept is not None else measured(replace(sec, ambiguous=None, runner_up=0.0), dict(d))
    other = measured(replace(alt, runner_up=0.0), {})
    apart = alt.line.v0 - sec.line.v0
    h = fine_halfwidth_mm(gsd, p)
    pairs = ((mine, other, apart), (other, mine, -apart))
    nos = [_hidden_by(b, a, face, width, h) for a, b, _ in pairs]  # b's face would hide a's edge
    nos += [not_one_profile(b, whole_profile(a)) if one_profile(a) else None for a, b, _ in pairs]
    # each refuted by the other's argument (both faces' heights made, both with an outer edge off): no decision
    won = [(a, dv, no) for (a, _, dv), no in zip(pairs, (nos[0] or nos[2], nos[1] or nos[3])) if no is not None]
    if len(won) == 1:
        a, dv, no = won[0]
        note = f"two explanations at first; the other one, {dv:+.0f} mm away, is refused: {no}"
        return replace(a, notes=a.notes + (note,), diag={**(a.diag or {}), "decided_by": note})
    if won or kept is None or (one_profile(other) and not one_profile(mine)):
        return SideResult(why, diag=d)
    seen = seen_alike(sec, kept, alt, other, p.ambiguity)
    if seen is None:
        return kept
    return SideResult(
        f"ambiguous: without the edges the fine fits did not find, another explanation {apart:+.0f} mm away is "
        f"seen about as well as this one (scores {seen[1]:.2f} and {seen[0]:.2f}); not measured",
        diag=d,
    )


def _hidden_by(res: SideResult, rival: SideResult, face, width, h: float) -> str | None:
    """Why ``res`` cannot be the profile's: its inner face would hide a clean edge ``rival`` was
    measured on (:func:`face_hides`), and ``rival``'s would hide none of its own; or None.

    Only against an explanation that makes no profile, for one measured cleanly and not refuted by
    its own edges: a line on a true profile's face (residue of an earlier pour, a seam) can stand
    where another explanation puts an edge, so the argument never outweighs a profile's own edges."""
    if one_profile(res) or rival.reason is not None or not_one_profile(rival) is not None:
        return None
    if face_hides(rival, res, face, width, h) is not None:  # each face would hide the other's edge
        return None
    return face_hides(res, rival, face, width, h)


def _measure_section(img, band, sec: Section, face, z, gsd, gsd_foot, width, p: GuidedParams, d: dict) -> SideResult:
    """Measure a decided section: fine fits of its roles, their checks, the combined line."""
    roles = [
        r
        for r in ("top", "foot", "outer")
        if sec.seen(r, p.min_contrast) and (r != "outer" or (width and sec.width_mm is not None))
    ]
    if not roles:
        return SideResult("no edge of the profile has contrast along it", diag=d)
    fits = _fit_roles(img, band, sec, roles, z, gsd, gsd_foot, width, p)
    um = 0.5 * band.length
    d["fits"] = {
        r: {
            "rms_mm": round(f.fit["rms"], 4),
            "n": f.fit["n"],
            "v_mid_mm": round(float(f.fit["beta"] @ [1.0, um]) - (width[0] if r == "outer" else 0.0), 3),
        }
        for r, f in fits.items()
    }
    if not fits:
        return SideResult("edge not found along its length", diag=d)
    clean = {r: f for r, f in fits.items() if fit_problem(f.as_tuple(), p) is None}
    if any(r not in clean for r in roles):  # credited by the coarse search, not found here
        d["not_found_finely"] = [r for r in roles if r not in clean]
    if not clean:
        f0 = next(iter(fits.values()))
        return SideResult(fit_problem(f0.as_tuple(), p), stats=fit_stats(f0.fit, len(f0.u)), diag=d)
    if "outer" in roles and "outer" not in clean and ("top" in clean or "foot" in clean):
        off = _outer_off(img, band, sec, clean, z, gsd, width, p)
        if off is not None:
            d["outer_elsewhere"] = off
    hgt = _height(img, band, clean, face, z, p)
    gap = None  # the top edge's (else the foot's) stand from the outer edge less the width
    if "outer" in clean and width is not None and ("top" in clean or "foot" in clean):
        gap = d["width_gap"] = width_gap(clean, "top" if "top" in clean else "foot", um, gsd, width, p)
    why = height_mismatch(hgt, z)
    if why is not None:
        d["not_one_face"] = True
        return SideResult(why, diag=d)
    why = disagreement(clean, gap, d)
    if why is not None:
        return SideResult(why, diag=d)
    role = next(r for r in ("top", "outer", "foot") if r in clean)  # the foot, among magnets and grime, last
    why = None
    if outer_unconfirmed(sec, role, width):
        why = unconfirmed_outer_choice(sec, clean, role, p)
        if why is None:
            seen = fits[role].fit["n"] / len(fits[role].u)
            why = unevenly_seen(sec, role, seen, _outer_seen(img, band, sec, clean, z, gsd, p))
    if why is None and role == "foot":
        why = foot_alone_doubt(sec, roles, clean, um, coarse_step_mm(gsd))
    if why is not None:
        return SideResult(why, diag=d)
    f = fits[role]
    beta, cov, fit, used = combine(role, f.fit, clean, width, um)
    if used == ["outer"] and width is not None and len(width) > 3 and not width[3]:
        return SideResult(
            "only its outer top edge was measured, and the profile width that puts the inner one beside it was "
            f"learned ({width[0]:.1f} mm) but not confirmed by the fine fits; not measured",
            diag=d,
        )
    cov = lone_check(beta, cov, used, fits, width, um, p)
    d["edges_used"] = [ROLE_NAMES[r] for r in used]
    d["polarity"] = "rising" if sec.polarity[role] > 0 else "falling"
    cov, notes = local_effects(cov, fit, f.u, role, face[1], gsd, f.gsd, p)
    if hgt is not None:
        d["height"] = hgt
    inl = fit["inliers"]
    reach = p.corner_reach * band.length + p.end_margin_mm
    ends = (bool(f.u[inl].min() <= reach), bool(f.u[inl].max() >= band.length - reach))
    P3 = band.start + f.u[inl][:, None] * band.d + f.v[inl][:, None] * band.m
    pts = img.camera.project(to_3d(P3[:: max(1, len(P3) // 400)], f.z))
    return SideResult(None, beta, cov, fit_stats(fit, len(f.u)), ends, pts, tuple(notes), d)


def _outer_off(img, band, sec: Section, clean: dict, z, gsd, width, p) -> tuple | None:
    """Where the outer top edge, not found in the normal window, stands in the wide one: its
    :func:`width_gap` from the measured top edge (else the foot) when that is clearly more than one
    profile's edges may disagree (twice the limit), else None."""
    line = sec.line.shifted(width[0])  # type: ignore[union-attr]  # measured sections have their line
    u, v, fit = fine_two_pass(img, band, z, gsd, line, sec.polarity["outer"], p, wide=True)
    if fit is None or fit_problem((u, v, fit, z, gsd), p) is not None:
        return None
    role = "top" if "top" in clean else "foot"
    gap = width_gap({**clean, "outer": Fit(u, v, fit, z, gsd)}, role, 0.5 * band.length, gsd, width, p)
    return gap if abs(gap[0]) > 2.0 * gap[1] else None


def _outer_seen(img, band, sec: Section, clean: dict, z, gsd, p) -> float | None:
    """The fraction of the side along which its credited outer top edge (``sec.width_mm`` beyond the
    inner one) is found by the fine fit (clean or not), or None where it is not found at all."""
    if "outer" in clean:
        return clean["outer"].fit["n"] / len(clean["outer"].u)
    line = sec.line.shifted(sec.width_mm)  # type: ignore[union-attr,arg-type]  # a measured section, its width
    u, _, fit = fine_two_pass(img, band, z, gsd, line, sec.polarity["outer"], p, wide=True)
    return None if fit is None else fit["n"] / len(u)


def _height(img: FineImage, band: Band, clean: dict, face, z, p: GuidedParams) -> dict | None:
    """The profile height where the top edge and the foot both fitted cleanly (:func:`profile_height`),
    with each edge's estimator bias and the pull of a face seen nearly edge-on; else None."""
    if "top" not in clean or "foot" not in clean:
        return None
    pull = edge_on_pull_px(face[1], p)
    bias = tuple(float(np.hypot(p.systematic_px, pull) * clean[r].gsd) for r in ("top", "foot"))
    return profile_height(img.camera, band, clean["top"].fit, clean["foot"].fit, z, bias)


def _side_diag(sec: Section, face) -> dict:
    """The cross-section's facts for the report's diagnostics."""
    P = face[0]
    return {
        "contrast": {k: round(float(v), 3) for k, v in sec.contrast.items() if np.isfinite(v)},
        "score": round(sec.score, 3),
        "runner_up": round(sec.runner_up, 3),
        "v0_mm": None if sec.line is None else round(sec.line.v0, 2),
        "runner_up_v0_mm": None if sec.runner_up_v0 is None else round(sec.runner_up_v0, 2),
        "parallax_mm": None if P is None else round(P, 2),
    }


def _refusal(sec: Section, p: GuidedParams) -> str | None:
    """Why the side's cross-section cannot be measured at all, or None."""
    if sec.line is None:
        return (
            f"no straight formwork edge within ±{p.coarse_search_mm:g} mm of its design position "
            f"({sec.reason}: hidden, missing, or the panel is elsewhere)"
        )
    amb = ambiguity(sec, p)
    if amb is not None:
        return amb
    return _polarity_refusal(sec, p)


def _polarity_refusal(sec: Section, p: GuidedParams) -> str | None:
    """Why the section's inner top edge cannot be the side's when the polarity is forced, or None."""
    forced = {"rising": 1, "falling": -1}.get(p.polarity)
    if forced is not None and sec.polarity.get("top") != forced:
        return f"its inner top edge does not step the forced way ({p.polarity})"
    return None


def ambiguity(sec: Section, p: GuidedParams) -> str | None:
    """Why the side's cross-section is ambiguous (two different edges explain it), or None."""
    if sec.ambiguous is not None:
        return f"ambiguous: {sec.ambiguous}; not measured"
    if sec.runner_up >= p.ambiguity * sec.score:
        return (
            f"ambiguous: two different edges explain the profile's cross-section almost equally "
            f"(scores {sec.score:.2f} and {sec.runner_up:.2f}); not measured on either"
        )
    return None


def _fit_roles(img: FineImage, band: Band, sec: Section, roles, z, gsd, gsd_foot, width, p) -> dict:
    """The fine fit of every role's edge that could be fitted: role -> :class:`Fit`."""
    if sec.line is None:  # a bug: _refusal refuses such a side first
        raise RuntimeError("_fit_roles: the side's cross-section has no line")
    fits = {}
    for r in roles:
        zr = 0.0 if r == "foot" else z
        line = sec.line.shifted(width[0]) if r == "outer" else sec.line  # roles: "outer" only with a width
        g = gsd_foot if r == "foot" else gsd
        u, v, fit = fine_two_pass(img, band, zr, g, line, sec.polarity[r], p)
        if fit is not None:
            fits[r] = Fit(u, v, fit, zr, g)
    return fits
