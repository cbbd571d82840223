"""A band simulator for the cross-section's and the width's tests: bands whose edges are known
(log light, no camera)."""

from __future__ import annotations

import numpy as np

from formcheck.detect.bands import SideSamples
from formcheck.detect.coarse import gather
from formcheck.detect.params import GuidedParams

P = GuidedParams()
DV = 1.5
V = np.arange(-96.5, 247.0 + DV / 2, DV)
U = np.linspace(80.0, 2000.0, 64)
KW = dict(search_mm=80.0, min_contrast=P.min_contrast, width_range_mm=(20.0, 150.0), strip_mm=P.strip_mm)


def band(pieces, rng):
    """A band whose level (log light) is ``level`` from each ``v_from`` on, blurred by 1.5 mm, with noise."""
    prof = np.full(len(V), pieces[0][1])
    for v_from, level in pieces:
        prof[v_from <= V] = level
    k = np.exp(-0.5 * (np.arange(-3, 4) * DV / 1.5) ** 2)
    prof = np.convolve(np.pad(prof, 3, mode="edge"), k / k.sum(), mode="valid")
    return (prof[:, None] + 0.02 * rng.standard_normal((len(V), len(U)))).astype(np.float32)


def evidence(top, foot=None, parallax=None, min_face_mm=0.0):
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


def fine_width_on_known_edges(spread=0.0):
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


def sides():
    rng = np.random.default_rng(3)
    return [evidence(band(b, rng)) for b in (GLOSSY, CLEAR, GLOSSY, CLEAR)]
