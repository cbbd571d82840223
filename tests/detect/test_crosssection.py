"""The cross-section's choices on bands whose edges are known (log light, no camera)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from formcheck.detect import width
from formcheck.detect.bands import Line, SideSamples
from formcheck.detect.coarse import gather, step_windows_mm
from formcheck.detect.crosssection import Section, choose, choose_all, width_candidates
from formcheck.detect.params import GuidedParams

P = GuidedParams()
DV = 1.5
V = np.arange(-96.5, 247.0 + DV / 2, DV)
U = np.linspace(80.0, 2000.0, 64)
KW = dict(search_mm=80.0, min_contrast=P.min_contrast, width_range_mm=(20.0, 150.0), strip_mm=P.strip_mm)


def _band(pieces, rng):
    """A band whose level (log light) is ``level`` from each ``v_from`` on, blurred by 1.5 mm, with noise."""
    prof = np.full(len(V), pieces[0][1])
    for v_from, level in pieces:
        prof[v_from <= V] = level
    k = np.exp(-0.5 * (np.arange(-3, 4) * DV / 1.5) ** 2)
    prof = np.convolve(np.pad(prof, 3, mode="edge"), k / k.sum(), mode="valid")
    return (prof[:, None] + 0.02 * rng.standard_normal((len(V), len(U)))).astype(np.float32)


def _evidence(top, foot=None, parallax=None, min_face_mm=0.0):
    S = SideSamples(U, V, DV, top, foot, 1.0)
    return gather(
        S,
        max_angle_deg=P.max_angle_deg,
        min_support=0.8 * P.min_fraction_seen,
        parallax_mm=parallax,
        min_face_mm=min_face_mm,
        **KW,
    )


GLOSSY = [(-1e9, 3.1), (60.0, 0.5), (92.0, 3.1)]  # top as bright as the concrete, a dark gap beyond
CLEAR = [(-1e9, 2.0), (0.0, 5.5), (60.0, 4.6)]
EDGES = {0: (60.0, 92.0), 1: (0.0, 60.0), 2: (60.0, 92.0), 3: (0.0, 60.0)}  # each side's straight edges
WIDE_MM = 8.0  # the fine stage's wide window (the coarse width's error it can follow)


def _fine_width_on_known_edges(spread=0.0):
    """A stand-in for the fine width (:func:`formcheck.detect.width.fine_width`), which needs an
    image, on bands whose edges are known: on each side whose section sees both top edges, the fine
    fits find the true edges nearest its inner and outer top edge within the wide window, and the
    side's width is their distance (``spread`` mm added to side 1's); ``(mean, std, sides)`` of at
    least two sides, else None."""

    def fine(img, bands, secs, z, gsd, p):
        got = []
        for k, s in enumerate(secs):
            if s.line is None or s.width_mm is None or not (s.seen("top", 0.1) and s.seen("outer", 0.1)):
                continue
            e = np.array(EDGES[k])
            inner, outer = e[np.argmin(np.abs(e - s.line.v0))], e[np.argmin(np.abs(e - s.line.v0 - s.width_mm))]
            if abs(inner - s.line.v0) <= WIDE_MM and abs(outer - s.line.v0 - s.width_mm) <= WIDE_MM and outer > inner:
                got.append(outer - inner + (spread if k == 1 else 0.0))
        if len(got) < 2:
            return None
        return float(np.mean(got)), max(float(np.std(got)) * np.sqrt(len(got)), 0.2), len(got)

    return fine


def _sides():
    rng = np.random.default_rng(3)
    return [_evidence(_band(b, rng)) for b in (GLOSSY, CLEAR, GLOSSY, CLEAR)]


def test_the_width_is_the_first_candidate_the_fine_fits_confirm(monkeypatch):
    """Two opposite sides have a glossy top as bright as the concrete before it (no inner top edge)
    and a dark 32 mm gap beyond the 60 mm profile; the other two show both top edges. The lines' own
    proposals favour a narrow width, at which the glossy sides take the gap for a dark-topped
    profile: its fine width (32 mm) lies beyond the step windows' reach of that candidate, so it is
    not confirmed. The next width is, and chosen again with its fine width (as the coarse stage
    does) every side stands on its inner top edge."""
    evs = _sides()
    cands = width_candidates(evs)
    assert cands[0] < 40.0 and any(50.0 <= c <= 65.0 for c in cands), cands
    fine = _fine_width_on_known_edges()
    monkeypatch.setattr(width, "fine_width", fine)
    w, secs = width.learn_width(None, evs, [None] * 4, [(0, 2), (1, 3)], -200.0, 1.0, 3.0, KW, P)
    assert w is not None and 50.0 <= w <= 65.0, w
    got = fine(None, None, secs, None, None, None)
    assert got is not None and abs(got[0] - 60.0) < 0.5, got
    secs = choose_all({"outline": evs}, {"outline": [(0, 2), (1, 3)]}, got[0], 2.0, KW)["outline"]
    assert all(s.line is not None and s.ambiguous is None and abs(s.line.v0) < 3.0 for s in secs)
    # the narrow width is what the old rule (the ranking's best) kept: the glossy sides on the gap
    narrow = choose_all({"outline": evs}, {"outline": [(0, 2), (1, 3)]}, cands[0], 3.0, KW)["outline"]
    assert abs(narrow[0].line.v0 - 60.0) < 3.0 and abs(narrow[2].line.v0 - 60.0) < 3.0


def test_a_width_the_sides_disagree_on_is_not_confirmed(monkeypatch):
    """Two sides whose fine widths lie millimetres apart measured two different things: the width is
    not confirmed, and the lines' own best is kept (whose glossy sides stay undecided, never moved
    to another edge by a width nothing confirmed)."""
    evs = _sides()
    monkeypatch.setattr(width, "fine_width", _fine_width_on_known_edges(spread=4.0))
    w, _ = width.learn_width(None, evs, [None] * 4, [(0, 2), (1, 3)], -200.0, 1.0, 3.0, KW, P)
    assert w == width_candidates(evs)[0]


def test_a_narrow_inner_face_lends_no_foot():
    """The table band is used only where the inner face's parallax exceeds the fine window: on a face a
    few millimetres wide the foot's window also holds the top edge's image."""
    rng = np.random.default_rng(4)
    top = _band([(-1e9, 2.5), (-8.0, 1.8), (0.0, 4.0), (60.0, 3.0)], rng)
    foot = _band([(-1e9, 2.5), (0.0, 1.8), (8.0, 4.0), (68.0, 3.0)], rng)
    narrow = _evidence(top, foot, parallax=-8.0, min_face_mm=9.5)
    assert narrow.face_w == 0.0
    assert all("foot" not in p.contrast for p in narrow.proposals)
    wide = _evidence(top, foot, parallax=-8.0, min_face_mm=6.0)
    assert wide.face_w == 8.0
    assert any("foot" in p.contrast for p in wide.proposals)


def test_an_ambiguous_side_keeps_the_other_explanation():
    """A faint profile at 0 and a bright profile-like structure 72 mm beyond (a fixed steel edge of
    about the profile's width): the edges alone prefer the far one, the placement prior the near one, so the
    side is ambiguous, and the section keeps the other explanation, decided, for the fine fits to
    weigh (:func:`formcheck.detect.side._by_fine_fits`)."""
    rng = np.random.default_rng(5)
    twin = [(-1e9, 2.0), (0.0, 2.3), (60.0, 2.0), (72.0, 5.5), (132.0, 2.0)]
    ev = _evidence(_band(twin, rng))
    sec = choose(ev, 60.0, 2.0)
    assert sec.line is not None and sec.alternative is not None
    alt = sec.alternative
    assert alt.ambiguous is None and alt.alternative is None and alt.line is not None
    edges = np.array([0.0, 72.0])  # the other explanation stands on another of the edges
    reach = step_windows_mm(DV)[1]  # a coarse line stands within the step windows of its edge
    assert np.min(np.abs(edges - alt.line.v0)) < reach and abs(alt.line.v0 - sec.line.v0) > 10.0
    assert alt.polarity and alt.width_mm is not None and alt.score <= sec.score  # scores with the priors
    assert sec.ambiguous is not None and "the edges alone put it" in sec.ambiguous


def test_a_side_with_one_explanation_has_no_alternative_worth_a_fit():
    rng = np.random.default_rng(6)
    sec = choose(_evidence(_band(CLEAR, rng)), 60.0, 2.0)
    assert sec.line is not None and abs(sec.line.v0) < 3.0 and sec.ambiguous is None
    assert sec.alternative is None or sec.runner_up < P.ambiguity * sec.score


def test_edges_that_tie_leave_the_choice_to_no_prior():
    """A profile at 0 and a profile-like structure of the same look 76 mm beyond: both explain their
    edges fully (scores alike), so only the placement prior would pick the near one. A prior may
    confirm, never decide: the side is ambiguous, whichever order the proposals came in."""
    rng = np.random.default_rng(7)
    twin = [(-1e9, 2.0), (0.0, 5.5), (60.0, 2.0), (76.0, 5.5), (136.0, 2.0)]
    ev = _evidence(_band(twin, rng))
    for props in (ev.proposals, ev.proposals[::-1]):
        sec = choose(replace(ev, proposals=props), 60.0, 2.0)
        assert sec.ambiguous is not None and sec.alternative is not None, sec


def test_a_width_seen_only_where_it_is_the_inner_face_is_not_confirmed():
    """Where the inner face's parallax is about the profile width, the face and the top edge pass for
    a profile top and its outer edge: such sides cannot confirm that width; a side whose face is
    hidden, or of another apparent width, can."""
    from types import SimpleNamespace

    both = Section(Line(0.0, 0.0, 1000.0), {"top": 0.5, "outer": -0.5}, {"top": 1, "outer": -1}, width_mm=66.0)
    top_only = Section(Line(0.0, 0.0, 1000.0), {"top": 0.5}, {"top": 1}, width_mm=66.0)
    face = [SimpleNamespace(face_w=f) for f in (66.7, 33.3, 66.7, 33.3)]
    told = width._told_from_the_face
    assert not told(face, [both, top_only, both, top_only], 66.0, 8.25, P)  # seen only on the 66.7 mm faces
    assert told(face, [both, both, both, top_only], 66.0, 8.25, P)  # and on a 33 mm face
    assert told(face, [both, top_only, both, top_only], 40.0, 8.25, P)  # a width that is no face's
    hidden = [SimpleNamespace(face_w=0.0)] * 4
    assert told(hidden, [both, top_only, both, top_only], 66.0, 8.25, P)


def test_one_line_alone_is_not_taken_for_either_top_edge():
    """A profile may have been set 60 mm inward, its outer top edge on the design line, its top as
    bright as the concrete before it. The image shows one line, at the design position: the inner
    top edge of a profile in place, or the outer one of the displaced profile. Nothing in the band
    tells, so only the placement prior would: the side is ambiguous, never a false pass."""
    rng = np.random.default_rng(8)
    ev = _evidence(_band([(-1e9, 4.0), (0.0, 1.5)], rng))
    secs = choose_all({"outline": [ev], "W1": [ev]}, {"outline": [], "W1": []}, 60.0, 2.0, KW)
    sec = secs["outline"][0]  # with the line as the outer edge too
    assert sec.line is not None and sec.ambiguous is not None, sec.line
    alt = sec.alternative
    assert alt is not None and alt.line is not None and abs(abs(alt.line.v0 - sec.line.v0) - 60.0) < 8.0
    # a box-out's one edge is the concrete's boundary: its far edge lies inside the box-out
    box = secs["W1"][0]
    assert box.ambiguous is None and box.line is not None and abs(box.line.v0) < 3.0
