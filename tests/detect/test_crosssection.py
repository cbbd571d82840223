"""The cross-section's choices on bands whose edges are known (log light, no camera)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from bandkit import CLEAR, DV, KW, P, band, evidence

from formcheck.detect.coarse import _propose_all, gather, step_windows_mm, with_outer_proposals
from formcheck.detect.crosssection import choose, choose_all


def test_a_narrow_inner_face_lends_no_foot():
    """The table band is used only where the inner face's parallax exceeds the fine window: on a face a
    few millimetres wide the foot's window also holds the top edge's image."""
    rng = np.random.default_rng(4)
    top = band([(-1e9, 2.5), (-8.0, 1.8), (0.0, 4.0), (60.0, 3.0)], rng)
    foot = band([(-1e9, 2.5), (0.0, 1.8), (8.0, 4.0), (68.0, 3.0)], rng)
    narrow = evidence(top, foot, parallax=-8.0, min_face_mm=9.5)
    assert narrow.face_w == 0.0
    assert all("foot" not in p.contrast for p in narrow.proposals)
    wide = evidence(top, foot, parallax=-8.0, min_face_mm=6.0)
    assert wide.face_w == 8.0
    assert any("foot" in p.contrast for p in wide.proposals)


def test_an_ambiguous_side_keeps_the_other_explanation():
    """A faint profile at 0 and a bright profile-like structure 72 mm beyond (a fixed steel edge of
    about the profile's width): the edges alone prefer the far one, the placement prior the near one, so the
    side is ambiguous, and the section keeps the other explanation, decided, for the fine fits to
    weigh (:func:`formcheck.detect.side._by_fine_fits`)."""
    rng = np.random.default_rng(5)
    twin = [(-1e9, 2.0), (0.0, 2.3), (60.0, 2.0), (72.0, 5.5), (132.0, 2.0)]
    ev = evidence(band(twin, rng))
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
    sec = choose(evidence(band(CLEAR, rng)), 60.0, 2.0)
    assert sec.line is not None and abs(sec.line.v0) < 3.0 and sec.ambiguous is None
    assert sec.alternative is None or sec.runner_up < P.ambiguity * sec.score


def test_edges_that_tie_leave_the_choice_to_no_prior():
    """A profile at 0 and a profile-like structure of the same look 76 mm beyond: both explain their
    edges fully (scores alike), so only the placement prior would pick the near one. A prior may
    confirm, never decide: the side is ambiguous, whichever order the proposals came in."""
    rng = np.random.default_rng(7)
    twin = [(-1e9, 2.0), (0.0, 5.5), (60.0, 2.0), (76.0, 5.5), (136.0, 2.0)]
    ev = evidence(band(twin, rng))
    for props in (ev.proposals, ev.proposals[::-1]):
        sec = choose(replace(ev, proposals=props), 60.0, 2.0)
        assert sec.ambiguous is not None and sec.alternative is not None, sec


def test_one_line_alone_is_not_taken_for_either_top_edge():
    """A profile may have been set 60 mm inward, its outer top edge on the design line, its top as
    bright as the concrete before it. The image shows one line, at the design position: the inner
    top edge of a profile in place, or the outer one of the displaced profile. Nothing in the band
    tells, so only the placement prior would: the side is ambiguous, never a false pass."""
    rng = np.random.default_rng(8)
    ev = evidence(band([(-1e9, 4.0), (0.0, 1.5)], rng))
    secs = choose_all({"outline": [ev], "W1": [ev]}, {"outline": [], "W1": []}, 60.0, 2.0, KW)
    sec = secs["outline"][0]  # with the line as the outer edge too
    assert sec.line is not None and sec.ambiguous is not None, sec.line
    alt = sec.alternative
    assert alt is not None and alt.line is not None and abs(abs(alt.line.v0 - sec.line.v0) - 60.0) < 8.0
    # a box-out's one edge is the concrete's boundary: its far edge lies inside the box-out
    box = secs["W1"][0]
    assert box.ambiguous is None and box.line is not None and abs(box.line.v0) < 3.0


def test_a_profile_beyond_the_search_is_not_outranked_by_its_own_inner_face():
    """A profile set 95 mm out, beyond the search (±80 mm): within the search, its inner face seen
    edge-on (dark, from where its foot appears on the top plane, 58 mm before it) poses as a
    profile's dark top with the true inner top edge as its outer one. The profile beyond explains
    the line that phantom rests on (its foot) and its edges explain the side as well: it is
    ambiguous, with no alternative to decide for (nothing beyond the search is chosen), at a learned
    width or a given one. Without the proposals beyond, the face would be measured."""
    rng = np.random.default_rng(9)
    top = band([(-1e9, 2.6), (37.0, 1.8), (95.0, 4.0), (150.0, 2.6)], rng)
    # on the table's band: the foot at 95, then the inner face and the top a parallax (58 mm) beyond
    foot = band([(-1e9, 2.6), (95.0, 1.8), (153.0, 4.0), (208.0, 2.6)], rng)
    ev = evidence(top, foot, parallax=-58.0)
    assert ev.beyond() and all(abs(q.line.v0) > KW["search_mm"] for q in ev.beyond())
    assert all(abs(q.line.v0) <= KW["search_mm"] for q in ev.proposals)
    for width in (None, 58.0, 55.0):
        sec = choose(ev, width, 3.0, roles_tie=True)
        assert sec.ambiguous is not None and "beyond the search" in sec.ambiguous, (width, sec)
        assert sec.alternative is None and abs(sec.runner_up_v0 - 95.0) < 3.0
        blind = choose(replace(ev, far=()), width, 3.0, roles_tie=True)
        assert blind.ambiguous is None and blind.line is not None and abs(blind.line.v0 - 37.0) < 3.0


def test_a_profile_set_inward_beyond_the_search_is_not_outranked_through_the_table_band():
    """A profile set a width inward beyond the search (inner top edge at -88 mm, width 60, its inner
    face 18 mm wide on the bands): on the table's band its top appears 18 mm outward, from -70 to
    -10, and its two ends pose as feet within the search. The one at -70 is chosen, with no other
    edge of its own to stand on than lines of that profile; the profile beyond explains the line as
    well (its top edge, seen on the table plane), so the side is ambiguous. Without the proposals
    beyond it would be measured 18 mm off the truth."""
    rng = np.random.default_rng(11)
    top = band([(-1e9, 1.8), (-88.0, 4.0), (-28.0, 2.5)], rng)
    foot = band([(-1e9, 2.5), (-88.0, 1.8), (-70.0, 4.0), (-10.0, 2.5)], rng)
    ev = evidence(top, foot, parallax=-18.0)
    assert any(abs(q.line.v0 + 88.0) < 3.0 for q in ev.beyond())
    sec = choose(ev, None, 3.0, roles_tie=True)
    assert sec.ambiguous is not None and "beyond the search" in sec.ambiguous, sec
    assert abs(sec.runner_up_v0 + 88.0) < 3.0
    blind = choose(replace(ev, far=()), None, 3.0, roles_tie=True)
    assert blind.ambiguous is None and blind.line is not None and abs(blind.line.v0 + 70.0) < 3.0


def test_the_same_edge_found_again_beyond_the_search_is_no_rival():
    """A profile standing at the search's end (79 mm out): should its inner top edge be found again
    just beyond (80.5 mm, the lines inside and beyond the search are told apart separately), that
    line explains the side as well as the choice, but it is the same edge, not another explanation
    (as :func:`choose` holds within the search)."""
    rng = np.random.default_rng(12)
    ev = evidence(band([(-1e9, 2.0), (79.0, 5.5), (139.0, 4.6)], rng))
    sec = choose(ev, 60.0, 3.0, roles_tie=True)
    assert sec.ambiguous is None and sec.line is not None and abs(sec.line.v0 - 79.0) < 3.0, sec
    again = replace(ev, far=(sec.line.shifted(80.5 - sec.line.v0),) + ev.far)
    assert again.beyond(60.0, 3.0)[0].score(60.0, 3.0)[0] - again.beyond(60.0, 3.0)[0].prior > 0.0
    assert choose(again, 60.0, 3.0, roles_tie=True) == sec


@pytest.mark.parametrize(
    "beyond, decided",
    [
        ([(118.0, 5.2), (121.0, 4.6), (170.0, 4.2)], True),  # a plotter line, a stain's edge
        ([(100.0, 5.5), (150.0, 3.0)], False),  # the pallet's fixed steel edge, profile-like
    ],
)
def test_what_lies_beyond_the_search_elsewhere_than_the_outer_top_edge_changes_no_choice(beyond, decided):
    """A profile in place, both top edges seen, and beyond the search lesser lines, or a structure
    that looks as much like a profile as it does (the pallet's fixed steel edge, 100 mm out): the
    lines beyond are scored, do not stand on the profile's outer top edge, and change nothing. (With
    the steel edge the side is ambiguous when the width is not known, as before: the profile's outer
    top edge and the steel edge's near one then pose as a profile 40 mm wide, within the search.)"""
    rng = np.random.default_rng(10)
    ev = evidence(band([*CLEAR, *beyond], rng))
    assert ev.beyond()
    for width in (None, 60.0):
        sec = choose(ev, width, 3.0, roles_tie=True)
        assert sec == choose(replace(ev, far=()), width, 3.0, roles_tie=True)
        if decided or width is not None:
            assert sec.ambiguous is None and sec.line is not None and abs(sec.line.v0) < 3.0, (width, sec)


def test_the_outer_proposals_score_only_the_widths_they_are_chosen_with():
    """``with_outer_proposals`` scores the grid's widths near the width it is given only: each new
    proposal's score with that width is the one the whole grid gives, and fewer widths are kept."""
    rng = np.random.default_rng(5)
    ev = evidence(band(CLEAR, rng))
    for width, tol in ((60.0, 2.0), (47.0, 3.0), (132.0, 2.0)):
        grown = with_outer_proposals(ev, width, tol=tol, **KW)
        new = grown.proposals[len(ev.proposals) :]
        assert new, "a top-band line proposes an outer top edge"
        full = _propose_all(
            ev, *ev.sums, [q.line for q in new], KW["min_contrast"], KW["width_range_mm"], KW["strip_mm"]
        )
        for q, f in zip(new, full):
            assert len(q.widths) < len(f.widths)
            assert q.score(width, tol) == f.score(width, tol)


def test_a_grid_of_one_width_counts_it_within_the_tolerance_only():
    """With one width tried (a design's width on a coarse band), a width counts as it within ±tol, not
    within half a step of a grid that has none, with or without the outer proposals' restriction."""
    kw = {**KW, "width_range_mm": (60.0, 61.0)}  # one width on a 1.5 mm band: 60
    S = evidence(band(CLEAR, np.random.default_rng(6))).samples
    ev = gather(S, max_angle_deg=P.max_angle_deg, min_support=0.8 * P.min_fraction_seen, parallax_mm=None, **kw)
    grown = with_outer_proposals(ev, 60.0, tol=1.0, **kw)
    for q in grown.proposals:
        assert len(q.widths) <= 1 and q.width_step == 0.0
        assert q.score(61.5, 1.0)[1] is None  # 1.5 mm off, beyond the tolerance
        assert len(q.widths) == 0 or q.score(60.5, 1.0)[1] == 60.0
