"""What a side's measured explanation is: the result of measuring a side, and whether its edges
make one profile (the fine fits' decision between two explanations, :mod:`formcheck.detect.side`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .crosssection import ROLE_NAMES

__all__ = ["SideResult", "face_hides", "not_one_profile", "one_profile", "top_plane_edges"]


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


def top_plane_edges(res: SideResult, width, parallax_mm: float | None = None) -> dict:
    """Where the edges that carried a measured explanation lie on the top plane at the side's middle
    (mm, the band's v), by role: its inner top edge, and its outer top edge as fitted (the
    diagnostics give it less the width); with ``parallax_mm`` (the inner face's, where it is in
    view), also its inner foot where it was fitted cleanly, where its line on the table is seen on
    the top plane (the parallax before it)."""
    dg = res.diag or {}
    fits, used = dg.get("fits", {}), dg.get("edges_used") or []
    shift = {"top": 0.0, "outer": np.nan if width is None else width[0]}
    out = {r: fits[r]["v_mid_mm"] + shift[r] for r in shift if ROLE_NAMES[r] in used and r in fits}
    if parallax_mm is not None and "foot" in fits and "foot" not in (dg.get("not_found_finely") or []):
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


def not_one_profile(res: SideResult) -> str | None:
    """Why an explanation's edges cannot be one profile's (refused by :func:`formcheck.detect.side._height_mismatch`; two top
    edges farther from the width than twice what one profile's may be, the outer one also when found
    only in the wide window, :func:`formcheck.detect.side._outer_off`; or of the other sign than a forced polarity), or
    None. (The foot and outer edge's own check, at once the limit, is a fine one: here it counts at
    twice the limit too.)"""
    dg = res.diag or {}
    if dg.get("not_one_face") or dg.get("other_polarity"):
        return res.reason
    for gap in (dg.get("width_gap"), dg.get("outer_elsewhere")):
        if gap is not None and abs(gap[0]) > 2.0 * gap[1]:
            return (
                f"its edges stand {gap[0]:+.1f} mm off the profile's width from each other (limit ±{2 * gap[1]:.1f} mm)"
            )
    return None
