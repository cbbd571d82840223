"""The profile's cross-section: which of the straight edges near a side is which.

A shuttering profile is a steel bar of height ``T`` (the panel thickness) and width ``W`` standing
on the table. Seen from above, across one side it shows up to four straight edges, all parallel to
the side (``docs/detector.md``):

- the **inner foot** (z = 0), where the inner face meets the table, when the inner face is in
  view (the camera stands on the concrete side of the side's vertical plane);
- the **inner top edge** (z = -T), the concrete's boundary, which formcheck measures;
- the **outer top edge** (z = -T), ``W`` beyond it;
- the **outer foot** (z = 0), when the outer face is in view instead.

Neighbours add more: the pallet's fixed steel edge, magnets pressed against the profile, shadows,
plotter lines, rebar. The edges are identified *jointly* with the camera model. The side's band is
sampled twice, on the plane of the top edges (z = -T) and on the table (z = 0), on the same table
grid (``u`` along the side, ``v`` across it toward the formwork, mm;
:mod:`formcheck.detect.bands`). Because the inner face is
vertical, its top edge in the first band and its foot in the second lie at the *same* ``v``,
whatever the parallax; anything lying on the table (a plotter line, a stain's border, a shadow)
appears at two different ``v`` in the two bands, and anything on the top plane likewise. The outer
top edge lies ``W`` beyond the inner one in the first band. Every straight line found in either
band proposes a position ``v0`` of the inner top edge (as top edge, as foot, or as outer edge), and
each proposal is scored by the contrast found where the model puts the other edges; the proposal
that explains most edges wins, and a runner-up that explains nearly as much makes the side
ambiguous (inconclusive) rather than measured on a wrong edge.

Contrast is measured as the step of the logarithm of linear light (``docs/conventions.md``): a
shadow multiplies the light on both sides of an edge and leaves it unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .bands import Line
from .coarse import WIDTH_STEP, SideEvidence, step_windows_mm, with_outer_proposals
from .foreign import set_aside

__all__ = ["ROLE_NAMES", "Section", "width_candidates", "size_adjustments", "choose", "choose_all"]


#: Report names of the edges that can carry a side.
ROLE_NAMES = {"top": "inner top edge", "foot": "inner foot", "outer": "outer top edge"}


@dataclass(frozen=True)
class Section:
    """The cross-section identified on one side.

    Attributes
    ----------
    line : Line
        The inner top edge's line in the band (plane z = -T), from the coarse search.
    contrast : dict
        Log-light step found at each role's predicted line (``"top"``, ``"foot"``, ``"outer"``),
        signed toward the formwork; a role that cannot be seen is absent.
    polarity : dict
        Sign of each seen role's step (+1: brighter toward the formwork).
    score : float
    runner_up : float
        Score of the best proposal more than a few millimetres away from this one.
    width_mm : float or None
        Profile width used or found (outer edge minus inner edge).
    reason : str or None
        Why the side cannot be identified (then the other fields are not to be used).
    """

    line: Line | None
    contrast: dict
    polarity: dict
    score: float = 0.0
    runner_up: float = 0.0
    width_mm: float | None = None
    reason: str | None = None
    runner_up_v0: float | None = None
    ambiguous: str | None = None  # why the side cannot be decided (the other fields say between what)
    #: The other explanation of an ambiguous side, as a decided section (the fine fits may still
    #: tell the two apart: :func:`formcheck.detect.side.measure_side`).
    alternative: Section | None = None
    #: What the outer top edge, ``width_mm`` beyond, added to ``score`` (less the plain-top-face
    #: penalty; 0 without a width).
    outer_term: float = 0.0

    def seen(self, role: str, min_contrast: float) -> bool:
        return abs(self.contrast.get(role, 0.0)) >= min_contrast


def width_candidates(sides: list[SideEvidence], *, k: int = 3) -> list[float]:
    """Profile widths worth choosing the sides with, best first: the local maxima over widths of the
    sum over sides of the best proposal's score with that width (the profiles of one pallet share a
    width), the ``k`` highest. Only widths at which at least two sides show an outer top edge count;
    empty when there is none.

    The sum counts only proposals made from the lines found in the bands: an outer top edge whose
    inner top edge has no contrast (a glossy top beside a lit inner face) proposes its side only once
    the width is known. So the sum can rank a wrong width first, and the caller chooses among these
    with every proposal (:func:`formcheck.detect.guided`)."""
    sides = [s for s in sides if s.proposals]
    if not sides:
        return []
    widths = sides[0].proposals[0].widths
    total = np.zeros(len(widths))
    n_outer = np.zeros(len(widths))
    for ev in sides:
        best = np.zeros(len(widths))
        has = np.zeros(len(widths))
        for p in ev.proposals:
            # within ± one width step: a step is finer than an edge's spread
            w = p.outer_weight
            sc = p.base + np.maximum(w, np.maximum(np.r_[w[1:], 0.0], np.r_[0.0, w[:-1]]))
            better = sc > best
            best = np.where(better, sc, best)
            has = np.where(better, w > 0, has)
        total += best
        n_outer += has
    t = np.where(n_outer >= 2, total, -np.inf)
    if not np.isfinite(t).any():
        return []
    left = np.r_[-np.inf, t[:-1]]
    right = np.r_[t[1:], -np.inf]
    peak = np.isfinite(t) & (t > left) & (t >= right)
    order = np.flatnonzero(peak)[np.argsort(-t[peak], kind="stable")]
    return [float(widths[i]) for i in order[:k]]


def size_adjustments(
    ev_a: SideEvidence,
    ev_b: SideEvidence,
    width: float | None,
    tol: float,
    *,
    free_mm: float = 15.0,
    scale_mm: float = 50.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Score adjustments (<= 0) of the proposals of two opposite sides, from the size they imply.

    The two sides' offsets (both toward the formwork, i.e. outward of the panel) add up to the size
    deviation. A pairing that makes the panel tens of millimetres larger or smaller than designed is
    unlikely (the fixed steel edge, the outer edge of the opposite profile): each proposal's
    adjustment is how much the best pairing with it loses against the best pairing overall, the
    penalty growing from 0 at ``free_mm`` to 1 at ``free_mm + scale_mm`` of size deviation.
    """
    if not ev_a.proposals or not ev_b.proposals:
        return np.zeros(len(ev_a.proposals)), np.zeros(len(ev_b.proposals))
    sa = np.array([p.score(width, tol)[0] for p in ev_a.proposals])
    sb = np.array([p.score(width, tol)[0] for p in ev_b.proposals])
    va = np.array([p.line.v0 for p in ev_a.proposals])
    vb = np.array([p.line.v0 for p in ev_b.proposals])
    dev = np.abs(va[:, None] + vb[None, :])
    pen = np.clip((dev - free_mm) / scale_mm, 0.0, 1.0)
    J = sa[:, None] + sb[None, :] - pen
    return J.max(axis=1) - sa - sb.max(), J.max(axis=0) - sb - sa.max()


def choose(
    ev: SideEvidence, width: float | None, tol: float, adjust: np.ndarray | None = None, *, roles_tie: bool = False
) -> Section:
    """The proposal that explains most edges (with ``adjust`` added to each proposal's score), with
    the runner-up's score. ``roles_tie``: a tie with the same line in another role (inner top edge,
    or outer one a width away) makes the side ambiguous too (the outline's profiles: one set a width
    off puts its outer edge where the inner one belongs)."""
    if ev.reason is not None:
        return Section(None, {}, {}, reason=ev.reason)
    scored = [(p,) + p.score(width, tol) for p in ev.proposals]
    # what the edges alone say, without the priors (placement near the design, a plausible size)
    edges_only = {id(t[0]): t[1] - t[0].prior for t in scored}
    # the edges' own best; of equals the first, in the proposals' order: a line in its own role (the
    # inner top edge or foot it was found as) before the outer edge's role a width away
    raw = max(scored, key=lambda t: edges_only[id(t[0])])[0]
    if adjust is not None:
        scored = [(t[0], t[1] + float(a)) + t[2:] for t, a in zip(scored, adjust)]
    scored.sort(key=lambda t: -t[1])
    p, score, w_used, outer = scored[0]
    reach = step_windows_mm(ev.samples.dv)[1]
    apart = max(10.0, 1.8 * reach)
    # a prior may only confirm what the edges say: where the edges alone prefer a different edge, the
    # priors would decide, and the side is ambiguous (a prior that picks an edge can turn a gross error
    # into a false pass, for instance a profile set a width off, its outer edge on the design line).
    # A tie with another structure counts too (edges seen all along a side score alike), to a
    # millionth; one with the same line in another role only with ``roles_tie``, else it is the
    # ranking's, as above (a box-out's one edge: the concrete's boundary is its near one)
    prior_decided = abs(raw.line.v0 - p.line.v0) > apart
    if not prior_decided:
        e_p = edges_only[id(p)]
        for q, _, w_q, _ in scored:
            w = w_q if w_q is not None else w_used
            d = abs(q.line.v0 - p.line.v0)
            swap = w is not None and abs(d - w) <= reach
            if d > apart and edges_only[id(q)] >= e_p - 1e-6 and (roles_tie or not swap):
                raw, prior_decided = q, True
                break
    runner, runner_v0, alt = 0.0, None, None
    for q in scored[1:]:
        # another explanation: a different edge, beyond the reach of the step windows (1.5 dv + 6 mm
        # each way), not the same one found again at a slightly different angle or offset
        if abs(q[0].line.v0 - p.line.v0) > apart:
            runner, runner_v0, alt = q[1], q[0].line.v0, q
            break
    # on the outline (``roles_tie``): its profiles stand on the table, where one can be set farther off
    far = (
        None
        if prior_decided or score <= 0 or not roles_tie
        else _beyond_rival(ev, p, edges_only[id(p)], (width, tol), w_used, outer, reach, apart)
    )
    if far is not None:
        # the search is a prior as well: what lies beyond it is never chosen, and may not be outranked
        reason = (
            f"an edge {far.line.v0:+.0f} mm from the design line, beyond the search (±{ev.search_mm:g} mm), "
            "explains it as well as any within: the profile may stand farther off than the search reaches"
        )
        sec = _section(scored[0], max(runner, score), far.line.v0, None)
        return replace(sec, ambiguous=reason)
    if prior_decided:
        alt = next(t for t in scored if t[0] is raw)
        runner, runner_v0 = max(runner, score), raw.line.v0
        reason = (
            f"the edges alone put it {raw.line.v0 - p.line.v0:+.0f} mm from where the design's size and "
            "position would: two different edges, not decided by the image"
        )
        return replace(_section(scored[0], runner, runner_v0, alt), ambiguous=reason)
    if score <= 0:
        return Section(None, _contrast(scored[0]), {}, reason="no edge with the profile's cross-section along it")
    return _section(scored[0], runner, runner_v0, alt)


def _beyond_rival(ev: SideEvidence, p, e_p: float, width_tol: tuple, w_used, outer: float, reach: float, apart: float):
    """The first of ``ev.beyond()`` that explains a line the choice ``p`` rests on, farther than
    ``apart`` from it (the same edge found again is no other explanation), and whose edges alone
    score at least ``e_p`` (``p``'s), or None; lines explain one another within ``reach`` (mm, as
    :func:`choose`).

    The lines are on the top plane's band (:func:`_lines_of`). ``p`` rests on its inner top edge and
    its foot where they are seen, on its outer top edge (``w_used`` beyond, step ``outer``) only
    where neither is. A profile set a width farther off than the search reaches makes a nearer
    phantom of its own lines: its foot, seen on the top plane, as the phantom's inner top edge (the
    inner face between as its top), or its outer top edge, seen on the table plane, as the
    phantom's foot. A structure beyond the search that explains no line the side rests on (a fixed
    steel edge, whose foot may fall on the profile's outer edge) is no such rival: within the search
    it would be one (:func:`choose`), but the panel's placement has to be taken on trust somewhere."""
    if not ev.far:
        return None
    mine = _lines_of(p, None, ev.face_w, ev.min_contrast)
    if not mine and w_used is not None and np.isfinite(outer) and abs(outer) >= ev.min_contrast:
        mine = [p.line.v0 + w_used]
    # only the lines that could stand where the choice's do are scored (each line's score is its own)
    width, tol = width_tol
    slack = reach + (max(tol, 0.5 * WIDTH_STEP * ev.samples.dv) + 1e-6 if width is not None else 0.0)

    def may(v0: float) -> bool:  # its top edge, foot or (at any width when None) outer edge on one of mine
        return any(
            abs(v0 - m) <= reach
            or (ev.face_w > 0 and abs(v0 - ev.face_w - m) <= reach)
            or (width is None or abs(v0 + width - m) <= slack)
            for m in mine
        )

    lines = [ln for ln in ev.far if abs(ln.v0 - p.line.v0) > apart and may(ln.v0)]
    for q in ev.beyond(width, tol, lines):
        s_q, w_q, o_q = q.score(*width_tol)
        if s_q - q.prior < e_p - 1e-6:
            continue
        theirs = _lines_of(
            q, w_q if np.isfinite(o_q) and abs(o_q) >= ev.min_contrast else None, ev.face_w, ev.min_contrast
        )
        if any(abs(a - b) <= reach for a in mine for b in theirs):
            return q
    return None


def _lines_of(q, width, face_w: float, min_contrast: float) -> list[float]:
    """Where a proposal's seen edges appear on the top plane's band (mm): its inner top edge, its
    outer top edge ``width`` beyond (None: not seen) and its foot, which the inner face's parallax
    (``face_w``) puts that much before it there."""
    v0 = q.line.v0
    out = [v0] if abs(q.contrast.get("top", 0.0)) >= min_contrast else []
    if width is not None:
        out.append(v0 + width)
    if face_w > 0 and abs(q.contrast.get("foot", 0.0)) >= min_contrast:
        out.append(v0 - face_w)
    return out


def _contrast(t: tuple) -> dict:
    p, _, w_used, outer = t
    contrast = dict(p.contrast)
    if w_used is not None and np.isfinite(outer):
        contrast["outer"] = outer
    return contrast


def _section(t: tuple, runner: float, runner_v0: float | None, alt: tuple | None) -> Section:
    """A decided section from a scored proposal ``(proposal, score, width used, outer step)``, with the
    runner-up's score and position, and the runner-up's own section as the alternative."""
    contrast = _contrast(t)
    pol = {r: (1 if c > 0 else -1) for r, c in contrast.items() if np.isfinite(c) and c != 0}
    other = None if alt is None else _section(alt, t[1], t[0].line.v0, None)
    p, w_used = t[0], t[2]
    outer_term = 0.0 if w_used is None else float(p.outer_weight[np.flatnonzero(p.widths == w_used)[0]])
    return Section(
        p.line,
        contrast,
        pol,
        score=t[1],
        runner_up=runner,
        width_mm=w_used,
        runner_up_v0=runner_v0,
        alternative=other,
        outer_term=outer_term,
    )


def choose_all(
    evidence: dict, pairs: dict, width: float | None, tol: float, kw: dict, foreign: dict | None = None
) -> dict:
    """Each contour's sections: the outline's with the profile width (and the proposals that take a
    line for the outer top edge), sides that face each other (``pairs``) chosen together.
    ``foreign``: by contour id, per side, ``(edges, length)``: where other sides' edges appear in its
    band (:func:`formcheck.detect.foreign.foreign_edges`) and the side's length (mm); a proposal on
    one of them is that side's, and a side whose own best is one of them is ambiguous."""
    sections = {}
    for cid, evs in evidence.items():
        w = width  # the box-outs are of the same profile stock as the outline (docs/detector.md)
        if w is not None:
            evs = [with_outer_proposals(ev, w, tol=tol, **kw) for ev in evs]
        adj: list = [None] * len(evs)
        for i, j in pairs[cid]:
            adj[i], adj[j] = size_adjustments(evs[i], evs[j], w, tol)
        # the outline's profiles stand on the table, where one can be set a width off; a box-out's far
        # edge lies inside it, and its one seen edge is the concrete's boundary
        tie = cid == "outline"
        fe = (foreign or {}).get(cid) or [None] * len(evs)
        sections[cid] = [_apart(ev, w, tol, a, tie, f) for ev, a, f in zip(evs, adj, fe)]
    return sections


def _apart(ev: SideEvidence, w, tol: float, adjust, roles_tie: bool, foreign) -> Section:
    """:func:`choose` with the proposals that stand on other sides' edges set aside.

    Parameters
    ----------
    ev : SideEvidence
    w, tol : float or None, float
        Profile width and its tolerance (mm), as :func:`choose`.
    adjust : ndarray or None, shape (n_proposals,)
        Added to each proposal's score, as :func:`choose`.
    roles_tie : bool
    foreign : tuple or None
        ``(edges, length)``: :class:`~formcheck.detect.foreign.ForeignEdge` lines in this band, and
        the side's length (mm).

    Returns
    -------
    Section
        Ambiguous, with no alternative to decide for, when the side's own best stands on another
        side's edge; chosen again without the proposals that do, if none of those lies nearer the
        design line than the new choice (the rule never lets a farther explanation through in place
        of a nearer one, which may be the true edge beside a foreign one); else as :func:`choose`.
    """
    sec = choose(ev, w, tol, adjust, roles_tie=roles_tie)
    if not foreign or not foreign[0] or sec.line is None:
        return sec
    edges, length = foreign
    # within the step windows' reach: a proposal that near takes its score from that edge
    tol_mm = step_windows_mm(ev.samples.dv)[1]
    hit = set_aside([sec.line], edges, length, tol_mm)[0]
    if hit is not None:
        why = f"its edge stands where {hit.what} appears, and cannot be told from it"
        return replace(sec, ambiguous=why, alternative=None)
    keep = [h is None for h in set_aside([q.line for q in ev.proposals], edges, length, tol_mm)]
    aside = [q for q, k in zip(ev.proposals, keep) if not k]
    if not aside:
        return sec
    rest = replace(ev, proposals=[q for q, k in zip(ev.proposals, keep) if k])
    new = choose(rest, w, tol, None if adjust is None else np.asarray(adjust)[keep], roles_tie=roles_tie)
    if new.line is None or any(abs(q.line.v0) < abs(new.line.v0) for q in aside):
        return sec
    return new
