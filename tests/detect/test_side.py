"""One side's line from the edges of its profile (:mod:`formcheck.detect.side`): the inner and outer
top edges combined, and their disagreement in the uncertainty; an ambiguous side decided by the fine
fits of its two explanations."""

from dataclasses import replace

import numpy as np
import pytest

from formcheck.detect import explanation, side
from formcheck.detect.bands import Band, Line
from formcheck.detect.combine import Fit, combine, lone_check
from formcheck.detect.crosssection import ROLE_NAMES, Section
from formcheck.detect.params import GuidedParams

U = np.linspace(20.0, 2980.0, 400)


def _fit(a, b, sd=0.05):
    """A clean fit of v = a + b·u with residual sd (mm) over a 3 m side."""
    X = np.column_stack([np.ones_like(U), U])
    return {
        "beta": np.array([a, b]),
        "cov": sd**2 * np.linalg.inv(X.T @ X),
        "wander": 0.0,
        "wander_excess": 0.0,
        "straight": 0.0,
        "u_in": U,
    }


def _both(d_mm, d_slope=0.0, width=(60.0, 0.2, 4)):
    top = _fit(1.0, 1e-4)
    outer = Fit(U, U, _fit(1.0 + width[0] + d_mm, 1e-4 + d_slope), -200.0, 1.5)
    return combine("top", top, {"outer": outer}, width, 1500.0)


def test_two_edges_that_agree_keep_their_combined_uncertainty():
    beta, cov, _, used = _both(0.0)
    assert used == ["top", "outer"] and beta[0] == pytest.approx(1.0)
    beta2, cov2, _, _ = _both(0.004)  # well within their uncertainties
    np.testing.assert_allclose(cov2, cov)


@pytest.mark.parametrize("d_mm", [0.5, -1.2])
def test_two_edges_that_disagree_widen_the_offset_by_the_birge_ratio(d_mm):
    """Beyond what their uncertainties (the fits', the width's) explain, the disagreement scales the
    standard uncertainty of the side's middle by |d| / sigma_d: twice the disagreement, twice it."""
    _, cov0, _, _ = _both(0.0)
    _, cov1, _, _ = _both(d_mm)
    _, cov2, _, _ = _both(2 * d_mm)
    J = np.array([1.0, 1500.0])  # the position at the side's middle, where the two are compared
    s0, s1, s2 = (np.sqrt(J @ c @ J) for c in (cov0, cov1, cov2))
    assert s1 > 3 * s0 and s2 == pytest.approx(2 * s1, rel=1e-6)
    assert cov1[1, 1] == pytest.approx(cov0[1, 1])  # the directions agree: the slope's is kept


def test_two_edges_at_different_angles_widen_the_slope():
    _, cov0, _, _ = _both(0.0)
    _, cov, _, _ = _both(0.0, d_slope=2e-4)  # 0.011° apart
    assert np.sqrt(cov[1, 1]) > 0.3 * 2e-4 > np.sqrt(cov0[1, 1])


@pytest.mark.parametrize("role", ["foot", "top"])
def test_a_side_carried_by_one_edge_is_widened_by_the_outer_edge_it_could_not_use(role):
    """The outer top edge was fitted but refused for a stretch off its line, the rest of it clean:
    where it disagrees with the one edge that carries the side beyond their uncertainties, the
    side's standard uncertainty at its middle grows to about the disagreement; where it agrees,
    nothing changes."""
    width = (60.0, 0.2, 4)
    lone = _fit(1.0, 1e-4)
    cov0 = np.array(lone["cov"])
    J = np.array([1.0, 1500.0])

    P = GuidedParams()

    def widened(d_mm, **bad):
        outer = {**_fit(1.0 + width[0] + d_mm, 1e-4), "n": 380, "rms": 0.05, "off_line": (0.05, 3.0), **bad}
        fits = {role: Fit(U, U, lone, 0.0, 1.5), "outer": Fit(U, U, outer, -200.0, 1.5)}
        return lone_check(lone["beta"], cov0, [role], fits, width, 1500.0, P)

    np.testing.assert_allclose(widened(0.05), cov0)  # within the width's 0.2 mm
    s1, s2 = (np.sqrt(J @ widened(d) @ J) for d in (1.6, 3.2))
    assert 1.5 < s1 < 1.6 and 3.1 < s2 < 3.2  # the disagreement less what the width's 0.2 mm explains
    assert widened(1.6)[1, 1] == cov0[1, 1]  # the direction is not touched
    # an outer edge refused for its residual, not a stretch off its line, says nothing
    np.testing.assert_allclose(widened(3.2, rms=2.0, off_line=None), cov0)
    # a side carried by two edges is left as it is
    both = lone_check(lone["beta"], cov0, [role, "outer"], {}, width, 1500.0, P)
    np.testing.assert_allclose(both, cov0)


# ------------------------------------------------------------------ an ambiguous side, decided finely
def _res(reason=None, **diag):
    return side.SideResult(reason, beta=None if reason else np.array([0.0, 0.0]), diag=diag)


ONE_FACE = _res(height={"height_mm": 200.1})
ONE_WIDTH = _res(width_gap=(0.3, 1.0))
NOT_FACE = _res("its inner top edge and its inner foot imply a profile -40 mm off", not_one_face=True)
NOT_WIDTH = _res(width_gap=(2.5, 1.0))  # measured, but its top edges stand 2.5 mm off the width
WORN = _res(width_gap=(1.4, 1.0))  # off by more than one limit, less than two: a worn true profile may
LONE = _res()  # one edge: says nothing of the profile


@pytest.mark.parametrize(
    "res, one, not_one",
    [
        (ONE_FACE, True, False),
        (ONE_WIDTH, True, False),
        (NOT_FACE, False, True),
        (NOT_WIDTH, False, True),
        (WORN, False, False),
        (LONE, False, False),
    ],
)
def test_what_makes_one_profile(res, one, not_one):
    assert explanation.one_profile(res) is one
    assert (explanation.not_one_profile(res) is not None) is not_one


def _ambiguous():
    alt = Section(Line(75.0, 0.0, 1500.0), {"top": 1.0}, {"top": 1}, score=2.0, width_mm=60.0)
    return Section(
        Line(0.0, 0.0, 1500.0),
        {"top": 0.5},
        {"top": 1},
        score=1.8,
        runner_up=2.0,
        width_mm=60.0,
        runner_up_v0=75.0,
        ambiguous="two edges",
        alternative=alt,
    )


@pytest.mark.parametrize(
    "near, far, measured_on",
    [
        (ONE_FACE, NOT_WIDTH, 0.0),
        (NOT_FACE, ONE_WIDTH, 75.0),
        (ONE_FACE, ONE_WIDTH, None),
        (ONE_FACE, WORN, None),
        (LONE, NOT_FACE, None),
        (NOT_FACE, NOT_WIDTH, None),
    ],
)
def test_an_ambiguous_side_is_measured_only_where_one_explanation_is_a_profile_and_the_other_is_not(
    monkeypatch, near, far, measured_on
):
    """Measured on one explanation only when its edges make one profile and the other's clearly do
    not; otherwise the side keeps its reason (ambiguous), whatever the priors preferred."""
    got = {0.0: near, 75.0: far}

    def fake(img, band, sec, *a):
        assert sec.ambiguous is None and sec.runner_up == 0.0  # each measured as if decided
        return got[sec.line.v0]

    monkeypatch.setattr(side, "_measure_section", fake)
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(None, band, _ambiguous(), (-40.0, 30.0), -200.0, 1.0, 1.0, (60.0, 0.2, 4), GuidedParams())
    if measured_on is None:
        assert r.reason is not None and r.reason.startswith("ambiguous"), r.reason
    else:
        assert r is not got[measured_on] and r.reason is None and r.diag is not None
        assert "is refused" in r.diag["decided_by"] and r.notes and "two explanations" in r.notes[-1]
        assert f"{75.0 - 2 * measured_on:+.0f} mm away" in r.diag["decided_by"]


def _carried(gap=None, **edges):
    """A measured explanation carried by the given edges at the side's middle (top-plane v, mm; an
    outer edge as the diagnostics give it, less the width), its two top edges ``gap`` off the width."""
    names = {"top": "inner top edge", "outer": "outer top edge"}
    fits = {r: {"rms_mm": 0.2, "n": 500, "v_mid_mm": v} for r, v in edges.items()}
    return _res(fits=fits, edges_used=[names[r] for r in edges], **({} if gap is None else {"width_gap": gap}))


@pytest.mark.parametrize(
    "near_outer_mm, face, measured_on",
    [
        (0.0, (-40.0, 30.0), 0.0),  # the far one's face would be seen from +35 to +75 mm: the near one's outer
        # top edge (60 mm less the width, at +60) stands inside it, so that face is not there
        (-24.0, (-40.0, 30.0), None),  # at +36, within a fine window of the face's far end: says nothing
        (0.0, (None, None), None),  # the inner faces hidden: no face to hide anything
        ("worn", (-40.0, 30.0), None),  # its own top edges stand 2.5 mm off the width: it refutes itself
        ("far face", (-40.0, 30.0), None),  # the far one's foot found, a face of the design's height: that
        # face is there, and the near one's "edge" is something on it
    ],
)
def test_an_explanation_whose_inner_face_would_hide_the_others_edge_is_refused(
    monkeypatch, near_outer_mm, face, measured_on
):
    """The pallet's fixed steel edge, lower than the profiles, seen on the profile tops' plane a
    parallax beyond them: its top edges pass for a profile's, but the inner face such a profile
    would show lies where the true profile's outer top edge is measured cleanly."""
    near = _carried((2.5, 1.0), top=1.0, outer=0.0) if near_outer_mm == "worn" else _carried(outer=0.0)
    if isinstance(near_outer_mm, float):
        near = _carried(outer=near_outer_mm)
    far = _carried(top=75.0)
    if near_outer_mm == "far face":
        far = replace(far, diag={**far.diag, "height": {"height_mm": 200.3}})
    got = {0.0: near, 75.0: far}
    monkeypatch.setattr(side, "_measure_section", lambda img, band, sec, *a: got[sec.line.v0])
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(None, band, _ambiguous(), face, -200.0, 1.0, 1.0, (60.0, 0.2, 4), GuidedParams())
    if measured_on is None:
        assert r.reason is not None and r.reason.startswith("ambiguous"), r.reason
    else:
        assert r.reason is None and r.diag is not None
        assert "+75 mm away, is refused: its inner face" in r.diag["decided_by"]
        assert "would hide the other's outer top edge measured at +60.0 mm" in r.diag["decided_by"]


FAR_FITS = {"top": {"rms_mm": 0.3, "n": 100, "v_mid_mm": 75.0}, "foot": {"rms_mm": 0.6, "n": 100, "v_mid_mm": 75.5}}
OUTER_15 = {"outer": {"rms_mm": 0.3, "n": 100, "v_mid_mm": 15.0}}  # the outer top edge at +75, less the width
TOP = ["inner top edge"]
NEAR_FOOT = {"foot": {"rms_mm": 0.4, "n": 100, "v_mid_mm": 16.0}}  # its "foot" on the table, seen at -84


@pytest.mark.parametrize(
    "near, far, measured_on",
    [
        # the far one's top edge and foot make a face: its foot, seen at +75.5 - 100 mm, lies inside
        # the face the near one (carried by its outer edge alone, no profile) would show, -85 to +15
        (_res(fits=OUTER_15, edges_used=["outer top edge"]), _res(fits=FAR_FITS, edges_used=TOP, height={}), 75.0),
        # ... also with a highlight beside its outer top edge: its foot confirms its inner one
        (
            _res(fits=OUTER_15, edges_used=["outer top edge"]),
            _res(fits=FAR_FITS, edges_used=TOP, height={}, width_gap=(4.2, 1.3)),
            75.0,
        ),
        # a foot that makes no profile with its top edge (no face of the design's height) says nothing
        (_res(fits=OUTER_15, edges_used=["outer top edge"]), _res(fits=FAR_FITS), None),
        # its top edges disagree and no foot stands by them: it refutes itself
        (
            _res(fits=OUTER_15, edges_used=["outer top edge"]),
            _res(fits={"top": FAR_FITS["top"]}, edges_used=TOP, width_gap=(4.2, 1.3)),
            None,
        ),
        # the near one makes one profile (its foot and outer edge agree): a line on a true face can
        # stand where the far one puts its foot, so the face argument does not outweigh it
        (
            _res(fits={**OUTER_15, **NEAR_FOOT}, edges_used=["outer top edge"], width_gap=(1.0, 1.35)),
            _res(fits=FAR_FITS, edges_used=TOP, height={}),
            None,
        ),
        # each face would hide the other's edge (the near one's top edge, at +30, lies in the far one's)
        (
            _res(fits={"top": {"rms_mm": 0.3, "n": 100, "v_mid_mm": 30.0}}, edges_used=["inner top edge"]),
            _res(fits=FAR_FITS, edges_used=TOP, height={}),
            None,
        ),
    ],
)
def test_an_explanation_whose_inner_face_would_hide_the_others_foot_is_refused(monkeypatch, near, far, measured_on):
    """An explanation that makes no profile, whose inner face, seen from -85 to +15 mm on the top
    plane (a parallax of 100 mm), would hide the foot of another that makes one (+75.5 mm on the
    table, seen at -24.5 mm): that face is not there. Never against an explanation that makes one
    profile itself, nor where each face would hide the other's edge."""
    got = {0.0: near, 75.0: far}
    monkeypatch.setattr(side, "_measure_section", lambda img, band, sec, *a: got[sec.line.v0])
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(None, band, _ambiguous(), (-100.0, 30.0), -200.0, 1.0, 1.0, (60.0, 0.2, 4), GuidedParams())
    if measured_on is None:
        assert r.reason is not None and r.reason.startswith("ambiguous"), r.reason
    else:
        assert r.reason is None and r.diag is not None and r is not got[measured_on]
        assert (
            "-75 mm away, is refused: its inner face, which would be seen from -85.0 to +15.0 mm"
            in r.diag["decided_by"]
        )
        assert "would hide the other's inner foot measured at -24.5 mm" in r.diag["decided_by"]


def test_an_outer_edge_beside_the_width_refutes_nothing_where_the_foot_stands_by_the_top_edge():
    fits = {"top": {"v_mid_mm": 0.0}, "foot": {"v_mid_mm": 0.5}, "outer": {"v_mid_mm": -4.2}}
    highlight = _res(fits=fits, width_gap=(4.2, 1.3), height={})
    assert explanation.foot_confirms_top(highlight.diag, 1.3)
    assert explanation.not_one_profile(highlight) is None and explanation.one_profile(highlight)
    far_foot = _res(fits={**fits, "foot": {"v_mid_mm": 3.0}}, width_gap=(4.2, 1.3), height={})
    assert not explanation.foot_confirms_top(far_foot.diag, 1.3)
    assert explanation.not_one_profile(far_foot) is not None
    unclean = _res(fits=fits, width_gap=(4.2, 1.3), not_found_finely=["foot"])
    assert explanation.not_one_profile(unclean) is not None
    # found only in the wide window: nothing clean stands where the outer edge would be
    elsewhere = _res(fits=fits, outer_elsewhere=(4.7, 1.0), height={}, not_found_finely=["outer"])
    assert explanation.foot_confirms_top(elsewhere.diag, 1.0)
    assert explanation.not_one_profile(elsewhere) is not None


def _odd_top(foot_mm, **diag):
    """Refused by its own edges: its inner top edge stands 2.3 mm off the width from its outer one
    (limit 1.0 mm), with its foot ``foot_mm`` from the top edge (the outer edge, less the width, at
    +2.3 mm)."""
    fits = {"top": {"v_mid_mm": 0.0}, "foot": {"v_mid_mm": foot_mm}, "outer": {"v_mid_mm": 2.3}}
    return _res(
        "its inner and outer top edges stand +2.3 mm off the profile's width", fits=fits, width_gap=(2.3, 1.0), **diag
    )


def test_an_inner_top_edge_off_the_others_refutes_nothing_where_its_foot_and_outer_edge_agree():
    """Its foot and outer top edge agree as one profile's: the top edge's fit is the odd one (a
    chamfer, residue along it). The side is not measured on it (its own refusal stands), but it is
    a profile there, which another explanation cannot take as refuted."""
    agree = _odd_top(2.4)
    assert explanation.foot_and_outer_agree(agree.diag) and not explanation.foot_confirms_top(agree.diag, 1.0)
    assert explanation.off_the_width(agree.diag) is not None  # the side's own refusal
    assert explanation.not_one_profile(agree) is None
    for odd in (_odd_top(3.6), _odd_top(2.4, not_found_finely=["foot"]), _odd_top(2.4, not_found_finely=["outer"])):
        assert not explanation.foot_and_outer_agree(odd.diag)
        assert explanation.not_one_profile(odd) is not None


WHOLE = _res(
    fits={"top": {"v_mid_mm": 75.0}, "foot": {"v_mid_mm": 75.1}, "outer": {"v_mid_mm": 74.9}},
    height={"height_mm": 200.1},
    width_gap=(-0.1, 1.0),
)


def test_a_whole_profile_is_three_clean_edges_that_make_one():
    assert explanation.whole_profile(WHOLE)
    assert not explanation.whole_profile(ONE_FACE) and not explanation.whole_profile(ONE_WIDTH)
    assert not explanation.whole_profile(replace(WHOLE, diag={**WHOLE.diag, "width_gap": (1.4, 1.0)}))
    assert not explanation.whole_profile(replace(WHOLE, diag={**WHOLE.diag, "not_found_finely": ["foot"]}))
    agree = _odd_top(2.4)
    assert explanation.not_one_profile(agree) is None
    assert explanation.not_one_profile(agree, against_whole=True) is not None


@pytest.mark.parametrize(
    "foot_mm, far, measured_on", [(2.4, ONE_FACE, None), (3.6, ONE_FACE, 75.0), (2.4, WHOLE, 75.0)]
)
def test_a_profile_whose_top_edge_is_the_odd_one_leaves_the_side_ambiguous(monkeypatch, foot_mm, far, measured_on):
    """Two explanations 75 mm apart: the far one's top edge and foot make a face; the near one is
    refused by its own edges, its top edge 2.3 mm off the others. Where its foot and outer edge agree
    (the case of a realistic L-wall's short side, measured a profile width off with U 0.17 mm on
    the far one, its "foot" the near one's top edge), both are profiles and the side is not measured;
    where they do not, the near one is no profile and the far one is measured. Against a far one
    all three of whose edges make one profile, two of three agreeing do not hold."""
    got = {0.0: _odd_top(foot_mm), 75.0: far}
    monkeypatch.setattr(side, "_measure_section", lambda img, band, sec, *a: got[sec.line.v0])
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(None, band, _ambiguous(), (None, None), -200.0, 1.0, 1.0, (60.0, 0.2, 4), GuidedParams())
    if measured_on is None:
        assert r.reason is not None and r.reason.startswith("ambiguous"), r.reason
    else:
        assert r.reason is None and "is refused: its edges stand +2.3 mm off" in r.diag["decided_by"]


@pytest.mark.parametrize(
    "forced, far, measured_on",
    [("auto", NOT_WIDTH, 0.0), ("rising", NOT_WIDTH, 0.0), ("falling", NOT_WIDTH, None), ("falling", ONE_FACE, 75.0)],
)
def test_a_forced_polarity_holds_for_a_side_the_fine_fits_decide(monkeypatch, forced, far, measured_on):
    """The near explanation's inner top edge rises, the far one's falls; the near one's edges make one
    profile. With the polarity forced to falling, the near one is no explanation at all: the side is
    measured on the far one only if its own edges make one profile, and never on an edge of the
    other sign."""
    amb = _ambiguous()
    amb = replace(amb, alternative=replace(amb.alternative, polarity={"top": -1}))
    got = {0.0: ONE_FACE, 75.0: far}

    def fake(img, band, sec, *a):
        return got[sec.line.v0]

    monkeypatch.setattr(side, "_measure_section", fake)
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    p = GuidedParams(polarity=forced)
    r = side.measure_side(None, band, amb, (-40.0, 30.0), -200.0, 1.0, 1.0, (60.0, 0.2, 4), p)
    if measured_on is None:
        assert r.reason is not None and r.reason.startswith("ambiguous"), r.reason
    else:
        assert r.reason is None and r.diag is not None
        assert f"{75.0 - 2 * measured_on:+.0f} mm away" in r.diag["decided_by"]


ELSEWHERE = _res(outer_elsewhere=(6.5, 1.0))  # its outer top edge found 6.5 mm off the width, in the wide window


def test_an_outer_edge_found_clearly_off_the_width_is_no_profile_of_this_width():
    assert explanation.not_one_profile(ELSEWHERE) is not None
    assert not explanation.one_profile(ELSEWHERE)


@pytest.mark.parametrize(
    "score, contrast, decides", [(1.21, 0.54, True), (2.5, 0.54, False), (1.6, 0.1, True), (1.9, 0.1, False)]
)
def test_a_side_its_misplaced_outer_edge_decided_is_ambiguous(score, contrast, decides):
    """The coarse windows credited the near explanation with an outer top edge that the fine fit finds
    6.5 mm off the width: where that edge's share of the score (at most 0.7 + 0.3 of its contrast to
    0.5) is what set it above the other explanation (1.03), the side is ambiguous; where the near
    one wins without it (a weak outer edge's share is smaller), it is measured as it was."""
    sec = replace(_ambiguous(), ambiguous=None, score=score, runner_up=1.03, contrast={"top": 1.0, "outer": contrast})
    why = side._outer_elsewhere(sec, sec.alternative, ELSEWHERE)
    assert (why is not None) is decides
    if decides:
        assert why.startswith("ambiguous") and "+6.5 mm off the profile's width" in why and "+75 mm away" in why
    assert side._outer_elsewhere(sec, sec.alternative, ONE_FACE) is None  # nothing found elsewhere


@pytest.mark.parametrize("far, measured_on", [(ONE_FACE, 75.0), (LONE, None)])
def test_a_side_decided_by_a_misplaced_outer_edge_goes_to_the_other_explanation_if_it_is_a_profile(
    monkeypatch, far, measured_on
):
    """Such a side is decided by the fine fits of both explanations: the near one, its outer edge
    clearly off the width, is no profile of this width; the far one is measured if its own edges make
    one profile, else the side stays ambiguous, with the misplaced edge as the reason."""
    got = {0.0: ELSEWHERE, 75.0: far}

    def fake(img, band, sec, *a):
        return got[sec.line.v0]

    monkeypatch.setattr(side, "_measure_section", fake)
    sec = replace(_ambiguous(), ambiguous=None, score=1.21, runner_up=0.9, contrast={"top": 1.0, "outer": 0.54})
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(None, band, sec, (-40.0, 30.0), -200.0, 1.0, 1.0, (60.0, 0.2, 4), GuidedParams())
    if measured_on is None:
        assert r.reason is not None and "off the profile's width" in r.reason
    else:
        assert r.reason is None and "-75 mm away" in r.diag["decided_by"]  # the near one, refused


UNFOUND = _res(not_found_finely=["foot"])  # its top edge measured cleanly, the credited foot not found finely


@pytest.mark.parametrize(
    "score, contrast, missing, decides",
    [
        (1.27, 0.6, ["foot"], True),
        (2.4, 0.6, ["foot"], False),
        (1.5, 0.1, ["foot"], True),
        (1.9, 0.1, ["foot"], False),
        (1.9, 0.1, ["top", "foot"], True),  # the inner top edge too: 1.0 + 0.76 of the score
    ],
)
def test_a_side_decided_by_an_edge_the_fine_fit_does_not_find_is_in_doubt(score, contrast, missing, decides):
    """The coarse search credited the near explanation with its inner foot (a flange's end, a shadow
    passes for it in millimetre windows), which the fine fit does not find: where that edge's share
    of the score is what set it above the other explanation (0.86), the side is in doubt."""
    sec = replace(_ambiguous(), ambiguous=None, score=score, runner_up=0.86, contrast={"top": 0.6, "foot": contrast})
    why = side._unconfirmed(sec, _res(not_found_finely=missing))
    assert (why is not None) is decides
    if decides:
        names = " and ".join({"top": "inner top edge", "foot": "inner foot"}[r] for r in missing)
        assert why.startswith(f"ambiguous: its {names}, credited") and "not found by the fine fit" in why
    assert side._unconfirmed(sec, ONE_FACE) is None  # every credited edge found
    assert side._unconfirmed(sec, _res("no edge", not_found_finely=missing)) is None  # refused anyway


@pytest.mark.parametrize(
    "mine, far, outcome",
    [
        (UNFOUND, ONE_FACE, "ambiguous"),  # the other's edges make one profile, its own do not: in doubt
        (UNFOUND, LONE, "alike"),  # neither a profile, the other better seen once the foot is gone
        (replace(UNFOUND, diag={**UNFOUND.diag, "height": {"height_mm": 200.0}}), ONE_FACE, "kept"),  # both profiles
        (UNFOUND, NOT_FACE, "kept"),
        (replace(NOT_WIDTH, diag={**NOT_WIDTH.diag, "not_found_finely": ["foot"]}), ONE_FACE, "other"),  # refuted
    ],
)
def test_a_side_in_doubt_is_refused_only_where_the_other_explanation_is_a_profile(monkeypatch, mine, far, outcome):
    """A side whose credited edge the fine fit does not find keeps its measurement unless the other
    explanation, measured finely, makes one profile while its own edges do not (then: ambiguous,
    never the wrong edge with a small U)."""
    got = {0.0: mine, 75.0: far}
    monkeypatch.setattr(side, "_measure_section", lambda img, band, sec, *a: got[sec.line.v0])
    sec = replace(_ambiguous(), ambiguous=None, score=1.27, runner_up=0.86, contrast={"top": 0.6, "foot": 0.6})
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(None, band, sec, (-40.0, 30.0), -200.0, 1.0, 1.0, (60.0, 0.2, 4), GuidedParams())
    if outcome == "kept":
        assert r is mine
    elif outcome == "alike":
        assert r.reason is not None and "seen about as well as this one (scores 2.00 and 0.27)" in r.reason, r.reason
    elif outcome == "other":  # its own edges refute it, the other's make one profile: measured on that one
        assert r.reason is None and r.diag is not None and "-75 mm away, is refused" in r.diag["decided_by"]
    else:
        assert r.reason is not None and "not found by the fine fit" in r.reason, r.reason


@pytest.mark.parametrize(
    "runner_up, other, alike",
    [
        (0.86, LONE, (0.27, 0.86)),  # the other lost nothing: far better seen than what is left of its own
        (0.25, LONE, (0.27, 0.25)),  # 0.25 >= 0.85 * 0.27
        (0.2, LONE, None),  # less well seen than the side's own
        (1.25, _res(not_found_finely=["top"]), (0.27, 0.25)),  # its own top edge (1.0) lost as well
        (0.86, _res(not_found_finely=["top"]), None),  # 0.86 - 1.0 < 0.85 * 0.27
        (0.86, ONE_FACE, None),  # a profile: the one-profile test decides, not this
        (-0.5, LONE, None),  # the other's is lower still
        (0.86, _res("edge not found along its length"), None),  # not measured
    ],
)
def test_two_explanations_left_alike_by_the_fine_fits(runner_up, other, alike):
    """The side's own explanation (score 1.27), credited with a foot (contrast 0.6: 1.0 of its
    score) that the fine fit does not find, is left with 0.27; the other one, the coarse runner-up
    (its score the side's ``runner_up``, as :func:`formcheck.detect.crosssection.choose` makes it),
    measured on its one edge, keeps its score less what it lost the same way. At least 0.85 of the
    side's own: the two are alike, and the side is ambiguous (where neither makes one profile)."""
    sec = replace(_ambiguous(), ambiguous=None, score=1.27, runner_up=runner_up, contrast={"top": 0.6, "foot": 0.6})
    alt = replace(sec.alternative, score=runner_up, contrast={"top": 1.0})
    assert alt.score <= sec.score  # the other is the runner-up: never above the side's own
    got = explanation.seen_alike(sec, UNFOUND, alt, other, 0.85)
    if alike is None:
        assert got is None
    else:
        assert got == pytest.approx(alike)
    assert explanation.seen_alike(sec, ONE_FACE, alt, LONE, 0.85) is None  # its own a profile
    # nothing of its own left (a placement prior below zero, its only credited edge not found):
    # alike whatever the other's, since a ratio of scores below zero says nothing
    nothing = replace(sec, score=0.9, runner_up=min(runner_up, 0.9))
    alt_n = replace(alt, score=nothing.runner_up)
    assert explanation.seen_alike(nothing, UNFOUND, alt_n, LONE, 0.85) == pytest.approx((-0.1, nothing.runner_up))


def test_two_explanations_each_refuted_by_the_others_argument_leave_the_side_ambiguous(monkeypatch):
    """Both make a face of the design's height, and both were credited with an outer top edge that
    the fine fits found only well off the width: each refutes the other alike, and the order in
    which they are looked at must not pick one."""
    far = _res(height={"height_mm": 199.0}, outer_elsewhere=(5.1, 1.0), not_found_finely=["outer"])
    near = _res(height={"height_mm": 201.0}, outer_elsewhere=(4.7, 1.0), not_found_finely=["outer"])
    assert explanation.one_profile(near) and explanation.not_one_profile(near) is not None
    got = {0.0: near, 75.0: far}
    monkeypatch.setattr(side, "_measure_section", lambda img, band, sec, *a: got[sec.line.v0])
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(None, band, _ambiguous(), (None, None), -200.0, 1.0, 1.0, (60.0, 0.2, 4), GuidedParams())
    assert r.reason is not None and r.reason.startswith("ambiguous"), r.reason
    got[75.0] = ONE_FACE  # the far one unrefuted: measured on it
    r = side.measure_side(None, band, _ambiguous(), (None, None), -200.0, 1.0, 1.0, (60.0, 0.2, 4), GuidedParams())
    assert r.reason is None and "is refused: its edges stand +4.7 mm off" in r.diag["decided_by"]


@pytest.mark.parametrize("confirmed, measured", [(False, False), (True, True)])
def test_a_side_carried_by_its_outer_edge_alone_needs_a_confirmed_width(monkeypatch, confirmed, measured):
    """Its inner top edge has no clean fit, its outer one does: the side stands a width inside it. A
    width the fine fits did not confirm (two sides that disagree by more than a profile's tolerance)
    may be off by millimetres, or be another pair of edges: the side is then not measured, with the
    reason; with a confirmed width it is."""
    outer = {**_fit(61.0, 1e-4), "n": 380, "rms": 0.05, "off_line": None, "inliers": np.arange(400)}
    monkeypatch.setattr(side, "_fit_roles", lambda *a: {"outer": Fit(U, U, outer, -200.0, 1.5)})
    monkeypatch.setattr(side, "local_effects", lambda cov, *a: (cov, []))

    class _Cam:
        def project(self, pts):
            return np.zeros((len(pts), 2))

    img = type("Img", (), {"camera": _Cam()})()
    sec = Section(Line(1.0, 0.0, 1500.0), {"outer": -0.8}, {"outer": -1}, score=1.0, width_mm=60.0)
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    width = (60.0, 1.2, 2, confirmed)
    r = side.measure_side(img, band, sec, (None, None), -200.0, 1.5, 1.5, width, GuidedParams())
    if measured:
        assert r.reason is None and r.diag["edges_used"] == ["outer top edge"] and r.beta[0] == pytest.approx(1.0)
    else:
        assert r.reason is not None and "learned (60.0 mm) but not confirmed by the fine fits" in r.reason, r.reason


@pytest.mark.parametrize(
    "contrast, score, top_fit, foot_mm, reason",
    [
        ({"top": 0.02, "foot": -0.9}, 1.5, None, 3.0, None),  # no top edge seen: the foot alone, well seen
        ({"top": 0.02, "foot": -0.9}, 1.0, None, 0.0, "too weakly seen"),
        ({"top": 0.6, "foot": -0.9}, 1.5, None, 1.0, None),  # where the coarse search put it
        ({"top": 0.6, "foot": -0.9}, 1.5, None, 3.0, "+3.0 mm from where the coarse search put it"),
        ({"top": 0.6, "foot": -0.9}, 1.5, "ragged", -3.0, "-3.0 mm from where the coarse search put it"),
        ({"top": 0.6, "foot": -0.9}, 1.5, "clean", 0.0, None),  # both found: a face, measured on its top edge
    ],
)
def test_a_foot_alone_does_not_carry_a_side_whose_seen_top_edge_the_fine_fit_misses(
    monkeypatch, contrast, score, top_fit, foot_mm, reason
):
    """A side measured on its inner foot alone: where the cross-section is well seen. Where the coarse
    search saw a top edge that the fine fit does not find, only where the foot stands where the
    coarse search put it (within its step windows' inner end, 1.5 coarse steps: 2.25 mm here):
    beyond, it is another edge on the table. The border of the profile's own shadow, 3.3 mm beyond
    the coarse line and 7 mm inside the true foot, carried a realistic rectangle's side (U 0.24 mm),
    and with its opposite side 8 mm off, the height passed (test_guided_realistic)."""
    clean = {**_fit(1.0, 1e-4), "n": 380, "rms": 0.05, "off_line": None, "inliers": np.arange(400)}
    foot = {**clean, "beta": np.array([1.0 + foot_mm - 1e-4 * 1500.0, 1e-4])}  # foot_mm off at the middle
    fits = {"foot": Fit(U, U, foot, 0.0, 1.5)}
    if top_fit == "clean":
        fits["top"] = Fit(U, U, clean, -200.0, 1.5)
    elif top_fit == "ragged":
        fits["top"] = Fit(U, U, {**clean, "rms": 5.0}, -200.0, 1.5)
    monkeypatch.setattr(side, "_fit_roles", lambda *a: fits)
    monkeypatch.setattr(side, "local_effects", lambda cov, *a: (cov, []))
    monkeypatch.setattr(side, "_height", lambda *a: None)  # a face of the design's height where both fit

    class _Cam:
        def project(self, pts):
            return np.zeros((len(pts), 2))

    img = type("Img", (), {"camera": _Cam()})()
    pol = {r: (1 if c > 0 else -1) for r, c in contrast.items()}
    sec = Section(Line(1.0, 1e-4, 1500.0), contrast, pol, score=score, width_mm=None)
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(img, band, sec, (-40.0, 30.0), -200.0, 1.5, 1.5, None, GuidedParams())
    if reason is None:
        used = ["inner top edge"] if top_fit == "clean" else ["inner foot"]
        assert r.reason is None and r.diag["edges_used"] == used, r.reason
    else:
        assert r.reason is not None and reason in r.reason, r.reason


@pytest.mark.parametrize(
    "d_mm, foot_mm, measured",
    [(0.5, None, True), (6.0, None, False), (6.0, 0.3, True), (6.0, 4.0, False), (6.0, -4.0, False)],
)
def test_top_edges_that_are_not_one_profiles_need_their_foot_to_be_measured(monkeypatch, d_mm, foot_mm, measured):
    """Its inner and outer top edges both fit cleanly, ``d_mm`` off the profile's width. Within twice
    what one profile's two edges may disagree, the side is measured on both (their disagreement
    widens its uncertainty); beyond it, one of them is another edge, and the side is measured only
    where a clean foot stands within that of the inner top edge (``foot_mm`` from it: one vertical
    face, and the outer "edge" is something on the top face, a highlight), else not at all, with
    the reason."""
    clean = {**_fit(1.0, 1e-4), "n": 380, "rms": 0.05, "off_line": None, "inliers": np.arange(400)}
    fits = {
        "top": Fit(U, U, clean, -200.0, 1.5),
        "outer": Fit(U, U, {**clean, "beta": np.array([61.0 + d_mm, 1e-4])}, -200.0, 1.5),
    }
    if foot_mm is not None:
        fits["foot"] = Fit(U, U, {**clean, "beta": np.array([1.0 + foot_mm, 1e-4])}, 0.0, 1.5)
    monkeypatch.setattr(side, "_fit_roles", lambda *a: fits)
    monkeypatch.setattr(side, "local_effects", lambda cov, *a: (cov, []))
    monkeypatch.setattr(side, "_height", lambda *a: None)  # the face's own check is not this test's

    class _Cam:
        def project(self, pts):
            return np.zeros((len(pts), 2))

    img = type("Img", (), {"camera": _Cam()})()
    contrast = {"top": 0.9, "foot": 0.9, "outer": -0.8}
    sec = Section(Line(1.0, 0.0, 1500.0), contrast, {"top": 1, "foot": 1, "outer": -1}, score=1.5, width_mm=60.0)
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(img, band, sec, (-40.0, 30.0), -200.0, 1.5, 1.5, (60.0, 0.2, 4, True), GuidedParams())
    if measured:
        assert r.reason is None and r.diag["edges_used"] == ["inner top edge", "outer top edge"], r.reason
    else:
        assert r.reason is not None and "no foot within that of the inner one confirms it" in r.reason, r.reason
        # the top edge less (the outer one less the width)
        assert "-6.0 mm off the profile's width from each other (limit ±2.0 mm)" in r.reason


@pytest.mark.parametrize(
    "width, outer_term, runner_up, outer_fit, top, measured, role",
    [
        (None, 0.9, 0.8, False, -0.06, False, "top"),  # no fine width: the outer edge that chose it is not measured
        ((41.0, 2.5, 2, False), 0.9, 0.8, False, -0.06, False, "top"),  # learned, not confirmed
        ((41.0, 0.2, 2, True), 0.9, 0.8, False, -0.06, True, "top"),  # confirmed: the outer edge is the profile's
        (None, 0.9, 0.3, False, -0.06, True, "top"),  # its own edges beat the runner-up without the outer one
        (None, 0.0, 0.8, False, -0.06, True, "top"),  # chosen without an outer edge
        ((41.0, 2.5, 2, False), 0.9, 0.8, True, -0.06, True, "top"),  # the outer edge measured too: the width gap
        (
            None,
            0.9,
            0.8,
            False,
            -0.3,
            True,
            "top",
        ),  # an inner top edge of clear contrast is a profile's in its own right
        (None, 0.9, 0.8, False, -0.5, False, "foot"),  # a foot, however clear: a rebar line on the table poses as one
        ((41.0, 0.2, 2, True), 0.9, 0.8, False, -0.5, True, "foot"),  # at a confirmed width it is the profile's
    ],
)
def test_a_side_chosen_for_an_outer_edge_at_an_unconfirmed_width_must_be_told_without_it(
    monkeypatch, width, outer_term, runner_up, outer_fit, top, measured, role
):
    """The coarse choice credited an outer top edge a width beyond its inner one (score 1.39, of which
    0.9 is the outer edge's). Where that width is not the design's nor confirmed finely, the edge may
    be the true inner top edge, and the "inner" one the ends of magnets standing in the panel (a
    realistic rectangle's side, set 38 mm out, was measured 39.7 mm inside it, U 0.19 mm). Where the
    inner top edge is barely seen (below twice the least contrast), the side's own edges must then
    beat the runner-up (0.8) without the outer one, as a decided side's do (by the ambiguity ratio,
    0.85). So must a side carried by its foot, however clear: found by ``validate --scene gross``
    (scene 3, the bottom side 30 mm out), a rebar line on the table posed as the foot of a profile
    whose outer top edge, at a learned width of 56 mm (the true one is 76), was where the true
    profile's inner face begins: measured 76 mm inside the truth."""
    clean = {**_fit(1.0, 1e-4), "n": 380, "rms": 0.05, "off_line": None, "inliers": np.arange(400)}
    fits = {role: Fit(U, U, clean, -200.0 if role == "top" else 0.0, 1.5)}
    if outer_fit:
        w = width[0] if width else 41.0
        fits["outer"] = Fit(U, U, {**clean, "beta": np.array([1.0 + w, 1e-4])}, -200.0, 1.5)
    monkeypatch.setattr(side, "_fit_roles", lambda *a: fits)
    monkeypatch.setattr(side, "local_effects", lambda cov, *a: (cov, []))
    monkeypatch.setattr(side, "_outer_off", lambda *a: None)  # not found in the wide window either
    monkeypatch.setattr(side, "_outer_seen", lambda *a: 0.95 if outer_fit else None)  # the outer edge's length

    class _Cam:
        def project(self, pts):
            return np.zeros((len(pts), 2))

    img = type("Img", (), {"camera": _Cam()})()
    contrast = {role: top, "outer": 1.33}
    pol = {r: (1 if c > 0 else -1) for r, c in contrast.items()}
    sec = Section(
        Line(1.0, 1e-4, 1500.0),
        contrast,
        pol,
        score=1.39,
        runner_up=runner_up,
        width_mm=41.0 if outer_term else None,
        outer_term=outer_term,
    )
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    r = side.measure_side(img, band, sec, (None, None), -200.0, 1.5, 1.5, width, GuidedParams())
    if measured:
        assert r.reason is None and ROLE_NAMES[role] in r.diag["edges_used"], r.reason
    else:
        assert r.reason is not None and r.reason.startswith("ambiguous: its cross-section was chosen for an outer"), (
            r.reason
        )
        seen = "barely seen (contrast -0.06)" if role == "top" else "rests on its inner foot (contrast -0.50)"
        assert seen in r.reason and "(scores 0.49 and 0.80)" in r.reason


@pytest.mark.parametrize(
    "seen_top, seen_outer, confirmed, measured",
    [
        (0.40, 0.84, False, False),  # magnet ends along 40 % of the side, the true edge along 84 %
        (0.55, 0.84, False, True),  # two edges seen alike (0.65 of it): one profile's
        (0.40, None, False, True),  # the outer edge not found at all: nothing to compare with
        (0.40, 0.84, True, True),  # a confirmed width: the outer edge is the profile's
    ],
)
def test_a_side_chosen_for_an_outer_edge_at_an_unconfirmed_width_is_seen_along_the_side_as_that_edge(
    monkeypatch, seen_top, seen_outer, confirmed, measured
):
    """One profile's two top edges run together (what lies on its top hides both); a phantom's stop
    where the magnets that make it stop. A realistic rectangle's right side, set 8 mm out, was measured
    on magnet ends of clear contrast (-0.57) seen along 40 % of it, with a rebar line under them as its
    foot (a face of the design's height), 39 mm inside the truth: the outer edge its choice credited
    (the true inner top edge) is found along 84 % of it. The carrying edge must be seen along at least
    0.6 of what the outer one is."""
    n_top = int(round(seen_top * 400))
    top = {**_fit(1.0, 1e-4), "n": n_top, "rms": 0.05, "off_line": None, "inliers": np.arange(n_top)}
    monkeypatch.setattr(side, "_fit_roles", lambda *a: {"top": Fit(U, U, top, -200.0, 1.5)})
    monkeypatch.setattr(side, "local_effects", lambda cov, *a: (cov, []))
    monkeypatch.setattr(side, "_outer_off", lambda *a: None)
    monkeypatch.setattr(side, "_outer_seen", lambda *a: seen_outer)

    class _Cam:
        def project(self, pts):
            return np.zeros((len(pts), 2))

    img = type("Img", (), {"camera": _Cam()})()
    sec = Section(
        Line(1.0, 1e-4, 1500.0),
        {"top": -0.57, "outer": 1.6},
        {"top": -1, "outer": 1},
        score=1.94,
        runner_up=0.57,
        width_mm=38.0,
        outer_term=0.95,
    )
    band = Band(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 3000.0)
    width = (38.0, 2.5, 2, confirmed)
    r = side.measure_side(img, band, sec, (None, None), -200.0, 1.5, 1.5, width, GuidedParams())
    if measured:
        assert r.reason is None and r.diag["edges_used"] == ["inner top edge"], r.reason
    else:
        assert r.reason is not None and "seen along 84% of the side, its inner top edge along 40% only" in r.reason, (
            r.reason
        )
