"""Where other sides' edges appear in a side's band (:mod:`formcheck.detect.foreign`), and the
choice that sets aside the proposals standing on them (:func:`formcheck.detect.crosssection.choose_all`)."""

from __future__ import annotations

import numpy as np
import pytest
from bandkit import KW, band, evidence
from hypothesis import given, settings
from hypothesis import strategies as st

from formcheck.detect.bands import Band, Line
from formcheck.detect.crosssection import choose, choose_all
from formcheck.detect.foreign import ForeignEdge, coincides, foreign_edges

CENTRE = np.array([0.0, 0.0, -1000.0])
TARGET = Band(np.array([0.0, 300.0]), np.array([1.0, 0.0]), np.array([0.0, -1.0]), 600.0)  # toward -y
SOURCE = Band(np.array([-100.0, 100.0]), np.array([1.0, 0.0]), np.array([0.0, 1.0]), 800.0)  # toward +y


def _edges(face_seen=True, width=60.0, source=SOURCE):
    src = [("the outline's top side", source, Line(0.0, 0.0, 400.0), -200.0, face_seen, width)]
    return {e.what: e for e in foreign_edges(TARGET, -200.0, src, CENTRE, 300.0)}


def test_another_sides_edges_appear_where_the_camera_sees_them():
    """The source's inner top edge at y = 100 on its own plane (z = -200, that of the target), its
    outer one 60 mm beyond (y = 160), and its foot (y = 100 on the table) seen on the plane z = -200
    at y = 100·(800/1000) = 80: in the target band (v toward -y from y = 300) at 200, 140 and 220."""
    got = _edges()
    assert set(got) == {
        f"the {r} of the outline's top side" for r in ("inner top edge", "outer top edge", "inner foot")
    }
    for role, v in (("inner top edge", 200.0), ("outer top edge", 140.0), ("inner foot", 220.0)):
        e = got[f"the {role} of the outline's top side"]
        assert e.line.at(300.0) == pytest.approx(v) and e.line.slope == pytest.approx(0.0, abs=1e-12)
        # the source covers the whole target side; its foot, seen nearer the nadir, up to 560 mm
        assert e.u_range == ((0.0, 560.0) if role == "inner foot" else (0.0, 600.0))


def test_a_hidden_face_shows_no_foot_and_a_crossing_side_shows_nothing():
    assert not any("foot" in w for w in _edges(face_seen=False))
    assert not any("outer" in w for w in _edges(width=None))
    across = Band(np.array([50.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 0.0]), 800.0)
    assert _edges(source=across) == {}


@settings(max_examples=60, deadline=None)
@given(
    cx=st.floats(-2000, 2000),
    cy=st.floats(-2000, 2000),
    h=st.floats(2000, 8000),
    y_src=st.floats(-400, 400),
    angle=st.floats(-3.0, 3.0),
    z_src=st.floats(-300, -100),
    z=st.floats(-300, -100),
    u=st.floats(0, 600),
)
def test_a_foreign_line_lies_on_the_rays_through_its_edge(cx, cy, h, y_src, angle, z_src, z, u):
    """Any point of a foreign line in the target band (on its plane z), followed back along the
    camera's ray to the plane of the edge it came from, lands on that edge: the inner top edge and
    the outer one (60 mm beyond) on the source's plane z_src, the foot on the table."""
    C = np.array([cx, cy, -h])
    a = np.radians(angle)
    d = np.array([np.cos(a), np.sin(a)])
    src = Band(np.array([-200.0, y_src]), d, np.array([-d[1], d[0]]), 1200.0)
    got = foreign_edges(TARGET, z, [("s", src, Line(0.0, 0.0, 0.0), z_src, True, 60.0)], C, 300.0)
    assert len(got) == 3
    for e in got:
        v_src, z_edge = {"inner top edge": (0.0, z_src), "outer top edge": (60.0, z_src), "inner foot": (0.0, 0.0)}[
            e.what.removeprefix("the ").removesuffix(" of s")
        ]
        p = TARGET.start + u * TARGET.d + e.line.at(u) * TARGET.m  # on the plane z
        t = (z_edge - C[2]) / (z - C[2])
        back = C[:2] + (p - C[:2]) * t  # where its ray meets the edge's plane
        assert abs((back - src.start) @ src.m - v_src) < 1e-6, e.what


def test_a_box_out_beside_the_outline_sees_its_foot_before_it():
    """The bench pallet's layout: the outline's left side at x = 200 (its profile outward, toward -x),
    a box-out's left side at x = 400 (its profile inward of the opening, toward +x), the camera
    4.7 m to the right, 7 m up, and 200 mm profiles. The outline's face, turned to the camera, has
    its foot seen on the box-out's plane at x = 4900 - 4700 * 6800/7000 = 334.3 mm: 65.7 mm before
    the box-out's side; its top edges at -200 and -260 mm."""
    C = np.array([4900.0, 1200.0, -7000.0])
    box = Band(np.array([400.0, 1100.0]), np.array([0.0, -1.0]), np.array([1.0, 0.0]), 600.0)
    outline = Band(np.array([200.0, 2200.0]), np.array([0.0, -1.0]), np.array([-1.0, 0.0]), 2000.0)
    src = [("the outline's left side", outline, Line(0.0, 0.0, 1000.0), -200.0, True, 60.0)]
    got = {e.what.split(" of ")[0]: e.line.at(300.0) for e in foreign_edges(box, -200.0, src, C, 300.0)}
    assert got["the inner foot"] == pytest.approx(-(400.0 - (4900.0 - 4700.0 * 6800.0 / 7000.0)))
    assert got["the inner top edge"] == pytest.approx(-200.0) and got["the outer top edge"] == pytest.approx(-260.0)


def test_a_line_is_another_sides_edge_only_along_half_the_side():
    e = ForeignEdge(Line(-67.0, 0.0, 300.0), (0.0, 600.0), "the inner foot of the outline's left side")
    assert coincides(Line(-65.0, 0.0, 300.0), e, 600.0, 5.0)
    assert not coincides(Line(-50.0, 0.0, 300.0), e, 600.0, 5.0)
    assert coincides(Line(-62.0, -0.02, 300.0), e, 600.0, 9.9)  # at a small angle, near along most of it
    assert not coincides(Line(-67.0, 0.2, 300.0), e, 600.0, 9.9)  # crossing it
    short = ForeignEdge(e.line, (0.0, 200.0), e.what)
    assert not coincides(Line(-67.0, 0.0, 300.0), short, 600.0, 5.0)  # it covers a third of the side


TWIN = [(-1e9, 2.0), (0.0, 5.5), (60.0, 2.0), (76.0, 5.5), (136.0, 2.0)]  # a profile at 0, one alike 76 mm beyond


def test_a_rival_on_another_sides_edge_is_set_aside():
    """A band shows a profile at 0 and a structure of the same look 76 mm beyond: by the edges alone a
    tie, which the placement prior may not decide (ambiguous). Where the camera model puts another
    side's edge at 77 mm (the foot of the outline's profile beside a box-out, seen on the box-out's
    plane), the rival is that side's, and the side is decided; where it puts one at 0, on the side's
    own best, the side is ambiguous, with the reason."""
    rng = np.random.default_rng(7)
    ev = evidence(band(TWIN, rng))
    alone = choose_all({"D1": [ev]}, {"D1": []}, 60.0, 2.0, KW)["D1"][0]
    assert alone.ambiguous is not None  # the tie
    for at, decided in ((77.0, True), (0.0, False)):
        fe = ForeignEdge(Line(at, 0.0, 1040.0), (0.0, 2080.0), "the inner foot of the outline's left side")
        sec = choose_all({"D1": [ev]}, {"D1": []}, 60.0, 2.0, KW, {"D1": [([fe], 2080.0)]})["D1"][0]
        assert sec.line is not None
        if decided:
            assert sec.ambiguous is None and abs(sec.line.v0) < 3.0, sec
        else:
            assert (
                sec.ambiguous is not None and "stands where the inner foot of the outline's left side" in sec.ambiguous
            )
    assert choose(ev, 60.0, 2.0).ambiguous is not None  # the plain choice is unchanged


@pytest.fixture(scope="module")
def bench_pallet_scene():
    from formcheck.devtools.bench import _bench_pallet
    from formcheck.synth import SceneOptions, default_camera, generate_pallet

    pallet = _bench_pallet()
    cam = default_camera(pallet, image_size=(4000, 3000), height_mm=7000)
    return pallet, cam, generate_pallet(pallet, cam, options=SceneOptions(kind="ideal", seed=2)).image


def test_a_box_out_beside_the_outline_is_measured_on_an_ideal_scene(bench_pallet_scene, monkeypatch):
    """`make bench`'s pallet, as designed: the box-out D00 stands 200 mm from its element's left side,
    whose face's foot appears 66 mm before the box-out's left side, as clear as its top edge. With
    the other sides' edges known, every side of D00 is measured, on its own edge; without them, that
    side is ambiguous (the edges alone tie, and the prior may not decide)."""
    import formcheck.detect.guided as gd

    pallet, cam, img = bench_pallet_scene
    e0 = pallet.elements[0]
    det = gd.detect(img, cam, e0)
    m = det.contours["D00"]
    assert m.reason is None and m.x is not None
    sides = det.diagnostics["sides"]["D00"]
    assert all(sd.get("edges_used") for sd in sides.values()), sides
    # nominal: each on its own top edge, at the design line (not another edge, centimetres off)
    assert all(abs(sd["fits"]["top"]["v_mid_mm"]) < 1.0 for sd in sides.values()), sides
    monkeypatch.setattr(gd, "_outline_edges", lambda *a: {})
    left = gd.detect(img, cam, e0).diagnostics["sides"]["D00"]["left"]
    assert not left.get("edges_used") and abs(left["runner_up_v0_mm"] + 68.0) < 3.0, left
