"""The profile width learned from the sides, and its confirmation by the fine fits
(:mod:`formcheck.detect.width`), on bands whose edges are known."""

from __future__ import annotations

from types import SimpleNamespace

from bandkit import KW, P, fine_width_on_known_edges, sides

from formcheck.detect import width
from formcheck.detect.bands import Line
from formcheck.detect.crosssection import Section, choose_all, width_candidates


def test_the_width_is_the_first_candidate_the_fine_fits_confirm(monkeypatch):
    """Two opposite sides have a glossy top as bright as the concrete before it (no inner top edge)
    and a dark 32 mm gap beyond the 60 mm profile; the other two show both top edges. The lines' own
    proposals favour a narrow width, at which the glossy sides take the gap for a dark-topped
    profile: its fine width (32 mm) lies beyond the step windows' reach of that candidate, so it is
    not confirmed. The next width is, and chosen again with its fine width (as the coarse stage
    does) every side stands on its inner top edge."""
    evs = sides()
    cands = width_candidates(evs)
    assert cands[0] < 40.0 and any(50.0 <= c <= 65.0 for c in cands), cands
    fine = fine_width_on_known_edges()
    monkeypatch.setattr(width, "fine_width", fine)
    w, secs, _, ok = width.learn_width(None, evs, [None] * 4, [(0, 2), (1, 3)], -200.0, 1.0, 3.0, KW, P)
    assert w is not None and 50.0 <= w <= 65.0 and ok, w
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
    evs = sides()
    monkeypatch.setattr(width, "fine_width", fine_width_on_known_edges(spread=4.0))
    w, _, _, ok = width.learn_width(None, evs, [None] * 4, [(0, 2), (1, 3)], -200.0, 1.0, 3.0, KW, P)
    assert w == width_candidates(evs)[0] and not ok


def test_a_width_seen_only_where_it_is_the_inner_face_is_not_confirmed():
    """Where the inner face's parallax is about the profile width, the face and the top edge pass for
    a profile top and its outer edge: such sides cannot confirm that width; a side whose face is
    hidden, or of another apparent width, can."""
    both = Section(Line(0.0, 0.0, 1000.0), {"top": 0.5, "outer": -0.5}, {"top": 1, "outer": -1}, width_mm=66.0)
    top_only = Section(Line(0.0, 0.0, 1000.0), {"top": 0.5}, {"top": 1}, width_mm=66.0)
    face = [SimpleNamespace(face_w=f) for f in (66.7, 33.3, 66.7, 33.3)]
    told = width._told_from_the_face
    assert not told(face, [both, top_only, both, top_only], 66.0, 8.25, P)  # seen only on the 66.7 mm faces
    assert told(face, [both, both, both, top_only], 66.0, 8.25, P)  # and on a 33 mm face
    assert told(face, [both, top_only, both, top_only], 40.0, 8.25, P)  # a width that is no face's
    hidden = [SimpleNamespace(face_w=0.0)] * 4
    assert told(hidden, [both, top_only, both, top_only], 66.0, 8.25, P)
