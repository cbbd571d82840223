"""Where the edges of an element's other sides appear in a side's band.

A box-out near the element's edge sees, in its band on the plane of its top edges, the edges of the
outline's profile beside it: that profile's top edges, and the foot of its inner face where that
face is in view, seen on the box-out's plane a parallax away from where it stands. Such a line
passes for a box-out's top edge as well as the true one, and the placement prior would decide
between them (which it may not: ``docs/detector.md``, step 5). The camera model says where those
edges appear, from the other side's chosen line: a proposal whose inner top edge runs along one of
them takes its score from that side's edge, not this side's (:func:`set_aside`); a side whose own
best proposal does cannot be told from it (ambiguous). (Only the top plane's band and the
proposals' inner top edges are checked: a foreign line credited to a proposal as its foot or as its
outer edge is not recognised, which leaves such a side as ambiguous as before.)

Frames: table millimetres; a band's ``(u, v)`` as in :class:`formcheck.detect.bands.Band`; a
point at height ``z`` (negative above the table) appears on the plane ``z'`` where the camera's ray
through it crosses that plane (a homothety about the camera's nadir).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bands import Band, Line

__all__ = ["ForeignEdge", "foreign_edges", "set_aside", "coincides"]

#: Sides at most this far from parallel (degrees) can show each other's edges as lines along them.
PARALLEL_DEG = 5.0


@dataclass(frozen=True)
class ForeignEdge:
    """Another side's edge as it appears in a band: its line, the stretch of the band it covers
    (``u`` from, to; mm) and what it is (for the report)."""

    line: Line
    u_range: tuple[float, float]
    what: str


def _on_plane(xy: np.ndarray, z_from: float, z_to: float, centre: np.ndarray) -> np.ndarray:
    """Table points (N, 2) at height ``z_from`` where they appear on the plane ``z_to``, (N, 2)."""
    t = (z_to - centre[2]) / (z_from - centre[2])
    return centre[:2] + (np.asarray(xy, float) - centre[:2]) * t


def foreign_edges(band: Band, z: float, sources, centre_mm, u_c: float) -> list[ForeignEdge]:
    """The other sides' edges as lines in ``band`` on the plane ``z``.

    Parameters
    ----------
    band : Band
        The side's band.
    z : float
        The plane of its top edges, mm.
    sources : iterable of tuple
        ``(name, band, line, z, face_seen, width)`` of every other side chosen: its band, its inner
        top edge's line there (or None), its top plane (mm), whether its inner face is in view, and
        the profile width (mm, or None). Each gives its inner top edge, its outer top edge (with a
        width) and its inner foot (z = 0, with the face in view).
    centre_mm : array_like, shape (3,)
        The camera centre in the table frame.
    u_c : float
        The ``u`` the lines are referred to (the band's proposals').

    Returns
    -------
    list of ForeignEdge
        For the sources parallel to the side (within :data:`PARALLEL_DEG`) and overlapping it.
    """
    C = np.asarray(centre_mm, float)
    out = []
    for name, b, line, z_src, face_seen, width in sources:
        if line is None or abs(float(b.d @ band.d)) < np.cos(np.radians(PARALLEL_DEG)):
            continue
        u = np.array([0.0, b.length])
        edges = [("inner top edge", line, z_src), ("inner foot", line, 0.0)]
        if width is not None:
            edges.append(("outer top edge", line.shifted(width), z_src))
        for role, ln, zz in edges:
            if role == "inner foot" and not face_seen:
                continue
            xy = b.start + u[:, None] * b.d + ln.at(u)[:, None] * b.m
            q = _on_plane(xy, zz, z, C) - band.start
            uu, vv = q @ band.d, q @ band.m
            if abs(uu[1] - uu[0]) < 1e-9:
                continue
            slope = (vv[1] - vv[0]) / (uu[1] - uu[0])
            lo, hi = max(0.0, float(min(uu))), min(band.length, float(max(uu)))
            if hi <= lo:  # beside the side, not along it
                continue
            out.append(
                ForeignEdge(
                    Line(float(vv[0] + slope * (u_c - uu[0])), float(slope), u_c),
                    (lo, hi),
                    f"the {role} of {name}",
                )
            )
    return out


def coincides(line: Line, edge: ForeignEdge, length: float, tol_mm: float) -> bool:
    """Whether ``line`` runs within ``tol_mm`` of the foreign edge along at least half the side's
    ``length`` (a line that only crosses it, or meets it along a short stretch, is not that edge; one
    at a small angle to it that stays that near along half the side takes its score from it)."""
    lo, hi = edge.u_range
    if length <= 0 or hi - lo < 0.5 * length:
        return False
    u = np.linspace(lo, hi, 33)
    near = np.abs(line.at(u) - edge.line.at(u)) <= tol_mm
    return bool(np.mean(near) * (hi - lo) >= 0.5 * length)


def set_aside(lines: list[Line], edges: list[ForeignEdge], length: float, tol_mm: float) -> list[ForeignEdge | None]:
    """For each line, the foreign edge it coincides with (:func:`coincides`), else None."""
    return [next((e for e in edges if coincides(ln, e, length, tol_mm)), None) for ln in lines]
