"""The coarse search: straight lines in a side's two bands, and proposals for its inner top edge.

Every straight line found in either band (a Hough vote over the column peaks of the log-light
derivative) proposes where the side's inner top edge lies: as the top edge itself, as its foot
(the table band) or as the outer top edge (a profile width beyond). Each proposal is scored by
the contrast found where the cross-section model (:mod:`formcheck.detect.crosssection`) puts the
profile's other edges, for every profile width tried at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ._kernels import band_steps, column_peaks, hough_lines
from .bands import Line, SideSamples

__all__ = [
    "Proposal",
    "SideEvidence",
    "BandSums",
    "gather",
    "with_outer_proposals",
    "WIDTH_STEP",
    "edge_weight",
    "step_windows_mm",
]


# ------------------------------------------------------------------ lines in a band
def _lines(
    L: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    dv: float,
    *,
    max_angle_deg: float,
    thr: float,
    min_support: float,
    n_max: int = 12,
) -> list[tuple[Line, float]]:
    """Straight lines in a band (Hough vote over angle and offset of the column peaks of the
    log-light derivative, either sign): up to ``n_max`` ``(line, support)`` pairs, strongest first.

    The peaks: up to 8 local maxima of the derivative's size per column, above ``thr``
    (and any as strong as the 8th: :func:`formcheck.detect._kernels.column_peaks`). The vote
    (:func:`formcheck.detect._kernels.hough_lines`): slopes three steps over the band's
    length apart, offsets a step apart, summed over three; each line found is refitted to its points
    and clears the offsets within 3 mm of it."""
    G = np.ascontiguousarray(np.diff(L, axis=0), dtype=np.float32)  # per dv, located at v[:-1] + dv/2
    rr, cc = column_peaks(G, float(thr), 8)
    Nu = len(u)
    if len(rr) < min_support * Nu:
        return []
    u_c = float(np.mean(u))
    v_pt = v[0] + dv / 2 + rr * dv
    uu = u[cc] - u_c
    du_range = max(u[-1] - u[0], 1.0)
    ang_step = np.degrees(np.arctan(3.0 * dv / du_range))
    slopes = np.tan(np.radians(np.arange(-max_angle_deg, max_angle_deg + ang_step / 2, ang_step)))
    nb = int((v[-1] - v[0]) / dv) + 2
    found = hough_lines(
        uu, v_pt, slopes, float(v[0]), float(dv), nb, float(min_support * Nu), n_max, int(np.ceil(3.0 / dv))
    )
    return [(Line(float(a), float(sl), u_c), float(votes / Nu)) for a, sl, votes in found]


class BandSums:
    """A band's cumulative sums over rows, so that the mean level between any two lines parallel
    to a given one is two look-ups per column (row k covers rows k - 0.5 .. k + 0.5)."""

    #: Columns used for scores: medians over this many columns along a side are robust enough.
    MAX_COLS = 64

    def __init__(self, L: np.ndarray, S: SideSamples):
        stride = int(np.ceil(L.shape[1] / self.MAX_COLS))
        L = L[:, ::stride]
        self.u = S.u[::stride]
        self.dv = S.dv
        self.nv = L.shape[0]
        # float32: the sums of a few hundred log levels keep 1e-4 of a step, far below min_contrast
        self.C = np.vstack([np.zeros((1, L.shape[1])), np.cumsum(L, axis=0)]).astype(np.float32)
        # the rise to the next row, so that a look-up between rows reads two tables at one index
        self.D = np.vstack([np.diff(self.C, axis=0), np.zeros((1, L.shape[1]), np.float32)])

    def steps(self, B: np.ndarray, t_mm, a_mm: float, b_in_mm, b_out_mm) -> tuple[np.ndarray, np.ndarray]:
        """Median step (level beyond minus level before) across lines at offsets ``t_mm`` from each
        line of ``B`` (rows per column, shape (n_lines, Nu)), with windows from ``a_mm`` to
        ``b_in_mm`` before and ``a_mm`` to ``b_out_mm`` beyond, and the fraction of columns that
        agree (same sign, at least half the size); shapes (n_lines, n_t). NaN where a window
        leaves the band (the compiled :func:`formcheck.detect._kernels.band_steps`)."""
        t = np.atleast_1d(np.asarray(t_mm, float))
        dv = self.dv
        a = a_mm / dv
        bi = np.maximum(a + 1.0, np.broadcast_to(np.asarray(b_in_mm, float), t.shape) / dv)
        bo = np.maximum(a + 1.0, np.broadcast_to(np.asarray(b_out_mm, float), t.shape) / dv)
        B = np.ascontiguousarray(B, dtype=float)
        return band_steps(self.C, self.D, B, np.ascontiguousarray(t / dv), float(a), bi, bo)


def fill_nan(L: np.ndarray) -> np.ndarray:
    if not np.isnan(L).any():
        return L
    med = np.nanmedian(L) if np.isfinite(L).any() else 0.0
    return np.where(np.isnan(L), med, L)


# ------------------------------------------------------------------ identification
@dataclass(frozen=True)
class Proposal:
    """A proposed inner top edge and the contrast found where the model puts each edge.

    ``widths`` is the grid of profile widths tried; ``outer`` and ``outer_weight`` hold, for each,
    the outer top edge's step and its weight in the score.
    """

    line: Line
    base: float  # score of the inner top edge and the inner foot
    contrast: dict
    widths: np.ndarray
    outer: np.ndarray
    outer_weight: np.ndarray  # outer edge's term minus the plain-top-face penalty, per width

    prior: float = 0.0  # placement prior (<= 0): the panel stands near its design position
    width_step: float = 0.0  # the grid's step (mm; 0 for a grid of one): ``widths`` may hold a part of it
    #: :meth:`score`'s results by ``(width, tol)`` (the pairing of opposite sides and the choice ask alike)
    _scores: dict = field(default_factory=dict, repr=False, compare=False)

    def score(self, width: float | None, tol: float) -> tuple[float, float | None, float]:
        """(score, width used, outer step) with the width within ±tol of ``width`` (any when None).

        ``outer_weight`` is the outer edge's term less a penalty where the top face between the two
        top edges is not plain."""
        key = (width, tol)
        got = self._scores.get(key)
        if got is None:
            got = self._scores[key] = self._score(width, tol)
        return got

    def _score(self, width: float | None, tol: float) -> tuple[float, float | None, float]:
        ow = self.outer_weight
        if width is None:
            k = int(ow.argmax()) if len(ow) else -1
        else:
            idx = np.flatnonzero(near_width(self.widths, width, tol, self.width_step))
            k = int(idx[ow[idx].argmax()]) if len(idx) else -1
        if k < 0:
            return self.base + self.prior, None, float("nan")
        return self.base + self.prior + float(self.outer_weight[k]), float(self.widths[k]), float(self.outer[k])


def near_width(widths: np.ndarray, width: float, tol: float, step: float) -> np.ndarray:
    """Which of a grid's widths (mm, ``step`` apart) count as ``width`` within ±``tol``: within
    ``tol``, or within half a step where the grid is coarser."""
    return np.abs(widths - width) <= max(tol, 0.5 * step) + 1e-9


@dataclass(frozen=True)
class SideEvidence:
    """Everything the coarse stage found on one side, for the joint choices that follow."""

    samples: SideSamples
    lines_top: list
    proposals: list
    face_w: float
    reason: str | None = None
    search_mm: float = 80.0
    #: the bands' cumulative sums (top, foot or None), kept for the proposals added later
    sums: tuple | None = field(default=None, repr=False, compare=False)
    #: The lines found beyond the search (farther than ``search_mm`` from the design line, where the
    #: band still reaches), for :meth:`beyond`.
    far: tuple = field(default=(), repr=False, compare=False)
    #: the least contrast of an edge (log light) the proposals were scored with
    min_contrast: float = 0.0
    #: what :func:`gather` scored with: ``(width_range_mm, strip_mm, near)``
    scoring: tuple = field(default=(), repr=False, compare=False)

    def beyond(self, width: float | None = None, tol: float = 0.0, lines=None) -> list:
        """Proposals from the lines beyond the search (``lines``, a part of :attr:`far`; all when
        None), scored alike: at the widths that count as ``width`` within ±``tol`` (every width when
        None; :func:`gather`'s ``near`` where it had one). Never chosen: one that explains a line the
        choice rests on, as well, makes the side ambiguous (a profile set farther off than the search
        reaches, whose own lines would otherwise pose as a nearer one:
        :func:`formcheck.detect.crosssection.choose`)."""
        lines = list(self.far if lines is None else lines)
        if not lines or self.sums is None:
            return []
        w_range, strip_mm, near = self.scoring
        if near is None and width is not None:
            near = (width, tol)  # a proposal's score at a width is the same, whatever else is scored
        top, foot = self.sums
        return _propose_all(self, top, foot, lines, self.min_contrast, w_range, strip_mm, near)


def gather(
    S: SideSamples,
    *,
    search_mm: float,
    max_angle_deg: float,
    min_contrast: float,
    min_support: float,
    width_range_mm: tuple[float, float],
    parallax_mm: float | None,
    strip_mm: float,
    min_face_mm: float = 0.0,
    near: tuple[float, float] | None = None,
) -> SideEvidence:
    """Find the straight lines of a side's two bands and score each as the inner top edge (as
    itself, or as the inner foot), over the whole range of profile widths, or with ``near`` =
    ``(width, tol)`` only the widths that count as that one (a side chosen with a known width).

    The table band is used only where the inner face's parallax exceeds ``min_face_mm`` (and three
    coarse steps): on a narrower face the fine window around the foot also holds the top edge's
    image, and the two cannot be told apart."""
    dv = S.dv
    if S.valid < 0.5:
        return SideEvidence(S, [], [], 0.0, "the band lies mostly outside the image", search_mm)
    top = fill_nan(S.top)
    foot: np.ndarray | None = None
    face_w = 0.0
    if S.foot is not None and parallax_mm is not None and abs(parallax_mm) > max(4.0, 3.0 * dv, min_face_mm):
        foot, face_w = fill_nan(S.foot), abs(parallax_mm)
    thr = 0.25 * min_contrast
    lines_top = [
        ln for ln, _ in _lines(top, S.u, S.v, dv, max_angle_deg=max_angle_deg, thr=thr, min_support=min_support)
    ]
    cands = list(lines_top)
    if foot is not None:
        cands += [
            ln for ln, _ in _lines(foot, S.u, S.v, dv, max_angle_deg=max_angle_deg, thr=thr, min_support=min_support)
        ]
    far = _dedupe([c for c in cands if abs(c.v0) > search_mm], max(2.0, 1.5 * dv))
    cands = _dedupe([c for c in cands if abs(c.v0) <= search_mm], max(2.0, 1.5 * dv))
    ev = SideEvidence(S, lines_top, [], face_w, search_mm=search_mm)
    sums = (BandSums(top, S), None if foot is None else BandSums(foot, S))
    props = _propose_all(ev, *sums, cands, min_contrast, width_range_mm, strip_mm, near)
    why = None if props else "no straight edge along it"
    far_t = tuple(far) if props else ()
    return SideEvidence(
        S, lines_top, props, face_w, why, search_mm, sums, far_t, min_contrast, (width_range_mm, strip_mm, near)
    )


def _dedupe(lines: list, tol: float) -> list:
    out: list = []
    for ln in lines:
        if all(abs(ln.v0 - o.v0) > tol for o in out):
            out.append(ln)
    return out


def with_outer_proposals(
    ev: SideEvidence,
    width: float,
    *,
    search_mm: float,
    min_contrast: float,
    width_range_mm: tuple[float, float],
    strip_mm: float,
    tol: float,
) -> SideEvidence:
    """Add the proposals that take each top-band line for the outer top edge, ``width`` beyond.

    They are chosen with that width (within ±``tol``) only, so only those widths are scored."""
    if ev.reason is not None:
        return ev
    S = ev.samples
    if ev.sums is None:  # a bug: gather keeps them on every side it found lines on
        raise RuntimeError("with_outer_proposals: the side's band sums are missing")
    top, foot = ev.sums
    have = [p.line for p in ev.proposals]
    new = [ln.shifted(-width) for ln in ev.lines_top]
    new = [
        ln
        for ln in _dedupe(new, max(2.0, 1.5 * S.dv))
        if abs(ln.v0) <= search_mm and all(abs(ln.v0 - h.v0) > max(2.0, 1.5 * S.dv) for h in have)
    ]
    props = ev.proposals + _propose_all(ev, top, foot, new, min_contrast, width_range_mm, strip_mm, (width, tol))
    return replace(ev, proposals=props)


def step_windows_mm(dv: float) -> tuple[float, float]:
    """``(a, b)``: a step is scored between windows from ``a`` to ``b`` (mm) either side of its line,
    clear of the edge's blur (``a``, 1.5 coarse steps) and reaching 6 mm beyond; ``b`` is how far a
    proposal's edge may stand from the edge that scored it."""
    return 1.5 * dv, 1.5 * dv + 6.0


#: Widths are tried every WIDTH_STEP coarse steps (the step windows reach a few mm either way).
WIDTH_STEP = 2


def _edge_terms(step: np.ndarray, agree: np.ndarray, min_contrast: float) -> np.ndarray:
    """What a predicted edge adds to a proposal's score, element-wise: about 1 when it is there
    along the whole side, whatever its contrast (a glossy top may be barely brighter than its
    face), 0 when it is not."""
    s0 = _nan0(step)
    ok = np.isfinite(step) & (np.abs(s0) >= min_contrast) & (agree >= 0.5)
    return np.where(ok, agree * edge_weight(s0), 0.0)


def _nan0(x: np.ndarray) -> np.ndarray:
    """``x`` with NaN as 0 (``np.nan_to_num`` for the steps, which are finite or NaN, at a tenth of
    its overhead)."""
    return np.where(np.isnan(x), 0.0, x)


def edge_weight(step):
    """What an edge seen along the whole side adds to a proposal's score (``_edge_terms`` with every
    column agreeing): 0.7, and up to 0.3 more for its contrast (log light) up to 0.5."""
    return 0.7 + 0.3 * np.minimum(np.abs(step) / 0.5, 1.0)


def _propose_all(
    ev: SideEvidence, top: BandSums, foot, lines: list, min_contrast, width_range, strip_mm, near=None
) -> list:
    """Score proposed inner top edges (all of a side's at once): the edges found where the model puts
    the profile's edges, less the edges found inside its top face, which the model says is plain.
    ``near``: ``(width, tol)``, to score only the grid's widths that count as that width."""
    if not lines:
        return []
    S = ev.samples
    dv = S.dv
    a, b = step_windows_mm(dv)
    face_w = ev.face_w
    w_min = width_range[0]
    v0, slope, u_c = (np.array([getattr(ln, k) for ln in lines])[:, None] for k in ("v0", "slope", "u_c"))
    B = (v0 + slope * (top.u[None, :] - u_c) - S.v[0]) / dv  # (n_p, Nu) row of each line per column (Line.at)
    zero = np.zeros(1)
    # the inner top edge: the profile's top face beyond it, the inner face (or the table) before
    s_top, ag_top = top.steps(B, zero, a, min(b, face_w - a) if face_w > 0 else b, min(b, w_min - a))
    s_top, ag_top = s_top[:, 0], ag_top[:, 0]
    e_top = _edge_terms(s_top, ag_top, min_contrast)
    # the top face holds its level for a while (a painted line, a bar, a crack does not)
    hold = max(2 * dv, min(strip_mm, w_min - 3.0))
    s_far, _ = top.steps(B, zero, hold - dv, b, hold)
    s_far = s_far[:, 0]
    holds = np.isfinite(s_far) & (np.sign(s_far) == np.sign(s_top)) & (np.abs(s_far) >= 0.5 * np.abs(s_top))
    base = np.where(holds, e_top, 0.0)
    s_f = None
    if foot is not None:
        s_f, ag_f = foot.steps(B, zero, a, b, min(b, face_w - a))
        s_f = s_f[:, 0]
        base = base + _edge_terms(s_f, ag_f[:, 0], min_contrast)
    # the outer top edge, for every width
    widths = np.arange(width_range[0], width_range[1] + 1e-9, WIDTH_STEP * dv)
    step = WIDTH_STEP * dv if len(widths) > 1 else 0.0  # a grid of one width: within tol only
    if near is not None:
        widths = widths[near_width(widths, near[0], near[1], step)]
    s_o, ag_o = top.steps(B, widths, a, np.minimum(b, widths - a), b)
    wgt = _edge_terms(s_o, ag_o, min_contrast)
    # edges inside the top face (between the two top edges, clear of both): the running maximum
    # of the step across lines from 3a in, for every width
    t_in = np.arange(3 * a, width_range[1], WIDTH_STEP * dv)
    t_in = t_in[t_in <= (widths.max() if len(widths) else 0.0) - 3 * a + 1e-9]
    s_in, _ = top.steps(B, t_in, dv, dv + 3.0, dv + 3.0)
    run = np.maximum.accumulate(_nan0(np.abs(s_in)), axis=1)
    k_end = np.searchsorted(t_in, widths - 3 * a, side="right") - 1
    if len(t_in):
        inside = np.where(k_end[None, :] >= 0, run[:, np.clip(k_end, 0, len(t_in) - 1)], 0.0)
    else:  # a band too coarse to look inside a top face
        inside = np.zeros((len(lines), len(widths)))
    ref = np.minimum(np.abs(_nan0(s_top))[:, None], np.abs(_nan0(s_o)))
    pen = np.where(inside > np.maximum(2 * min_contrast, 0.6 * ref), 1.0, 0.0)
    out = []
    for k, ln in enumerate(lines):
        contrast = {"top": float(s_top[k])}
        if s_f is not None:
            contrast["foot"] = float(s_f[k])
        # the panel is placed near its design position: a weak prior, 0.5 at the search's end
        prior = -0.5 * (ln.v0 / ev.search_mm) ** 2
        out.append(Proposal(ln, float(base[k]), contrast, widths, s_o[k], wgt[k] - pen[k], prior, step))
    return out
