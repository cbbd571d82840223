"""Fine edge fits on a generated scene whose edges are known."""

from __future__ import annotations

import cv2
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from formcheck.design import edge_height_mm
from formcheck.detect.bands import Line, contour_bands
from formcheck.detect.params import GuidedParams
from formcheck.detect.subpixel import FineImage, central_differences, fine_halfwidth_mm, fine_two_pass
from formcheck.imaging.transfer import resolve
from formcheck.synth import Deviations, generate


def _top_side(design, camera):
    """An ideal scene and its first side: (scene, params, plane z, gsd, fine half-window, band, middle u)."""
    sc = generate(design, camera, Deviations())
    p = GuidedParams()
    z = edge_height_mm(design)
    gsd = camera.gsd_mm([*design.outline.corners_mm.mean(axis=0), z])
    band = contour_bands(design.outline)[0]
    return sc, p, z, gsd, fine_halfwidth_mm(gsd, p), band, 0.5 * band.length


def test_a_coarse_line_a_little_off_in_angle_still_finds_its_edge(design, camera):
    """The coarse search's angle is good to a step over the side: its line may stand more than the
    fine window off the edge at the side's ends, and the fit still follows the edge (it stays within
    the window at the middle), to the same line as from an exact start."""
    sc, p, z, gsd, h, band, um = _top_side(design, camera)

    def fit(line, sign):
        img = FineImage(sc.image, resolve(camera.transfer, sc.image.dtype), camera, {})
        return fine_two_pass(img, band, z, gsd, line, sign, p)

    sign = next(s for s in (1, -1) if fit(Line(0.0, 0.0, um), s)[2] is not None)  # the edge's polarity
    exact = fit(Line(0.0, 0.0, um), sign)[2]
    assert abs(exact["beta"] @ [1.0, um]) < 0.1  # the side stands on its design line
    slope = 1.4 * h / um  # the ends 1.4 windows off, the middle on the edge
    u, _, off = fit(Line(0.0, slope, um), sign)
    assert off is not None
    ui = u[off["inliers"]]
    assert np.max(np.abs(off["beta"] @ np.vstack([np.ones_like(ui), ui]) - slope * (ui - um))) > h
    assert abs((off["beta"] - exact["beta"]) @ [1.0, um]) < 0.05
    assert abs(off["beta"][1] - exact["beta"][1]) < 1e-4


def test_an_edge_already_fitted_is_not_fitted_again_from_a_nearby_line(design, camera):
    """A coarse line within half the fine window of an edge already fitted (the width pass's outer
    edge, asked for again with the finer width) gets that fit; one farther off is fitted anew."""
    sc, p, z, gsd, h, band, um = _top_side(design, camera)
    img = FineImage(sc.image, resolve(camera.transfer, sc.image.dtype), camera, {})
    sign = next(s for s in (1, -1) if fine_two_pass(img, band, z, gsd, Line(0.0, 0.0, um), s, p)[2] is not None)
    first = fine_two_pass(img, band, z, gsd, Line(0.0, 0.0, um), sign, p)
    near = fine_two_pass(img, band, z, gsd, Line(0.3 * h, 0.0, um), sign, p)
    assert near[2] is first[2]  # the same fit, not a new one
    far = fine_two_pass(img, band, z, gsd, Line(0.8 * h, 0.0, um), sign, p)
    assert far[2] is not first[2]
    assert abs((far[2]["beta"] - first[2]["beta"]) @ [1.0, um]) < 0.05  # the same edge, fitted again


def test_an_outer_edge_a_wrong_width_misses_is_found_in_the_wide_window(design, camera):
    """On an ideal scene (profile 60 mm wide), a section whose width is 1.5 fine windows too wide puts
    its outer top edge that far beyond the real one, outside the normal window: the wide window finds
    it, and its gap from the inner top edge says how far off (``side._outer_off``); with the right
    width there is no gap to report."""
    from formcheck.detect import side
    from formcheck.detect.combine import Fit
    from formcheck.detect.crosssection import Section

    sc, p, z, gsd, h, band, um = _top_side(design, camera)
    off = 1.5 * h
    img = FineImage(sc.image, resolve(camera.transfer, sc.image.dtype), camera, {})
    top = {s: fine_two_pass(img, band, z, gsd, Line(0.0, 0.0, um), s, p) for s in (1, -1)}
    s_top = next(s for s, f in top.items() if f[2] is not None)
    s_out = next(s for s in (1, -1) if fine_two_pass(img, band, z, gsd, Line(60.0, 0.0, um), s, p)[2] is not None)
    sec = Section(Line(0.0, 0.0, um), {"top": s_top, "outer": s_out}, {"top": s_top, "outer": s_out}, width_mm=60.0)
    clean = {"top": Fit(*top[s_top], z, gsd)}
    gap = side._outer_off(img, band, sec, clean, z, gsd, (60.0 + off, 0.2, 4), p)
    assert gap is not None and abs(gap[0] - off) < 0.2, (gap, off)
    assert side._outer_off(img, band, sec, clean, z, gsd, (60.0, 0.2, 4), p) is None


@settings(max_examples=60, deadline=None)
@given(
    h=st.integers(3, 40),
    w=st.integers(3, 40),
    seed=st.integers(0, 2**31 - 1),
    scale=st.sampled_from([1e-3, 1.0, 255.0, 1e4]),
)
def test_central_differences_are_opencvs_central_difference_bit_for_bit(h, w, seed, scale):
    """The gradient of a fine crop: what cv2.Sobel with a 1x3 kernel and scale 0.5 gives, with its
    default border (0 on the first and last rows and columns), to the last bit."""
    sm = (np.random.default_rng(seed).random((h, w)) * scale).astype(np.float32)
    gx, gy = central_differences(sm)
    assert gx.dtype == gy.dtype == np.float32
    assert np.array_equal(gx, cv2.Sobel(sm, cv2.CV_32F, 1, 0, ksize=1, scale=0.5))
    assert np.array_equal(gy, cv2.Sobel(sm, cv2.CV_32F, 0, 1, ksize=1, scale=0.5))
