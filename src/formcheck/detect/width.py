"""The profile width: learned from the sides where both top edges are seen, confirmed by the fine
fits, and measured finely (``docs/detector.md``, step 4 of the cross-section).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .bands import Band
from .coarse import step_windows_mm
from .crosssection import Section, choose_all, width_candidates
from .linefit import mid_var
from .subpixel import FineImage, fine_two_pass, fit_problem

__all__ = ["CONFIRM_WIDTH_STD_MM", "ROLLED_WIDTH_STD_MM", "SAME_WIDTH_MM", "Learned", "learn_width", "fine_width"]


#: A learned profile width is confirmed when the sides' fine widths agree to this (mm, one profile's
#: standard deviation): the profiles of one stock are rolled to a few tenths, and the fine fits are
#: good to a few tenths too.
CONFIRM_WIDTH_STD_MM = 1.0

#: One profile's width spread, mm (standard deviation): a rolled profile's width to a few tenths. The
#: least a measured width's spread is taken for, and a width the design states is taken with.
ROLLED_WIDTH_STD_MM = 0.2

#: Two profile widths this close (mm) are one: a fine width within it of the coarse one (or of the
#: design's) leaves the sides' choice as it is; beyond it, they are chosen again with the fine one.
SAME_WIDTH_MM = 1.5


class Learned(NamedTuple):
    """What :func:`learn_width` found: the width (mm) and the outline's sections chosen with it (None,
    None when no two sides show an outer top edge), its fine measurement (:func:`fine_width`'s, or
    None), and whether the fine fits confirmed it."""

    width: float | None
    sections: list | None
    fine: tuple | None
    confirmed: bool


def learn_width(img: FineImage, evidence: list, bands: list, pairs: list, z, gsd, tol: float, kw: dict, p):
    """The profile width, the outline's sections chosen with it and its fine measurement: a
    :class:`Learned`.

    The widths of :func:`width_candidates` are tried best first, each with every proposal (also the
    outer top edges whose inner top edge has no contrast); the first that the fine fits confirm
    wins, else the first (unconfirmed, and said so). Confirmed: both top edges of at least two
    sides found, straight, along the side (:func:`fine_width`); the sides agreeing on the width to
    ``CONFIRM_WIDTH_STD_MM`` (one rolled profile stock; two sides that "agree" on a width
    millimetres apart measured two different things); that width within the step windows' reach
    of the candidate (a fine fit that found its edge farther away found another one); and one of
    the sides that show both top edges one where the width cannot be the inner face's image
    (:func:`_told_from_the_face`)."""
    cands = width_candidates(evidence)
    if not cands:
        return Learned(None, None, None, False)
    reach = step_windows_mm(evidence[0].samples.dv)[1]  # how far off the edge a coarse width can stand
    first = None
    for w in cands:
        secs = choose_all({"outline": evidence}, {"outline": pairs}, w, tol, kw)["outline"]
        fine = fine_width(img, bands, secs, z, gsd, p)
        confirmed = (
            fine is not None
            and fine[1] <= CONFIRM_WIDTH_STD_MM
            and abs(fine[0] - w) <= reach
            and _told_from_the_face(evidence, secs, w, reach, p)
        )
        if confirmed:
            return Learned(w, secs, fine, True)
        first = first or Learned(w, secs, fine, False)
    return first


def _told_from_the_face(evidence: list, secs: list, w: float, reach: float, p) -> bool:
    """Whether a width is confirmed by a side on which it cannot be the inner face's image.

    In the band of the top plane the inner face appears between its foot's image (the parallax
    before the top edge) and the top edge: where the parallax is about the profile width, the face
    and the top edge pass for a profile's top and its outer edge, one parallax short of the panel.
    A width seen only on such sides may be that; a side whose face is hidden, or of another
    apparent width, tells the two apart."""
    return any(
        _both_top_edges(sec, p) and (ev.face_w == 0.0 or abs(ev.face_w - w) > reach) for ev, sec in zip(evidence, secs)
    )


def _both_top_edges(sec: Section, p) -> bool:
    """A decided side whose two top edges both show clear contrast (the sides that measure a width)."""
    return (
        sec.line is not None
        and sec.ambiguous is None
        and sec.width_mm is not None
        and sec.seen("top", 2 * p.min_contrast)
        and sec.seen("outer", 2 * p.min_contrast)
    )


def fine_width(img, bands, sections, z, gsd, p):
    """The profile width measured finely on the sides where both top edges are clear: (weighted
    mean mm, standard deviation of one profile's width mm, number of sides), or None.

    Each side's width is weighed by its variance (both edges' fits and wander); with three sides or
    more, one that disagrees with the others' median by more than three of its own sigmas (or of
    their spread) is left out. It carries a side whose inner top edge has no contrast from its
    outer top edge, and steadies the sides where both are seen."""
    clear = [(band, sec) for band, sec in zip(bands, sections) if _both_top_edges(sec, p)]
    if len(clear) < 2:  # as below, before any fit is made
        return None
    got = [g for g in (_side_width(img, band, sec, z, gsd, p) for band, sec in clear) if g is not None]
    ws = [g[0] for g in got]
    vs = [g[1] for g in got]
    if len(ws) < 2:  # one side's width could be another edge's: it carries no other side
        return None
    w, var = np.array(ws), np.array(vs)
    if len(w) >= 3:
        med = float(np.median(w))
        mad = 1.4826 * float(np.median(np.abs(w - med)))
        keep = np.abs(w - med) <= 3.0 * np.maximum(np.sqrt(var), mad)
        w, var = w[keep], var[keep]
    wt = 1.0 / np.maximum(var, 1e-12)
    mean = float(np.sum(wt * w) / np.sum(wt))
    formal = float(np.sqrt(1.0 / np.sum(wt)))
    spread = float(np.sqrt(np.sum(wt * (w - mean) ** 2) / np.sum(wt))) if len(w) >= 2 else 0.0
    return mean, max(spread * np.sqrt(len(w)), formal * np.sqrt(len(w)), ROLLED_WIDTH_STD_MM), len(w)


def _side_width(img, band: Band, sec: Section, z, gsd, p):
    """One side's profile width from fine fits of both top edges at its middle: (mm, variance), or None."""
    got = []
    um = 0.5 * band.length
    if sec.line is None or sec.width_mm is None:
        return None
    for line, s in ((sec.line, sec.polarity["top"]), (sec.line.shifted(sec.width_mm), sec.polarity["outer"])):
        u, v, fit = fine_two_pass(img, band, z, gsd, line, s, p, wide=True)
        if fit is None or fit_problem((u, v, fit, z, gsd), p) is not None:
            return None
        got.append((float(fit["beta"] @ [1.0, um]), mid_var(fit, um)))
    return got[1][0] - got[0][0], got[0][1] + got[1][1]
