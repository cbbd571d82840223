"""What a side's measured explanation is: the result of measuring a side, and whether its edges
make one profile (the fine fits' decision between two explanations, :mod:`formcheck.detect.side`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .coarse import edge_weight, step_windows_mm
from .crosssection import ROLE_NAMES, Section

__all__ = [
    "FOOT_ALONE_SCORE",
    "SideResult",
    "disagreement",
    "face_hides",
    "foot_alone_doubt",
    "height_mismatch",
    "foot_and_outer_agree",
    "foot_confirms_top",
    "not_one_profile",
    "off_the_width",
    "one_profile",
    "seen_alike",
    "top_plane_edges",
    "outer_unconfirmed",
    "unconfirmed_outer_choice",
    "unevenly_seen",
    "SEEN_ALIKE_RATIO",
    "unfound_share",
    "whole_profile",
]


#: A side carried by its inner foot alone needs a cross-section seen at least this well (about one
#: and a half of its edges): the foot lies among magnets, grime and the profiles' shadows.
FOOT_ALONE_SCORE = 1.2


@dataclass(frozen=True)
class SideResult:
    """One side measured on one explanation, or why not: ``reason`` (None when measured); ``beta``
    (a, b) of the inner top edge's line ``v = a + b·u`` in the side's band (mm; u, v table mm along
    and across the side) and its 2×2 covariance ``cov``; the fit's ``stats``; whether the fit reached
    each end (``seen_ends``); ``points_px`` (N, 2), edge points in the image (px, OpenCV convention);
    ``notes`` for the report; ``diag``, the side's diagnostics (its fits, edges used, height)."""

    reason: str | None
    beta: np.ndarray | None = None  # (a, b) of v = a + b·u on the band of the inner top edge
    cov: np.ndarray | None = None
    stats: dict | None = None
    seen_ends: tuple = (False, False)
    points_px: np.ndarray | None = None
    notes: tuple = ()
    diag: dict | None = None


def _clean(dg: dict) -> set:
    """The roles an explanation's fine fits found cleanly."""
    return set(dg.get("fits", {})) - set(dg.get("not_found_finely") or [])


def foot_alone_doubt(sec: Section, roles, clean: dict, um: float, dv: float) -> str | None:
    """Why a side's inner foot, the one of its edges the fine fits found cleanly (``clean``: role ->
    :class:`~formcheck.detect.combine.Fit`, of the ``roles`` its cross-section ``sec`` credited),
    cannot carry it alone, or None (``um``: the side's middle, mm; ``dv``: the coarse step, mm).

    The foot lies among magnets, grime and the profiles' shadows. It carries a side only where the
    cross-section is well seen (:data:`FOOT_ALONE_SCORE`), and, where the coarse search saw a top
    edge that the fine fit does not find, only where the foot stands where the coarse search put it:
    within its step windows' inner end (:func:`formcheck.detect.coarse.step_windows_mm`), inside which
    the coarse step was measured. A foot beyond is another edge on the table: the border of the
    profile's own soft shadow (brighter than the foot, and so the stronger step in linear light), a
    plotter line."""
    a = step_windows_mm(dv)[0]
    if sec.line is None:  # a bug: only a section with its line is measured finely
        raise RuntimeError("foot_alone_doubt: the side's cross-section has no line")
    stand = float(clean["foot"].fit["beta"] @ [1.0, um]) - sec.line.at(um)
    if "top" in roles and "top" not in clean and abs(stand) > a:
        return (
            f"only its inner foot was measured, {stand:+.1f} mm from where the coarse search put it (beyond its "
            f"step windows' inner end, {a:.1f} mm), and the inner top edge the coarse search saw along it is not "
            "found by the fine fit: the foot found may be another edge on the table (a shadow's border, a "
            "plotter line); not measured"
        )
    if sec.score < FOOT_ALONE_SCORE:
        return (
            f"only its inner foot was measured, and the profile's cross-section is too weakly seen "
            f"(score {sec.score:.2f}, needs {FOOT_ALONE_SCORE:g}) to trust it alone; not measured"
        )
    return None


#: One profile's two top edges are seen along the side alike: the edge that carries a side chosen
#: for an outer top edge at an unconfirmed width must be seen along at least this fraction of the
#: length that outer edge is (:func:`unevenly_seen`).
SEEN_ALIKE_RATIO = 0.6


def outer_unconfirmed(sec: Section, role: str, width) -> bool:
    """Whether a side carried by ``role`` was chosen for an outer top edge at a profile width that is
    neither the design's nor confirmed by the fine fits (``width``: its fine measurement, ``(mm, std,
    sides, confirmed)``, or None): :func:`unconfirmed_outer_choice` and :func:`unevenly_seen` then
    check the choice.

    Where the width was only learned from the coarse ranking (or not at all), the credited outer edge
    may be the true profile's inner top edge, a width beyond something posing as one (the ends of
    magnets standing in the panel, a rebar line under them posing as the foot): a phantom profile
    whose top face is the strip between."""
    if sec.width_mm is None or sec.outer_term <= 0 or role == "outer":
        return False
    return not (width is not None and len(width) > 3 and width[3])


def _chosen_for_outer(sec: Section) -> str:
    return (
        f"ambiguous: its cross-section was chosen for an outer top edge {sec.width_mm:.0f} mm beyond, a profile "
        "width not confirmed by the fine fits"
    )


def unconfirmed_outer_choice(sec: Section, clean: dict, role: str, p) -> str | None:
    """Why a side chosen for an outer top edge at an unconfirmed width (:func:`outer_unconfirmed`),
    that edge not measured finely (``clean``: the roles found cleanly), is not decided where the edge
    that carries it (``role``) is barely seen or is its foot, or None (``p``:
    :class:`~formcheck.detect.params.GuidedParams`).

    A top edge with clear contrast (twice ``min_contrast``, as the sides that measure a width) is a
    profile's edge in its own right. One barely seen, or a foot (a line on the table: a rebar line, a
    shadow's border, a plotter line pose as one, however clear), is not: the side's own edges,
    without the outer one, must still beat the runner-up explanation as a decided side does
    (:func:`formcheck.detect.side.ambiguity`). Where the outer edge was measured finely,
    :func:`formcheck.detect.combine.width_gap` checks the pair instead."""
    c = sec.contrast.get(role, 0.0)
    if "outer" in clean or (role != "foot" and abs(c) >= 2.0 * p.min_contrast):
        return None
    own = sec.score - sec.outer_term
    if sec.runner_up < p.ambiguity * own:
        return None
    what = (
        f"it rests on its {ROLE_NAMES[role]} (contrast {c:+.2f}), which a line on the table can pose as"
        if role == "foot"
        else f"its {ROLE_NAMES[role]} is barely seen (contrast {c:+.2f})"
    )
    return (
        f"{_chosen_for_outer(sec)}, and that edge was not measured; {what}, and without the outer edge "
        f"another edge explains the side as well (scores {own:.2f} and {sec.runner_up:.2f}); not measured"
    )


def unevenly_seen(sec: Section, role: str, seen_role: float, seen_outer: float | None) -> str | None:
    """Why a side chosen for an outer top edge at an unconfirmed width (:func:`outer_unconfirmed`) is
    not decided, or None (``seen_role``, ``seen_outer``: the fractions of the side along which the
    edge that carries it and that outer edge were found by the fine fits, clean or not; None: the
    outer one not found at all).

    A phantom profile's edges stop where the magnets that make them stop; a steel profile's two top
    edges run together, and what lies on its top hides both. So the carrying edge must be seen along
    at least :data:`SEEN_ALIKE_RATIO` of the length the outer one is."""
    if seen_outer is None or seen_role >= SEEN_ALIKE_RATIO * seen_outer:
        return None
    return (
        f"{_chosen_for_outer(sec)}; that edge is seen along {100 * seen_outer:.0f}% of the side, its "
        f"{ROLE_NAMES[role]} along {100 * seen_role:.0f}% only, and one profile's two top edges run together: the "
        "outer one may be the profile's inner edge and the other something before it; not measured"
    )


def foot_confirms_top(dg: dict, lim: float) -> bool:
    """Whether an explanation's clean foot stands within twice ``lim`` (mm) of its clean inner top
    edge at the side's middle, as the two lines of one vertical face do (``dg``: its diagnostics)."""
    fits = dg.get("fits", {})
    if not {"top", "foot"} <= _clean(dg):
        return False
    return abs(fits["foot"]["v_mid_mm"] - fits["top"]["v_mid_mm"]) <= 2.0 * lim


def off_the_width(dg: dict) -> tuple | None:
    """An explanation's ``width_gap`` (stand, limit; mm) when its edges stand more than twice the
    limit off the profile's width and no clean foot stands by its inner top edge
    (:func:`foot_confirms_top`: the outer "edge" would then be a highlight beside it), else None."""
    gap = dg.get("width_gap")
    if gap is None or abs(gap[0]) <= 2.0 * gap[1] or foot_confirms_top(dg, gap[1]):
        return None
    return gap


def foot_and_outer_agree(dg: dict) -> bool:
    """Whether an explanation's clean foot and clean outer top edge (less the width) stand within the
    width's limit of each other at the side's middle, as one profile's do (``dg``: its diagnostics,
    with a ``width_gap``)."""
    gap = dg.get("width_gap")
    if gap is None or not {"foot", "outer"} <= _clean(dg):
        return False
    fits = dg["fits"]
    return abs(fits["outer"]["v_mid_mm"] - fits["foot"]["v_mid_mm"]) <= gap[1]


def top_plane_edges(res: SideResult, width, parallax_mm: float | None = None) -> dict:
    """Where the edges that carried a measured explanation lie on the top plane at the side's middle
    (mm, the band's v), by role: its inner top edge, and its outer top edge as fitted (the
    diagnostics give it less the width); with ``parallax_mm`` (the inner face's, where it is in
    view), also its inner foot, seen on the top plane the parallax before its line on the table,
    where it fitted cleanly and makes one profile with the others (a face of the design's height
    with the top edge, or, without a clean top edge, the outer edge's stand within the limit)."""
    dg = res.diag or {}
    fits, used = dg.get("fits", {}), dg.get("edges_used") or []
    shift = {"top": 0.0, "outer": np.nan if width is None else width[0]}
    out = {r: fits[r]["v_mid_mm"] + shift[r] for r in shift if ROLE_NAMES[r] in used and r in fits}
    clean, gap = _clean(dg), dg.get("width_gap")
    by_width = "top" not in clean and gap is not None and abs(gap[0]) <= gap[1]  # then the gap is the foot's
    if parallax_mm is not None and "foot" in clean and ("height" in dg or by_width):
        out["foot"] = fits["foot"]["v_mid_mm"] - abs(parallax_mm)
    return out


def face_hides(res: SideResult, rival: SideResult, face, width, h: float) -> str | None:
    """Why an explanation cannot be the profile's because its inner face would hide an edge the
    other one was measured on, or None.

    Where the inner face is in view, its image on the top plane lies between the foot's image (the
    parallax before the inner top edge) and that edge: every pixel there shows the face (a magnet
    against it hides a stretch, no more). A clean straight edge along the side measured well inside
    that image (a fine window clear of both ends) cannot be there if the face is: the explanation
    is another structure taken for a profile (the pallet's fixed steel edge, lower than the
    profile, whose top edge, seen on the profile tops' plane, falls a parallax beyond them)."""
    if face[0] is None or res.reason is not None or rival.reason is not None:
        return None
    dg = res.diag or {}
    fits, used = dg.get("fits", {}), dg.get("edges_used") or []
    carried = [r for r in ("top", "outer") if ROLE_NAMES[r] in used and r in fits]
    if not carried:
        return None
    v_top = fits[carried[0]]["v_mid_mm"]  # the inner top edge, where its edges put it
    lo, hi = v_top - abs(face[0]) + h, v_top - h
    for r, v in top_plane_edges(rival, width, face[0]).items():
        if lo < v < hi:
            return (
                f"its inner face, which would be seen from {v_top - abs(face[0]):+.1f} to {v_top:+.1f} mm, would hide "
                f"the other's {ROLE_NAMES[r]} measured at {v:+.1f} mm"
            )
    return None


def one_profile(res: SideResult) -> bool:
    """Measured on edges that make one profile: a face of the design's height, or two top edges the
    profile's width apart."""
    dg = res.diag or {}
    gap = dg.get("width_gap")
    return res.reason is None and ("height" in dg or (gap is not None and abs(gap[0]) <= gap[1]))


def whole_profile(res: SideResult) -> bool:
    """Measured on all three of a profile's edges, which make one profile together: its clean top
    edge and foot a face of the design's height, its clean outer top edge the width from the top
    edge (within the limit)."""
    dg = res.diag or {}
    gap = dg.get("width_gap")
    return (
        res.reason is None
        and "height" in dg
        and gap is not None
        and abs(gap[0]) <= gap[1]
        and {"top", "foot", "outer"} <= _clean(dg)
    )


def not_one_profile(res: SideResult, against_whole: bool = False) -> str | None:
    """Why an explanation's edges cannot be one profile's, or None.

    Refused by :func:`height_mismatch`; two top edges farther from the width
    than twice what one profile's may be, the outer one also when found only in the wide window
    (:func:`formcheck.detect.side._outer_off`); or of the other sign than a forced polarity. (The
    foot and outer edge's own check, at once the limit, is a fine one: here it counts at twice the
    limit too.)

    - An outer edge found in its normal window off the width refutes nothing where a clean foot
      stands by the inner top edge (:func:`foot_confirms_top`): it is then something on the top
      face beside that edge, a highlight. One found only in the wide window refutes still: nothing
      clean stands where the outer edge would be.
    - Nor does an inner top edge off the others where its clean foot and outer edge agree as one
      profile's (:func:`foot_and_outer_agree`): the profile stands there, and its top edge's fit is
      the odd one (a chamfer, residue along it), which leaves its own side unmeasured, not another
      explanation right. Unless it stands ``against_whole``: against an explanation all three of
      whose edges make one profile (:func:`whole_profile`), two of three agreeing are the weaker
      evidence.
    """
    dg = res.diag or {}
    if dg.get("not_one_face") or dg.get("other_polarity"):
        return res.reason
    off = None if foot_and_outer_agree(dg) and not against_whole else off_the_width(dg)
    for gap in (off, dg.get("outer_elsewhere")):
        if gap is not None and abs(gap[0]) > 2.0 * gap[1]:
            return (
                f"its edges stand {gap[0]:+.1f} mm off the profile's width from each other (limit ±{2 * gap[1]:.1f} mm)"
            )
    return None


def unfound_share(sec: Section, res: SideResult) -> float:
    """The share of an explanation's coarse score (``sec``) that the edges it was credited with, but
    the fine fits did not find (``res``'s ``not_found_finely``), carry: each one's
    :func:`formcheck.detect.coarse.edge_weight`."""
    return float(sum(edge_weight(sec.contrast[r]) for r in (res.diag or {}).get("not_found_finely") or []))


def seen_alike(sec: Section, mine: SideResult, alt: Section, other: SideResult, ambiguity: float) -> tuple | None:
    """The scores of a side's explanation ``sec``, measured as ``mine``, and of the other one,
    ``alt``, measured as ``other``, as the fine fits leave them: ``(own, other's)`` when the other is
    left about as well seen as the side's own (at least ``ambiguity`` of it, as the coarse choice
    tests; or when nothing of the side's own is left), both measured and neither making one profile
    (:func:`one_profile`); else None. A score so left is the coarse one less its
    :func:`unfound_share`."""
    if other.reason is not None or mine.reason is not None or one_profile(mine) or one_profile(other):
        return None
    seen = (sec.score - unfound_share(sec, mine), alt.score - unfound_share(alt, other))
    return seen if seen[0] <= 0.0 or seen[1] >= ambiguity * seen[0] else None  # nothing of its own left: alike


def height_mismatch(hgt: dict | None, z) -> str | None:
    """Why the clean top edge and foot cannot be one vertical face of the design's height, or None.

    A vertical face: its top edge (on the top plane) and its foot (on the table) are one line, up
    to the parallax of a profile height that differs from the design's. A difference that would
    need a profile far taller or shorter than designed means one of them is another edge."""
    if hgt is None:
        return None
    lim = max(5.0, 0.05 * -z) + 3.0 * hgt["std_fit_mm"]  # the lines' own: the bias floors do not widen it
    if not (np.isfinite(hgt["height_mm"]) and np.isfinite(lim)) or abs(hgt["height_mm"] + z) > lim:
        return (
            f"its inner top edge and its inner foot imply a profile {hgt['height_mm'] + z:+.0f} mm off "
            f"the design's height (limit ±{lim:.0f} mm): one of them is another edge; not measured"
        )
    return None


def disagreement(clean: dict, gap: tuple | None, d: dict) -> str | None:
    """Why the clean edges cannot be one profile's, or None (``gap``: the top edge's, else the
    foot's, stand from the outer edge less the width, and its limit, :func:`width_gap`; ``d``: the
    side's diagnostics, its fits in them).

    Without a clean top edge, the foot and the outer edge must agree within the limit. The two top
    edges may disagree by up to twice that (residue, a worn or rounded edge: their disagreement
    widens the side's uncertainty), farther only where a clean foot stands within twice the limit
    of the inner top edge, as the two lines of one vertical face do (:func:`off_the_width`;
    then the outer "edge" is something beside it on the top face, a highlight)."""
    if gap is None:
        return None
    if "top" not in clean and "foot" in clean and abs(gap[0]) > gap[1]:
        return (
            f"its inner top edge has no clean contrast, and its inner foot and outer edge disagree "
            f"by {gap[0]:+.1f} mm: not measured on either"
        )
    if "top" not in clean or off_the_width(d) is None:  # d holds gap as its width_gap
        return None
    return (
        f"its inner and outer top edges stand {gap[0]:+.1f} mm off the profile's width from each other "
        f"(limit ±{2 * gap[1]:.1f} mm), and no foot within that of the inner one confirms it: one of them "
        "is another edge; not measured"
    )
