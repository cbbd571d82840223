"""Realistic pallet scenes: a dirty factory table around an exactly rendered formwork.

The test bed that keeps formcheck's model-guided edge detector honest. Around the exact
formwork of :func:`formcheck.synth.scene.scene_faces` it draws what the reference paper
(sections 4 and 5.2) found on real factory images, where rebar, magnets, shadows and stains
produced so many false corners that a Harris-based method failed:

1. a brushed, mottled steel table with concrete stains (lighter) and oil marks (darker);
2. painted plotter lines, some a few centimetres inside the true outline (the classic
   "wrong edge nearby" trap) and others elsewhere on the pallet;
3. a rebar mesh on spacers, through the camera (parallax included), kept inside the panel;
4. shuttering magnets outside the profiles (some riding on the profile tops near their outer
   edge), magnets pressed against the profiles' inner faces (on the concrete side) and
   embedded parts (electrical boxes, anchors) inside the panel;
5. shadows: soft and hard ones crossing the formwork, the long soft shadow of a crane beam
   out of view, and the profiles' own shadow on the table along one or two sides;
6. the pallet's fixed steel edge: a steel bar along table x a few centimetres outward of the
   top profile, and the hall floor beyond the pallet;
7. per-side profile finishes (bare galvanised, oiled, painted, worn), glossy tops that mirror
   a dark hall (a top face as bright as what lies next to it), profile feet, and dirt reaching
   the measured edge on some sides (concrete residue, scratches, rust, grime);
8. uneven light (gradient and vignetting);
9. optional occluders (a person or a tool over part of a side), a missing profile, an empty
   table;
10. camera effects: optical blur, shot and read noise, sRGB encoding, JPEG round trip.

Everything is in the table frame of ``docs/conventions.md`` (mm; z into the table, a point h
mm above the table has z = -h). Everything is computed in linear light (0..255 scale) and
encoded with the sRGB curve at the very end; grey levels in the options are sRGB-encoded values
(what the camera writes for that surface under unit light), relative amplitudes and factors
act on linear light. The formwork's inner top edge (z = -thickness), which formcheck measures,
stays geometrically exact: every face's coverage is exact, nothing but occluders is drawn over
it, and shadows are evaluated in 3-D on every face so that they are continuous across it. On
"clean" sides the textures are also smooth within ``edge_clear_mm`` of the edge, so that its
50 % level stays at the projection; on "dirty" sides (``edge_dirt_probability``) the texture
reaches the edge, as on a used profile, and only the geometry stays exact.

Each feature draws its random numbers from its own generator, spawned from ``rng`` in a
fixed order, so switching one feature off leaves the others unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import cv2
import numpy as np
from scipy.special import ndtr

from ..camera import Camera
from ..design import SIDE_NAMES, Design, contour_sides
from .render import RayGrid, encode_srgb, render_faces, table_coordinates, to_linear
from .scene import DEFAULT_SHADES, Face, scene_faces

__all__ = ["RealisticOptions", "Occluder", "render_realistic", "FEATURES", "FINISHES"]

#: Names of the random streams, in spawn order (one per feature; new ones are appended, so the
#: earlier streams keep their numbers).
FEATURES = ("table", "plotter", "rebar", "embedded", "magnets", "shadows", "formwork", "occluders", "light",
            "noise", "finish", "fixed_edge", "edge_dirt", "beam", "inner_magnets")

Range = tuple[float, float]

#: Profile finishes: the sRGB-encoded grey-level range of the top face, the range of the
#: vertical faces' light relative to the top's (linear light: they face the hall, not the
#: lamps; drawn for the inner and the outer face), the relative amplitude of the mottling
#: (linear light), how likely a finish is glossy (its top mirrors the dark hall) and how likely
#: its dirt includes rust.
FINISHES = {
    "bare": {"top": (165.0, 225.0), "sides": (0.15, 0.45), "mottle": 0.12, "gloss": 0.15, "rust": 0.2},
    "oiled": {"top": (70.0, 125.0), "sides": (0.2, 0.55), "mottle": 0.08, "gloss": 0.45, "rust": 0.1},
    "painted": {"top": (55.0, 115.0), "sides": (0.25, 0.6), "mottle": 0.04, "gloss": 0.25, "rust": 0.0},
    "worn": {"top": (105.0, 175.0), "sides": (0.2, 0.5), "mottle": 0.16, "gloss": 0.1, "rust": 1.0},
}


@dataclass(frozen=True)
class Occluder:
    """Something opaque over part of one side (a person leaning over it, a tool lying on it).

    Attributes
    ----------
    side : str
        ``"top"``, ``"right"``, ``"bottom"`` or ``"left"``.
    fraction : float
        Fraction (0..1) of the side's inner top edge to hide.
    position : str or float
        ``"start"`` (hides the side's first corner and the part after it), ``"end"`` (its
        last corner), ``"middle"`` (centred, corners visible) or a float in 0..1: the centre
        of the hidden part as a fraction of the side's length.
    kind : str
        ``"person"`` (a dark silhouette: torso ellipse and head, mostly outside the panel) or
        ``"tool"`` (a board/bar lying obliquely across the side).
    """

    side: str = "right"
    fraction: float = 0.3
    position: str | float = "middle"
    kind: str = "person"

    def __post_init__(self):
        if self.side not in SIDE_NAMES:
            raise ValueError(f"occluder side must be one of {SIDE_NAMES}, got {self.side!r}")
        if not 0.0 < float(self.fraction) <= 1.0:
            raise ValueError(f"occluder fraction must be in (0, 1], got {self.fraction!r}")
        if isinstance(self.position, str):
            if self.position not in ("start", "end", "middle"):
                raise ValueError(f"occluder position must be 'start', 'end', 'middle' or a number, got {self.position!r}")
        elif not 0.0 <= float(self.position) <= 1.0:
            raise ValueError(f"occluder position must be in 0..1, got {self.position!r}")
        if self.kind not in ("person", "tool"):
            raise ValueError(f"occluder kind must be 'person' or 'tool', got {self.kind!r}")


@dataclass(frozen=True)
class RealisticOptions:
    """Everything a realistic scene draws; the defaults are a typical dirty factory pallet.

    Built from ``SceneOptions.realistic`` (a dict of overrides) by :meth:`from_overrides`.
    Ranges ``(lo, hi)`` are sampled uniformly per object. Grey levels ("shades") are
    sRGB-encoded values 0..255, what the camera writes for that surface under unit light;
    the renderer converts them to linear light. Relative amplitudes, darkening factors and
    light factors act on linear light (a shadow factor of 0.5 halves the light).

    Attributes
    ----------
    table_texture : bool
        Brushed, mottled steel (off: a flat ``SceneOptions.table_shade``).
    mottle_amplitude : float
        Relative standard deviation of the low-frequency table variation (scales 60-400 mm).
    grain_amplitude : float
        Relative standard deviation of the fine brushed grain (streaks along table x).
    grain_length_mm : float
        Length of the grain streaks, mm.
    n_concrete_stains : int
        Irregular patches of old concrete on the table (lighter).
    concrete_shade : float
        Grey level of old concrete.
    stain_size_mm : (float, float)
        Diameter range of stains and oil marks, mm.
    n_splatter : int
        Small concrete splashes (5-25 mm) on the table.
    n_oil_marks : int
        Oil marks (darker, soft).
    oil_darkening : float
        Relative darkening in the middle of an oil mark.
    plotter_lines : bool
        Painted plotter lines on the table.
    plotter_near_sides : int
        Number of sides (0-4) with a line parallel to them *inside* the true outline.
    plotter_inset_mm : (float, float)
        Distance of those lines' near edge inside the true outline, mm.
    plotter_width_mm : (float, float)
        Line width, mm.
    plotter_shade : float
        Grey level of the paint.
    n_plotter_other : int
        Other plotted lines (outlines of other elements, marks) elsewhere on the pallet.
    rebar : bool
        Rebar mesh inside the panel.
    rebar_diameter_mm, rebar_spacing_mm : (float, float)
        Bar diameter and mesh spacing (one value per direction), mm.
    rebar_cover_mm : (float, float)
        Height of the lower bars' underside above the table (spacers), mm.
    rebar_end_gap_mm : (float, float)
        Concrete cover at the bar ends and beside the outer bars: distance from the formwork, mm.
    rebar_shade : float
        Grey level of the bars' crest (they are shaded like cylinders across).
    n_embedded : int
        Embedded parts inside the panel: electrical boxes (cylinders/boxes ~70 mm) and anchors.
    n_magnets : int
        Shuttering magnets against the profiles' outer faces.
    magnet_size_mm : (float, float, float)
        Length along the side, depth, height of a magnet box, mm.
    magnet_on_top_fraction : float
        Fraction of magnets riding on a profile's top face near its outer edge.
    magnet_overlap_mm : (float, float)
        How far an on-top magnet reaches over the profile top from its outer edge, mm
        (capped so that it stays ``edge_clear_mm`` plus 5 mm from the inner edge).
    n_inner_magnets : int
        Magnets pressed against the profiles' inner faces, on the concrete side (standing on
        the table, touching the inner face; never over the inner top edge, which is higher).
    inner_magnet_size_mm : (float, float, float)
        Length along the side, depth (into the panel), height of those, mm (the height is
        capped at 0.8 x thickness).
    shadows : bool
        Shadows of overhead objects (crossing the formwork) and of the profiles.
    n_crossing_shadows : int
        Shadow bands whose borders cross a side (perpendicular or oblique).
    n_table_shadows : int
        Further shadow polygons elsewhere (e.g. of machinery).
    shadow_darkening : (float, float)
        Multiplicative factor inside a shadow.
    shadow_soft_px : (float, float)
        Penumbra (Gaussian sigma) of soft shadows, px; every second shadow is hard.
    shadow_hard_px : float
        Penumbra of hard shadows, px.
    beam_shadow_probability : float
        Probability of the long soft shadow of a crane beam out of view crossing the whole
        image (and the formwork) in a random direction.
    beam_width_mm, beam_penumbra_mm, beam_darkening : (float, float)
        Its width on the table, its penumbra (Gaussian sigma, mm) and its light factor.
    profile_shadow_sides : int
        0, 1 or 2 sides along which the profiles' own shadow lies inside on the table.
    profile_shadow_inset_mm : (float, float)
        Width of that shadow strip (its border is parallel to the side, inside), mm.
    profile_shadow_darkening : (float, float)
        Factor inside the profiles' shadow.
    profile_width_range_mm : (float, float) or None
        Width of the profiles' top face, drawn once per pallet (the profiles of one shuttering
        system), mm; None: ``SceneOptions.profile_width_mm``. A design that states
        ``profile_width_mm`` gets that width on every side.
    profile_width_per_side : bool
        Draw the width per side instead (a pallet shuttered with mixed profile types).
    profile_finish : bool
        Per-side finishes (below); off: the faces have ``SceneOptions.shades`` (defaults
        :data:`formcheck.synth.scene.DEFAULT_SHADES`), the same on every side.
    profile_finishes : tuple of str
        Finishes to draw from, one per side (keys of :data:`FINISHES`): ``"bare"`` galvanised
        (bright top), ``"oiled"`` (dark, often glossy), ``"painted"`` (dark paint on dark
        steel), ``"worn"`` (mid grey, rusty). A top can be brighter than the table on one side
        and darker on another.
    profile_gloss_probability : float or None
        Probability per side that the top is glossy: it mirrors the dark hall, so its brightness
        is within ``profile_gloss_contrast`` of what lies next to it in the image along its inner
        or its outer top edge (inner face or table; outer face or table), with broad reflections
        varying along the side. None: the finish's own probability (``FINISHES``).
    profile_gloss_contrast : (float, float)
        Relative difference (linear light) between a glossy top and that neighbour.
    profile_foot_mm : (float, float)
        Width of the profile's foot (a 10 mm high flange along the outer face's bottom), per
        side, mm; below 2 mm none.
    formwork_texture : bool
        Mottling on the profiles (finish-dependent), smooth within ``edge_clear_mm`` of the
        inner top edge on clean sides.
    profile_residue : bool
        Old concrete on the profile tops, farther than ``residue_clear_mm`` from the inner edge
        on clean sides, reaching it on dirty ones.
    residue_clear_mm : float
        Closest approach of residue to the inner top edge on clean sides, mm.
    edge_dirt_probability : float
        Probability per side that the side is "dirty": concrete residue (continuous across the
        edge, on the top and on the inner face), scratches, rust (worn finish, sometimes others)
        and grime reach the inner top edge. The truth is still the geometric edge.
    n_edge_scratches : (int, int)
        Scratches on a dirty side's top face: mostly long and nearly parallel to the side, some
        within a few millimetres of the inner edge, the others short and oblique.
    edge_grime : (float, float)
        Darkening (linear light) of a grime band straddling a dirty side's inner top edge.
    profile_highlight : float
        Relative strength of a specular streak along each profile top (a bright line parallel
        to the side, at least ``edge_clear_mm`` + 12 mm from the inner edge); 0 for none.
    edge_clear_mm : float
        Half-width of the band around the inner top edge where the formwork textures are the
        same on both sides of the edge (they vary along the side only), mm; magnets stay 5 mm
        farther away.
    fixed_edge : bool
        The pallet's fixed steel edge: a steel bar along table x, outward of the top profile,
        with a gap (its straight, long, strongly contrasted edges lie in the top side's search
        band); the gap is darker (little light reaches it) and the hall floor lies beyond the
        pallet's border.
    fixed_edge_gap_mm : (float, float)
        Smallest distance between the top profile's outer face and the bar, mm.
    fixed_edge_width_mm, fixed_edge_height_mm : (float, float)
        Its cross-section, mm.
    fixed_edge_shade : (float, float)
        Grey level of its top face (its vertical face is darker).
    floor_shade : (float, float)
        Grey level of the hall floor beyond the pallet's border (50-150 mm beyond the bar).
    light_range : (float, float)
        Multiplicative light gradient from one side of the image to the other.
    vignetting : float or (float, float)
        Relative light fall-off at the image corners (linear light).
    occluders : tuple of Occluder
        Off by default. Given as dicts in the overrides, e.g.
        ``{"side": "right", "fraction": 0.3, "position": "middle", "kind": "person"}``.
    missing_profile : str or None
        A side whose profile is not drawn at all (its magnets and shadow neither).
    empty_table : bool
        No formwork, rebar or embedded parts: only the table with its clutter (magnets lie
        scattered).
    blur_px : float or None
        Optical blur (Gaussian sigma), px; None takes ``SceneOptions.blur_px``.
    read_noise_dn : float or (float, float)
        Read-noise standard deviation, linear grey levels (``SceneOptions.noise`` adds in
        quadrature); added in linear light, before the sRGB encoding.
    shot_noise_gain_dn : float or (float, float)
        Shot noise: variance in linear grey levels squared per linear grey level of signal.
    jpeg_quality : int or None
        JPEG round-trip quality (1-100) of the encoded image; None skips it.
    """

    table_texture: bool = True
    mottle_amplitude: float = 0.15
    grain_amplitude: float = 0.08
    grain_length_mm: float = 60.0
    n_concrete_stains: int = 7
    concrete_shade: float = 180.0
    stain_size_mm: Range = (40.0, 400.0)
    n_splatter: int = 80
    n_oil_marks: int = 4
    oil_darkening: float = 0.6
    plotter_lines: bool = True
    plotter_near_sides: int = 2
    plotter_inset_mm: Range = (10.0, 40.0)
    plotter_width_mm: Range = (2.0, 5.0)
    plotter_shade: float = 225.0
    n_plotter_other: int = 8
    rebar: bool = True
    rebar_diameter_mm: Range = (8.0, 12.0)
    rebar_spacing_mm: Range = (100.0, 200.0)
    rebar_cover_mm: Range = (30.0, 50.0)
    rebar_end_gap_mm: Range = (30.0, 50.0)
    rebar_shade: float = 110.0
    n_embedded: int = 4
    n_magnets: int = 8
    magnet_size_mm: tuple[float, float, float] = (250.0, 80.0, 60.0)
    magnet_on_top_fraction: float = 0.35
    magnet_overlap_mm: Range = (10.0, 30.0)
    n_inner_magnets: int = 5
    inner_magnet_size_mm: tuple[float, float, float] = (250.0, 110.0, 70.0)
    shadows: bool = True
    n_crossing_shadows: int = 2
    n_table_shadows: int = 2
    shadow_darkening: Range = (0.25, 0.7)
    shadow_soft_px: Range = (3.0, 10.0)
    shadow_hard_px: float = 0.8
    beam_shadow_probability: float = 0.5
    beam_width_mm: Range = (300.0, 900.0)
    beam_penumbra_mm: Range = (30.0, 150.0)
    beam_darkening: Range = (0.15, 0.5)
    profile_shadow_sides: int = 2
    profile_shadow_inset_mm: Range = (3.0, 20.0)
    profile_shadow_darkening: Range = (0.3, 0.6)
    profile_width_range_mm: Range | None = (40.0, 80.0)
    profile_width_per_side: bool = False
    profile_finish: bool = True
    profile_finishes: tuple[str, ...] = ("bare", "oiled", "painted", "worn")
    profile_gloss_probability: float | None = None
    profile_gloss_contrast: Range = (0.02, 0.12)
    profile_foot_mm: Range = (0.0, 30.0)
    formwork_texture: bool = True
    profile_residue: bool = True
    residue_clear_mm: float = 20.0
    profile_highlight: float = 0.3
    edge_clear_mm: float = 12.0
    edge_dirt_probability: float = 0.5
    n_edge_scratches: tuple[int, int] = (2, 12)
    edge_grime: Range = (0.0, 0.4)
    fixed_edge: bool = True
    fixed_edge_gap_mm: Range = (30.0, 150.0)
    fixed_edge_width_mm: Range = (50.0, 80.0)
    fixed_edge_height_mm: Range = (60.0, 100.0)
    fixed_edge_shade: Range = (150.0, 220.0)
    floor_shade: Range = (35.0, 80.0)
    light_range: Range = (0.7, 1.3)
    vignetting: float | Range = (0.08, 0.2)
    occluders: tuple[Occluder, ...] = ()
    missing_profile: str | None = None
    empty_table: bool = False
    blur_px: float | None = None
    read_noise_dn: float | Range = (0.5, 1.5)
    shot_noise_gain_dn: float | Range = (0.1, 0.4)
    jpeg_quality: int | None = 90

    @classmethod
    def from_overrides(cls, overrides: dict | None) -> "RealisticOptions":
        """Defaults with ``overrides`` applied; unknown keys raise ValueError naming the key.

        ``overrides`` may also be a :class:`RealisticOptions` (returned as is).
        """
        if isinstance(overrides, RealisticOptions):
            return overrides
        overrides = dict(overrides or {})
        names = {f.name for f in fields(cls)}
        for key in overrides:
            if key not in names:
                raise ValueError(f"unknown realistic scene option {key!r} (known: {', '.join(sorted(names))})")
        kw: dict[str, Any] = {}
        for key, val in overrides.items():
            if key == "occluders":
                occ = []
                for o in val or ():
                    occ.append(o if isinstance(o, Occluder) else Occluder(**dict(o)))
                val = tuple(occ)
            elif isinstance(val, list):
                val = tuple(val)
            kw[key] = val
        return cls(**kw)

    def __post_init__(self):
        if self.missing_profile is not None and self.missing_profile not in SIDE_NAMES:
            raise ValueError(f"missing_profile must be one of {SIDE_NAMES} or None, got {self.missing_profile!r}")
        if self.jpeg_quality is not None and not 1 <= int(self.jpeg_quality) <= 100:
            raise ValueError(f"jpeg_quality must be 1..100 or None, got {self.jpeg_quality!r}")
        if not 0 <= self.profile_shadow_sides <= 2:
            raise ValueError("profile_shadow_sides must be 0, 1 or 2")
        if not 0 <= self.plotter_near_sides <= 4:
            raise ValueError("plotter_near_sides must be 0..4")
        bad = [f for f in self.profile_finishes if f not in FINISHES]
        if bad or not self.profile_finishes:
            raise ValueError(f"profile_finishes must be a non-empty list of {', '.join(FINISHES)}, got {bad!r}")
        for name in ("edge_dirt_probability", "beam_shadow_probability", "profile_gloss_probability"):
            v = getattr(self, name)
            if v is not None and not 0.0 <= float(v) <= 1.0:
                raise ValueError(f"{name} must be in 0..1, got {v!r}")


# ====================================================================== helpers
def _u(rng, r) -> float:
    return float(rng.uniform(r[0], r[1]))


def _r(rng, v) -> float:
    """A value given as a number (returned as is) or a range (drawn uniformly)."""
    if isinstance(v, (tuple, list)):
        return _u(rng, v)
    return float(v)


class _Grid:
    """A 2-D field sampled on a regular grid of the table plane (cell sizes in mm)."""

    def __init__(self, data, x0_mm, y0_mm, cell_x_mm, cell_y_mm):
        self.data = np.ascontiguousarray(data, np.float32)
        self.x0, self.y0, self.cx, self.cy = float(x0_mm), float(y0_mm), float(cell_x_mm), float(cell_y_mm)

    def sample(self, x_mm, y_mm) -> np.ndarray:
        """Bilinear samples at table points (any shape), reflected at the grid border."""
        x = np.asarray(x_mm, np.float32)
        shape = x.shape
        if x.ndim == 2 and 0 < shape[1] < 32000 and 0 < shape[0] < 32000:
            mx = (x - np.float32(self.x0)) * np.float32(1.0 / self.cx)
            my = (np.asarray(y_mm, np.float32) - np.float32(self.y0)) * np.float32(1.0 / self.cy)
            return cv2.remap(self.data, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        mx = ((x.ravel() - self.x0) / self.cx).astype(np.float32)
        my = ((np.asarray(y_mm, np.float32).ravel() - self.y0) / self.cy).astype(np.float32)
        n = mx.size
        if n == 0:
            return np.zeros(shape + self.data.shape[2:], np.float32)
        cols = min(n, 4096)
        pad = (-n) % cols
        if pad:
            mx = np.concatenate([mx, np.zeros(pad, np.float32)])
            my = np.concatenate([my, np.zeros(pad, np.float32)])
        out = cv2.remap(self.data, mx.reshape(-1, cols), my.reshape(-1, cols), cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_REFLECT)
        k = self.data.shape[2:]
        return out.reshape((-1,) + k)[:n].reshape(shape + k)


def _noise_grid(rng, extent, cell_x_mm, cell_y_mm, sigma_x_mm, sigma_y_mm) -> _Grid:
    """Gaussian-filtered white noise with unit standard deviation on the table."""
    x0, x1, y0, y1 = extent
    nx = int(np.ceil((x1 - x0) / cell_x_mm)) + 3
    ny = int(np.ceil((y1 - y0) / cell_y_mm)) + 3
    g = rng.standard_normal((ny, nx), dtype=np.float32)
    g = cv2.GaussianBlur(g, (0, 0), sigmaX=max(sigma_x_mm / cell_x_mm, 0.3), sigmaY=max(sigma_y_mm / cell_y_mm, 0.3),
                         borderType=cv2.BORDER_REFLECT)
    g -= g.mean()
    g /= g.std() + 1e-12
    return _Grid(g, x0 - cell_x_mm, y0 - cell_y_mm, cell_x_mm, cell_y_mm)


def _blob(rng, centre, diameter_mm, n=48) -> np.ndarray:
    """An irregular closed outline (table mm), shape (n, 2)."""
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = np.ones(n)
    for k in range(2, 7):
        r += rng.uniform(0, 0.32 / k) * np.cos(k * th + rng.uniform(0, 2 * np.pi))
    r *= 0.5 * diameter_mm
    ax = rng.uniform(0.55, 1.0)
    a = rng.uniform(0, np.pi)
    x, y = r * np.cos(th), ax * r * np.sin(th)
    c, s = np.cos(a), np.sin(a)
    return np.column_stack([c * x - s * y, s * x + c * y]) + np.asarray(centre, float)


def _rect(centre, u, along_mm, across_mm) -> np.ndarray:
    """Rectangle (4, 2) centred at ``centre`` with unit direction ``u`` (clockwise in x-right/y-down)."""
    u = np.asarray(u, float) / np.linalg.norm(u)
    n = np.array([-u[1], u[0]])
    a, b = 0.5 * along_mm * u, 0.5 * across_mm * n
    c = np.asarray(centre, float)
    return np.array([c - a - b, c + a - b, c + a + b, c - a + b])


def _at_z(poly2, z_mm) -> np.ndarray:
    p = np.asarray(poly2, float)
    return np.column_stack([p, np.full(len(p), float(z_mm))])


def _signed_dist_convex(x, y, poly) -> np.ndarray:
    """Signed distance (mm, positive inside; min over the edge lines) of points to a convex polygon.

    ``x``, ``y`` are arrays of one shape (table mm); ``poly`` is (K, 2).
    """
    poly = np.asarray(poly, float)
    centroid = poly.mean(axis=0)
    d = None
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        e = b - a
        m = np.array([-e[1], e[0]]) / np.linalg.norm(e)
        if (centroid - a) @ m < 0:
            m = -m
        dk = (x - np.float32(a[0])) * np.float32(m[0]) + (y - np.float32(a[1])) * np.float32(m[1])
        d = dk if d is None else np.minimum(d, dk)
    return d


def _bbox_px(camera: Camera, verts3, pad_px: float):
    """Clipped integer image box (x0, x1, y0, y1) around a 3-D polygon, or None if outside."""
    px = camera.project(_dense_outline(verts3, 16))
    W, H = camera.image_size
    x0 = max(int(np.floor(px[:, 0].min() - pad_px)), 0)
    x1 = min(int(np.ceil(px[:, 0].max() + pad_px)), W - 1)
    y0 = max(int(np.floor(px[:, 1].min() - pad_px)), 0)
    y1 = min(int(np.ceil(px[:, 1].max() + pad_px)), H - 1)
    if x1 < x0 or y1 < y0:
        return None
    return x0, x1, y0, y1


def _coverage(d_px, sigma_px):
    """Edge coverage from a signed distance in px: Gaussian (sigma > 0) or a one-pixel box ramp."""
    if sigma_px > 0:
        return ndtr(d_px / sigma_px).astype(np.float32)
    return np.clip(d_px + 0.5, 0.0, 1.0).astype(np.float32)


def _clip_line(p, u, poly) -> tuple[float, float] | None:
    """Parameter interval [s0, s1] of the line p + s u inside a convex polygon (None if it misses)."""
    poly = np.asarray(poly, float)
    centroid = poly.mean(axis=0)
    s0, s1 = -np.inf, np.inf
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        e = b - a
        m = np.array([-e[1], e[0]])
        if (centroid - a) @ m < 0:
            m = -m
        num, den = (p - a) @ m, u @ m  # inside: num + s den >= 0
        if abs(den) < 1e-12:
            if num < 0:
                return None
            continue
        s = -num / den
        if den > 0:
            s0 = max(s0, s)
        else:
            s1 = min(s1, s)
    return (s0, s1) if s1 > s0 else None


def _offset_poly(corners, dist_mm) -> np.ndarray:
    """Each side moved outward (along the contour's outward normal) by ``dist_mm`` (a number or
    one per side)."""
    c, d, n = contour_sides(corners)
    p = c + np.asarray(dist_mm, float)[..., None] * n
    out = []
    for i in range(len(c)):
        a, da, b, db = p[i - 1], d[i - 1], p[i], d[i]
        A = np.column_stack([da, -db])
        s = np.linalg.solve(A, b - a)
        out.append(a + s[0] * da)
    return np.array(out)


def _edge_polyline_px(camera: Camera, corners, z_mm, n_per_side=64) -> np.ndarray:
    """The contour at height z projected into the image, densely sampled (closed), shape (4 n, 2)."""
    c = np.asarray(corners, float)
    t = np.linspace(0, 1, n_per_side, endpoint=False)[:, None]
    pts = np.concatenate([c[i] * (1 - t) + c[(i + 1) % len(c)] * t for i in range(len(c))])
    return camera.project(_at_z(pts, z_mm))


def _dense_outline(verts3, n=24) -> np.ndarray:
    v = np.asarray(verts3, float)
    t = np.linspace(0, 1, n, endpoint=False)[:, None]
    return np.concatenate([v[i] * (1 - t) + v[(i + 1) % len(v)] * t for i in range(len(v))])


def _poly_distance_px(poly_px, pts_px) -> np.ndarray:
    """Signed distance (px, positive inside) of image points to a closed image polygon."""
    cnt = np.asarray(poly_px, np.float32).reshape(-1, 1, 2)
    return np.array([cv2.pointPolygonTest(cnt, (float(x), float(y)), True) for x, y in pts_px])


def _box_faces(footprint, z_bottom_mm, z_top_mm, camera, shade_top, shade_side, kind, extra=None):
    """Visible faces of an upright box (footprint (4, 2) clockwise), far sides first, top last."""
    C = camera.centre_table_mm
    _, _, n = contour_sides(footprint)
    sides = []
    for i in range(4):
        a, b = footprint[i], footprint[(i + 1) % 4]
        v = np.array([[a[0], a[1], z_bottom_mm], [b[0], b[1], z_bottom_mm], [b[0], b[1], z_top_mm],
                      [a[0], a[1], z_top_mm]])
        front = np.array([n[i][0], n[i][1], 0.0])
        if (C - v[0]) @ front > 0:
            sides.append(Face(v, shade_side, front, kind + "_side", dict(extra or {})))
    sides.sort(key=lambda f: -np.linalg.norm(f.vertices_mm.mean(axis=0) - C))
    top = Face(_at_z(footprint, z_top_mm), shade_top, np.array([0.0, 0.0, -1.0]), kind + "_top", dict(extra or {}))
    return sides + [top]


def _cylinder_faces(centre, radius_mm, z_bottom_mm, z_top_mm, camera, shade_top, shade_side, kind, n=16):
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    # clockwise in x-right/y-down means increasing angle from +x toward +y
    poly = np.column_stack([np.cos(th), np.sin(th)]) * radius_mm + np.asarray(centre, float)
    return _box_faces_general(poly, z_bottom_mm, z_top_mm, camera, shade_top, shade_side, kind)


def _box_faces_general(poly, z_bottom_mm, z_top_mm, camera, shade_top, shade_side, kind):
    C = camera.centre_table_mm
    _, _, nrm = contour_sides(poly)
    sides = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        v = np.array([[a[0], a[1], z_bottom_mm], [b[0], b[1], z_bottom_mm], [b[0], b[1], z_top_mm],
                      [a[0], a[1], z_top_mm]])
        front = np.array([nrm[i][0], nrm[i][1], 0.0])
        if (C - v[0]) @ front > 0:
            sides.append(Face(v, shade_side * (0.8 + 0.2 * abs(nrm[i][0])), front, kind + "_side"))
    sides.sort(key=lambda f: -np.linalg.norm(f.vertices_mm.mean(axis=0) - C))
    return sides + [Face(_at_z(poly, z_top_mm), shade_top, np.array([0.0, 0.0, -1.0]), kind + "_top")]


# ====================================================================== shadows
@dataclass(frozen=True, eq=False)
class _Shadow:
    """A shadow of a far overhead object: its outline on the table and the light's slant.

    On a surface at height h (z = -h) the shadow is ``poly_mm + h * slant`` (it moves toward the
    light on higher surfaces).
    """

    poly_mm: np.ndarray
    slant: np.ndarray
    factor: float
    penumbra_px: float
    penumbra_mm: float
    kind: str


@dataclass(frozen=True, eq=False)
class _ProfileShadow:
    """The profiles' own shadow: occluders are the profile tops at height t, light slant ``slant``."""

    tops_mm: tuple
    slant: np.ndarray
    thickness_mm: float
    factor: float
    penumbra_px: float
    penumbra_mm: float


_NDTR_LUT = ndtr(np.linspace(-6.0, 6.0, 12001)).astype(np.float32)


def _fast_ndtr(z) -> np.ndarray:
    """Φ(z) from a table (step 0.001, error < 4e-4): for large soft masks (shadows on the table)."""
    k = np.clip(z * np.float32(1000.0) + np.float32(6000.5), 0.0, 12000.0).astype(np.int32)
    return _NDTR_LUT[k]


def _poly_cover(x, y, poly, pen_mm) -> np.ndarray:
    """Soft coverage (0..1) of a convex table polygon at points (x, y), computed near it only."""
    lo, hi = poly.min(axis=0) - 5 * pen_mm, poly.max(axis=0) + 5 * pen_mm
    sel = (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1])
    cov = np.zeros(x.shape, np.float32)
    n = int(np.count_nonzero(sel))
    if n == 0:
        return cov
    phi = _fast_ndtr if n > 200_000 else ndtr
    if n > 0.6 * sel.size:  # (nearly) everything: no gather
        return phi(_signed_dist_convex(x, y, poly) * np.float32(1.0 / pen_mm)).astype(np.float32)
    cov[sel] = phi(_signed_dist_convex(x[sel], y[sel], poly) * np.float32(1.0 / pen_mm))
    return cov


def _shadow_factor(P, kind, shadows, profile_shadow) -> np.ndarray:
    """Multiplicative shadow factor at 3-D points P (N, 3) of a face of ``kind``.

    A shadow of an overhead object reaches every surface below it; the profiles' own shadow
    only surfaces below their tops other than the profiles themselves.
    """
    f = np.ones(len(P), np.float32)
    h = -P[:, 2]
    for s in shadows:
        cov = _poly_cover(P[:, 0] - h * s.slant[0], P[:, 1] - h * s.slant[1], s.poly_mm, s.penumbra_mm)
        f *= 1.0 - np.float32(1.0 - s.factor) * cov
    ps = profile_shadow
    if ps is not None and not kind.startswith(("profile", "box", "occluder")):
        below = h < ps.thickness_mm - 0.5
        if np.any(below):
            dz = ps.thickness_mm - h[below]
            qx, qy = P[below, 0] + dz * ps.slant[0], P[below, 1] + dz * ps.slant[1]
            free = np.ones(len(qx), np.float32)
            for top in ps.tops_mm:
                free *= 1.0 - _poly_cover(qx, qy, top, ps.penumbra_mm)
            f[below] *= 1.0 - np.float32(1.0 - ps.factor) * (1.0 - free)
    return f


# ====================================================================== main
def render_realistic(design: Design, camera: Camera, corners: dict, options, rng: np.random.Generator):
    """Render a realistic pallet scene.

    Parameters
    ----------
    design : Design
    camera : Camera
        Posed camera (table frame, mm).
    corners : dict
        True corners in table mm: ``{"outline": (4, 2), opening_id: (4, 2), ...}``.
    options : SceneOptions
        ``profile_width_mm``, ``blur_px``, ``noise``, ``table_shade`` and ``realistic`` (overrides
        of :class:`RealisticOptions`) are used.
    rng : numpy.random.Generator
        Seeded; every random choice comes from it.

    Returns
    -------
    image : ndarray, shape (H, W), uint8
        The final grey image (after the JPEG round trip, if any).
    extra : dict
        JSON-serialisable description of what was drawn (``"hidden_fraction"`` per side,
        rebar, magnets, shadows, plotter lines, occluders, ...).
    jpeg_quality : int or None
    """
    ro = RealisticOptions.from_overrides(options.realistic)
    streams = dict(zip(FEATURES, rng.spawn(len(FEATURES))))
    W, H = camera.image_size
    t = float(design.thickness_mm)
    gfin = streams["finish"]
    if ro.profile_width_range_mm is not None:
        pw_s = np.array([_u(gfin, ro.profile_width_range_mm) for _ in range(4)])
        if not ro.profile_width_per_side:
            pw_s[:] = pw_s[0]
        pw_src = "range, per side" if ro.profile_width_per_side else "range"
    else:
        pw_s, pw_src = np.full(4, float(options.profile_width_mm)), "options"
    if getattr(design, "profile_width_mm", None) is not None:  # the design states its profiles' width
        pw_s, pw_src = np.full(4, float(design.profile_width_mm)), "design"
    blur = float(options.blur_px if ro.blur_px is None else ro.blur_px)
    aa = min(blur, 0.4)
    post_sigma = float(np.sqrt(max(blur * blur - aa * aa, 0.0)))
    inner = np.asarray(corners["outline"], float)
    centre = inner.mean(axis=0)
    gsd = camera.gsd_mm(np.array([centre[0], centre[1], 0.0]))
    formwork = not ro.empty_table
    missing = SIDE_NAMES.index(ro.missing_profile) if (ro.missing_profile and formwork) else None
    _, side_dir, side_n = contour_sides(inner)
    outer = _offset_poly(inner, pw_s)
    openings = [(o.id, np.asarray(corners[o.id], float)) for o in design.openings] if formwork else []
    outline_px = _edge_polyline_px(camera, inner, -t)
    opening_px = [_edge_polyline_px(camera, c, -t) for _, c in openings]
    extra: dict[str, Any] = {"kind": "realistic", "options": _options_dict(ro), "blur_px": blur,
                             "profile_width_mm": {SIDE_NAMES[i]: float(pw_s[i]) for i in range(4)},
                             "profile_width_source": pw_src,
                             "seed": int(options.seed), "encoding": "srgb"}
    Cam = camera.centre_table_mm
    # which vertical faces the camera sees (as scene_faces decides)
    inner_seen = [bool((Cam[:2] - inner[i]) @ (-side_n[i]) > 0) for i in range(4)]
    outer_seen = [bool((Cam[:2] - outer[i]) @ side_n[i] > 0) for i in range(4)]
    table_lin = to_linear(options.table_shade)

    # ------------------------------------------------------ profile finishes
    shades_lin = {k: to_linear(v) for k, v in {**DEFAULT_SHADES, **options.shades}.items()}
    fin = []
    for i in range(4):
        kind = ro.profile_finishes[int(gfin.integers(len(ro.profile_finishes)))]
        F = FINISHES[kind]
        top = to_linear(_u(gfin, F["top"]))
        inn, out = top * _u(gfin, F["sides"]), top * _u(gfin, F["sides"])
        p_gloss = F["gloss"] if ro.profile_gloss_probability is None else float(ro.profile_gloss_probability)
        glossy = bool(gfin.random() < p_gloss)
        gloss_edge = "inner" if gfin.random() < 0.5 else "outer"
        contrast = _u(gfin, ro.profile_gloss_contrast) * (1.0 if gfin.random() < 0.5 else -1.0)
        foot = _u(gfin, ro.profile_foot_mm)
        if not ro.profile_finish:
            kind, glossy = "default", False
            top, inn, out = shades_lin["top"], shades_lin["inner"], shades_lin["outer"]
            mottle = 0.08
        else:
            mottle = F["mottle"]
        if glossy:  # mirrors the dark hall: as bright as what lies next to it along one edge
            if gloss_edge == "inner":
                nb = inn if inner_seen[i] else table_lin
            else:
                nb = out if outer_seen[i] else table_lin
            top = nb * (1.0 + contrast)
        fin.append({"kind": kind, "top": top, "inner": inn, "outer": out, "mottle": mottle, "glossy": glossy,
                    "gloss_edge": gloss_edge if glossy else None, "gloss_contrast": contrast if glossy else None,
                    "foot_mm": foot if foot >= 2.0 else 0.0})
    extra["finishes"] = {SIDE_NAMES[i]: {"kind": f["kind"], "glossy": f["glossy"], "gloss_edge": f["gloss_edge"],
                                         "gloss_contrast": f["gloss_contrast"],
                                         "top_shade": float(encode_srgb(np.float32(f["top"]))),
                                         "inner_shade": float(encode_srgb(np.float32(f["inner"]))),
                                         "outer_shade": float(encode_srgb(np.float32(f["outer"]))),
                                         "foot_mm": f["foot_mm"], "inner_face_seen": inner_seen[i],
                                         "outer_face_seen": outer_seen[i]}
                         for i, f in enumerate(fin)}

    # ------------------------------------------------------ dirt at the edge
    gd = streams["edge_dirt"]
    dirt = []
    for i in range(4):
        L = float(np.linalg.norm(inner[(i + 1) % 4] - inner[i]))
        dirty = bool(gd.random() < ro.edge_dirt_probability)
        rust = bool(gd.random() < FINISHES.get(fin[i]["kind"], {"rust": 0.0})["rust"])
        grime = _u(gd, ro.edge_grime)
        grime_w = gd.uniform(2.0, 8.0)
        rust_thr, rust_dark = gd.uniform(0.3, 1.0), gd.uniform(0.3, 0.6)
        off = gd.uniform(-5000.0, 5000.0, 2)
        n_sc = int(gd.integers(int(ro.n_edge_scratches[0]), int(ro.n_edge_scratches[1]) + 1))
        bright = 2.5 if fin[i]["kind"] in ("painted", "oiled") else 1.0
        scratches = []
        for _ in range(n_sc):
            if gd.random() < 0.7:  # long, nearly parallel to the side, often close to the edge
                ln = gd.uniform(100.0, 1000.0)
                d0 = gd.uniform(0.5, 4.0) if gd.random() < 0.4 else gd.uniform(0.0, pw_s[i])
                slope = gd.uniform(-0.01, 0.01)
            else:  # short and oblique
                ln = gd.uniform(20.0, 80.0)
                d0 = gd.uniform(0.0, pw_s[i])
                slope = float(np.tan(np.radians(gd.uniform(-60.0, 60.0))))
            a0 = gd.uniform(-0.05, 1.0) * L
            scratches.append((a0, a0 + ln, d0, slope, gd.uniform(0.3, 1.5), gd.uniform(0.4, 1.2) * bright))
        dirt.append({"dirty": dirty, "rust": rust and dirty, "grime": grime if dirty else 0.0, "grime_w": grime_w,
                     "rust_thr": rust_thr, "rust_dark": rust_dark, "off": off,
                     "scratches": scratches if dirty else []})
    extra["edge_dirt"] = {SIDE_NAMES[i]: {"dirty": d["dirty"], "rust": d["rust"], "grime": d["grime"],
                                          "scratches": [{"along_mm": [a0, a1], "dist_mm": d0, "slope": sl,
                                                         "width_mm": wd, "gain": gn}
                                                        for a0, a1, d0, sl, wd, gn in d["scratches"]]}
                          for i, d in enumerate(dirt)}

    X, Y = table_coordinates(camera, 0.0, 8)
    ext = (float(X.min()) - 50, float(X.max()) + 50, float(Y.min()) - 50, float(Y.max()) + 50)
    rays = RayGrid(camera, 8)  # interpolated pixel rays for the clutter (the formwork is exact)

    # ---------------------------------------------------------------- table
    g = streams["table"]
    mot1 = _noise_grid(g, ext, 20.0, 20.0, 60.0, 60.0)
    mot2 = _noise_grid(g, ext, 100.0, 100.0, 400.0, 400.0)
    cy = max(gsd, 1.0)
    grain = _noise_grid(g, ext, max(ro.grain_length_mm / 8, cy), cy, ro.grain_length_mm / 2.5, 0.6 * cy)
    stain_cell = max(gsd, 1.5)
    nxs = int(np.ceil((ext[1] - ext[0]) / stain_cell)) + 2
    nys = int(np.ceil((ext[3] - ext[2]) / stain_cell)) + 2
    conc = np.zeros((nys, nxs), np.float32)
    oil = np.zeros((nys, nxs), np.float32)
    stains = []

    def to_cells(poly):
        return np.round(((poly - [ext[0], ext[2]]) / stain_cell) * 16).astype(np.int32)

    for _ in range(ro.n_concrete_stains):
        c = [g.uniform(ext[0], ext[1]), g.uniform(ext[2], ext[3])]
        dmm = _u(g, ro.stain_size_mm)
        poly = _blob(g, c, dmm)
        cv2.fillPoly(conc, [to_cells(poly)], float(g.uniform(0.55, 1.0)), lineType=cv2.LINE_AA, shift=4)
        stains.append({"kind": "concrete", "centre_mm": [float(c[0]), float(c[1])], "diameter_mm": dmm})
    for _ in range(ro.n_splatter):
        c = [g.uniform(ext[0], ext[1]), g.uniform(ext[2], ext[3])]
        cv2.fillPoly(conc, [to_cells(_blob(g, c, g.uniform(5, 25), 16))], float(g.uniform(0.5, 1.0)),
                     lineType=cv2.LINE_AA, shift=4)
    for _ in range(ro.n_oil_marks):
        c = [g.uniform(ext[0], ext[1]), g.uniform(ext[2], ext[3])]
        dmm = _u(g, ro.stain_size_mm)
        cv2.fillPoly(oil, [to_cells(_blob(g, c, dmm))], 1.0, lineType=cv2.LINE_AA, shift=4)
        stains.append({"kind": "oil", "centre_mm": [float(c[0]), float(c[1])], "diameter_mm": dmm})
    conc = cv2.GaussianBlur(conc, (0, 0), 0.8)
    oil = cv2.GaussianBlur(oil, (0, 0), max(8.0 / stain_cell, 1.0))
    conc = np.minimum(conc, 1.0)
    conc_g = _Grid(conc, ext[0], ext[2], stain_cell, stain_cell)
    stain_g = _Grid(np.dstack([conc, np.minimum(oil, 1.0)]), ext[0], ext[2], stain_cell, stain_cell)
    del conc, oil
    gy_, gx_ = np.mgrid[0:mot1.data.shape[0], 0:mot1.data.shape[1]].astype(np.float32)
    mott = _Grid(0.75 * mot1.data + 0.66 * mot2.sample(mot1.x0 + gx_ * mot1.cx, mot1.y0 + gy_ * mot1.cy),
                 mot1.x0, mot1.y0, mot1.cx, mot1.cy)
    extra["stains"] = stains

    base = np.float32(table_lin)
    conc_lin = to_linear(ro.concrete_shade)
    if ro.table_texture:
        m = mott.sample(X, Y)
        gr = grain.sample(X, Y)
        st = stain_g.sample(X, Y)
        img = base * np.maximum(1.0 + np.float32(ro.mottle_amplitude) * m + np.float32(ro.grain_amplitude) * gr, 0.05)
        cshade = np.float32(conc_lin) * (1.0 - 0.4 * np.float32(ro.mottle_amplitude) * m + 0.08 * gr)
        img += st[..., 0] * (cshade - img)
        img *= 1.0 - np.float32(ro.oil_darkening) * st[..., 1]
        del m, gr, st, cshade
    else:
        img = np.full((H, W), base, np.float32)

    # ------------------------------------------------- the pallet's fixed edge
    gx = streams["fixed_edge"]
    gap, fw, fh = _u(gx, ro.fixed_edge_gap_mm), _u(gx, ro.fixed_edge_width_mm), _u(gx, ro.fixed_edge_height_mm)
    f_top, f_side = to_linear(_u(gx, ro.fixed_edge_shade)), gx.uniform(0.35, 0.6)
    floor_lin, floor_gap = to_linear(_u(gx, ro.floor_shade)), gx.uniform(50.0, 150.0)
    gap_dark = gx.uniform(0.35, 0.7)
    streak = (gx.uniform(0.2, 0.8), gx.uniform(2.0, 8.0), gx.uniform(0.3, 1.2))
    fixed_faces: list[Face] = []
    fixed_info: dict = {}
    extra["fixed_edge"] = None
    if ro.fixed_edge:
        y_out = float(min(outer[0][1], outer[1][1]))  # outermost point of the top profile's outer face
        y1 = y_out - gap  # the bar's face toward the panel
        y0 = y1 - fw
        x0f, x1f = ext[0] - 100.0, ext[1] + 100.0
        foot_bar = np.array([[x0f, y0], [x1f, y0], [x1f, y1], [x0f, y1]])
        fixed_faces = _box_faces(foot_bar, 0.0, -fh, camera, f_top, f_top * f_side, "fixed_edge")
        fixed_info.update({"streak_y_mm": y0 + streak[0] * fw, "streak_w_mm": streak[1], "streak_gain": streak[2]})
        y_floor = y0 - floor_gap
        # the hall floor beyond the pallet's border, and little light in the gap
        sel = Y < y_floor + 20.0
        if np.any(sel):
            k = np.clip((y_floor - Y[sel]) / 3.0 + 0.5, 0.0, 1.0)
            fl = np.float32(floor_lin) * (1.0 + 0.1 * mot2.sample(X[sel] * 0.5, Y[sel] * 0.5))
            img[sel] += k * (fl - img[sel])
        if formwork and missing != 0:
            a, b = outer[0], outer[1]
            gap_poly = np.array([[a[0], y1], [b[0], y1], b, a])
            bb = _bbox_px(camera, _at_z(gap_poly, 0.0), 8)
            if bb is not None:
                xa, xb, ya, yb = bb
                cov = _poly_cover(X[ya:yb + 1, xa:xb + 1], Y[ya:yb + 1, xa:xb + 1], gap_poly, 4.0)
                img[ya:yb + 1, xa:xb + 1] *= 1.0 - np.float32(1.0 - gap_dark) * cov
        extra["fixed_edge"] = {"y_mm": [y0, y1], "x_mm": [x0f, x1f], "height_mm": fh, "width_mm": fw, "gap_mm": gap,
                               "floor_y_mm": y_floor, "top_shade": float(encode_srgb(np.float32(f_top))),
                               "gap_factor": gap_dark}

    # ------------------------------------------------------------- texture
    def wear(P):
        return mot1.sample(P[:, 0] * 3.0 + 111.0, P[:, 1] * 3.0 - 57.0)

    shadows: list[_Shadow] = []
    profile_shadow: list = [None]
    face_side: dict[int, int] = {}
    gf = streams["formwork"]
    highlight = []  # per side: distance from the inner edge (mm), width (mm), strength (0..1)
    for i in range(4):
        lo_h = ro.edge_clear_mm + 12.0
        highlight.append((gf.uniform(lo_h, max(lo_h, pw_s[i] - 8.0)), gf.uniform(2.5, 6.0), gf.uniform(0.3, 1.0)))
    ec = ro.edge_clear_mm

    def smoothstep(x):
        x = np.clip(x, 0.0, 1.0)
        return x * x * (3 - 2 * x)

    def texture(face: Face, P):
        kind = face.kind
        s = np.full(len(P), face.shade, np.float32)
        base_kind = kind[:-6] if kind.endswith("_skirt") else kind
        if base_kind == "plotter":
            s *= (0.85 + 0.12 * wear(P) - 0.25 * np.maximum(grain.sample(P[:, 0], P[:, 1]), 0)).astype(np.float32)
        elif base_kind.startswith("profile") and id(face) in face_side:
            s = _profile_texture(face_side[id(face)], base_kind, P, s)
        elif base_kind.startswith(("box", "profile")) and ro.formwork_texture:
            # a function of (x, y) only: equal on the box-out's top and on its vertical faces at
            # their shared edge, and constant down each vertical face
            s *= (1.0 + 0.04 * mot1.sample(P[:, 0] + 500.0, P[:, 1] + 500.0)).astype(np.float32)
        elif base_kind == "rebar":
            e = face.extra
            u = ((P[:, :2] - e["axis"]) @ e["normal"]) / e["radius"]
            prof = np.sqrt(np.clip(1.0 - u * u, 0.0, 1.0))
            ribs = 0.5 + 0.5 * np.cos(2 * np.pi * ((P[:, :2] - e["axis"]) @ e["dir"]) / (0.7 * e["radius"] * 2))
            s = (face.shade * (0.35 + 0.65 * prof) * (1.0 + 0.12 * wear(P)) * (0.9 + 0.1 * ribs)).astype(np.float32)
        elif base_kind.startswith(("magnet", "embedded", "foot")):
            s *= (1.0 + 0.1 * wear(P)).astype(np.float32)
        elif base_kind.startswith("fixed_edge"):
            # machined steel: wear, grain along x and (on the top) a specular streak along the bar
            s *= (1.0 + 0.08 * wear(P) + 0.06 * grain.sample(P[:, 0] + 77.0, P[:, 1] * 0.5)).astype(np.float32)
            if base_kind == "fixed_edge_top" and fixed_info:
                y_mid = fixed_info["streak_y_mm"]
                s *= (1.0 + fixed_info["streak_gain"] * np.exp(-0.5 * ((P[:, 1] - y_mid) / fixed_info["streak_w_mm"]) ** 2)
                      ).astype(np.float32)
        elif base_kind.startswith("occluder"):
            s *= (1.0 + 0.2 * wear(P)).astype(np.float32)
            return s
        if shadows or profile_shadow[0] is not None:
            s *= _shadow_factor(P, kind, shadows, profile_shadow[0])
        return s

    gloss_grid = _noise_grid(streams["finish"], (-500.0, 6000.0, -50.0, 50.0), 25.0, 25.0, 150.0, 150.0)

    def _profile_texture(side, base_kind, P, s):
        """Texture of a profile face of ``side`` (linear light): the finish, dirt, residue.

        ``along`` runs along the side from its first corner; ``across`` is 0 on the inner top
        edge, the distance from it on the top face (up to the width at the outer top edge), minus
        the depth below it on the inner face, width plus depth on the outer face: fields of
        (along, across) are continuous over both top edges.
        """
        f, d = fin[side], dirt[side]
        dirty = d["dirty"]
        along = (P[:, :2] - inner[side]) @ side_dir[side]
        top_face = base_kind == "profile_top"
        if top_face:
            dist = (P[:, :2] - inner[side]) @ side_n[side]  # 0 at the inner edge, width at the outer
            across = dist
        else:
            dist = np.maximum(P[:, 2] + t, 0.0)  # depth below the top edge, mm
            across = -dist if base_kind == "profile_inner" else pw_s[side] + dist
        ones = np.ones(len(P), np.float32)
        if ro.formwork_texture:
            # Clean sides: near the inner top edge (distance on the top face, depth on the vertical
            # face below it, both < edge_clear_mm) the texture depends on the position along the
            # side only, so it is the same on both sides of the edge; farther away it blends
            # (smoothly, over 8 mm) into a 2-D texture. Dirty sides: the 2-D texture everywhere.
            a = np.float32(f["mottle"])
            band = 1.0 + a * mot1.sample(along + 200.0 + 977.0 * side, np.full(len(P), 50.0))
            if top_face:
                full = (1.0 + a * mot1.sample(P[:, 0] + 500.0, P[:, 1] + 500.0)
                        + 0.4 * a * grain.sample(P[:, 0] - 321.0, P[:, 1] + 123.0))
                w = ones if dirty else smoothstep((dist - ec) / 8.0)
            else:
                # a vertical face is foreshortened (its whole height may span a few pixels), so
                # it varies with depth only slowly, from edge_clear_mm over 30 % of its height
                full = 1.0 + 0.6 * a * mot1.sample(along + 200.0 + 977.0 * side, 0.5 * dist + 50.0)
                w = ones if dirty else smoothstep((dist - ec) / (0.3 * t))
            s *= np.maximum((1.0 - w) * band + w * full, 0.05).astype(np.float32)
            if top_face and f["glossy"]:
                # broad reflections of the hall, varying along the side only
                s *= (1.0 + 0.2 * gloss_grid.sample(along + 1300.0 * side, np.zeros(len(P)))).astype(np.float32)
            if top_face and ro.profile_highlight > 0 and not f["glossy"]:
                hl = highlight[side]
                s *= (1.0 + ro.profile_highlight * hl[2] * w * (1.0 + 3.0 * (band - 1.0))
                      * np.exp(-0.5 * ((dist - hl[0]) / hl[1]) ** 2)).astype(np.float32)
        if dirty:
            ox, oy = d["off"]
            if d["rust"]:  # rust patches, continuous over the edge
                r = smoothstep((mot1.sample(along * 2.5 + ox, across * 2.5 + oy) - d["rust_thr"]) / 0.5)
                s *= (1.0 - d["rust_dark"] * r).astype(np.float32)
            if top_face and d["scratches"]:
                wpx = 0.7 * gsd
                for a0, a1, d0, slope, wd, gain in d["scratches"]:
                    sel = (along >= a0) & (along <= a1)
                    if not np.any(sel):
                        continue
                    we = max(wd, wpx)  # prefiltered to the pixel footprint, same integral
                    dd = (dist[sel] - (d0 + slope * (along[sel] - a0))) / (0.5 * we)
                    s[sel] *= (1.0 + gain * (wd / we) * np.exp(-0.5 * dd * dd)).astype(np.float32)
            if d["grime"] > 0:  # a dark band straddling the edge
                gband = np.exp(-0.5 * (np.abs(across) / d["grime_w"]) ** 2) * (0.6 + 0.4 * wear(P))
                s *= (1.0 - d["grime"] * np.clip(gband, 0.0, 1.0)).astype(np.float32)
        if ro.profile_residue:
            if top_face:
                clear = -10.0 if dirty else ro.residue_clear_mm
                ra = conc_g.sample(along + 1234.0 + 2100.0 * side, across - 987.0) * smoothstep((dist - clear) / 10.0)
                s += (ra * (np.float32(0.9 * conc_lin) - s)).astype(np.float32)
            elif base_kind == "profile_inner":
                paste = conc_g.sample(along * 0.5 - 700.0, dist + 300.0) * smoothstep((dist - 0.5 * t) / (0.3 * t))
                if dirty:  # the residue over the edge continues down the face, darker (less lit)
                    near = conc_g.sample(along + 1234.0 + 2100.0 * side, across - 987.0)
                    paste = np.maximum(paste, near * (1.0 - smoothstep((dist - 25.0) / 15.0)))
                s += (0.8 * paste * (np.float32(0.5 * conc_lin) - s)).astype(np.float32)
        return s

    # -------------------------------------------------------------- plotter
    g = streams["plotter"]
    plot_faces, plot_info = [], []
    plot_lin = to_linear(ro.plotter_shade)
    if ro.plotter_lines:
        sides = g.permutation(4)[: ro.plotter_near_sides] if formwork else []
        for i in sides:
            i = int(i)
            inset = _u(g, ro.plotter_inset_mm)
            w = _u(g, ro.plotter_width_mm)
            a, b = inner[i], inner[(i + 1) % 4]
            L = np.linalg.norm(b - a)
            s0, s1 = g.uniform(-0.02, 0.05) * L, L - g.uniform(-0.02, 0.05) * L
            pieces = [(s0, s1)]
            if g.random() < 0.5:  # worn away in one place
                cut = g.uniform(0.2, 0.8) * L
                gap = g.uniform(50, 300)
                pieces = [(s0, cut), (cut + gap, s1)]
            for p0, p1 in pieces:
                c = a + side_dir[i] * 0.5 * (p0 + p1) - side_n[i] * (inset + 0.5 * w)
                poly = _rect(c, side_dir[i], p1 - p0, w)
                plot_faces.append(Face(_at_z(poly, 0.0), plot_lin, np.array([0, 0, -1.0]), "plotter"))
            plot_info.append({"kind": "near_side", "side": SIDE_NAMES[i], "inset_mm": inset, "width_mm": w})
        span = np.array([ext[1] - ext[0], ext[3] - ext[2]])
        # nothing is plotted beyond the pallet's fixed edge
        y_bar = extra["fixed_edge"]["y_mm"][1] if extra["fixed_edge"] is not None else -np.inf
        for _ in range(ro.n_plotter_other):
            w = _u(g, ro.plotter_width_mm)
            if g.random() < 0.7:  # a line of another element's outline, parallel to the panel
                i = int(g.integers(4))
                c = np.array([ext[0], ext[2]]) + g.random(2) * span
                L = g.uniform(300, 2500)
                poly = _rect(c, side_dir[i], L, w)
                info = {"kind": "line", "centre_mm": c.tolist(), "length_mm": L, "width_mm": w}
                ok = poly[:, 1].min() > y_bar
            else:  # a cross mark (position of an embedded part)
                c = np.array([ext[0], ext[2]]) + g.random(2) * span
                if formwork and g.random() < 0.6:
                    c = centre + (g.random(2) - 0.5) * 0.7 * (inner.max(axis=0) - inner.min(axis=0))
                L = g.uniform(60, 200)
                poly = _rect(c, side_dir[0], L, w)
                cross = _rect(c, side_dir[1], L, w)
                ok = min(poly[:, 1].min(), cross[:, 1].min()) > y_bar
                if ok:
                    plot_faces.append(Face(_at_z(cross, 0.0), plot_lin, np.array([0, 0, -1.0]), "plotter"))
                info = {"kind": "cross", "centre_mm": c.tolist(), "size_mm": L, "width_mm": w}
            if ok:
                plot_faces.append(Face(_at_z(poly, 0.0), plot_lin, np.array([0, 0, -1.0]), "plotter"))
                plot_info.append(info)
        render_faces(img, plot_faces, camera, aa, texture=texture, rays=rays)
    extra["plotter_lines"] = plot_info

    # -------------------------------------------------------------- shadows
    g = streams["shadows"]
    shadow_info = []
    if ro.shadows:
        soft = [_u(g, ro.shadow_soft_px) for _ in range(ro.n_crossing_shadows + ro.n_table_shadows)]
        for k in range(ro.n_crossing_shadows + ro.n_table_shadows):
            pen_px = ro.shadow_hard_px if k % 2 == 1 else soft[k]
            az = g.uniform(0, 2 * np.pi)
            slant = np.tan(np.radians(g.uniform(5, 30))) * np.array([np.cos(az), np.sin(az)])
            fac = _u(g, ro.shadow_darkening)
            if k < ro.n_crossing_shadows:
                i = int(g.integers(4))
                if missing is not None and i == missing:
                    i = (i + 1) % 4
                a, b = inner[i], inner[(i + 1) % 4]
                L = np.linalg.norm(b - a)
                p = a + side_dir[i] * g.uniform(0.2, 0.8) * L
                ang = np.radians(g.uniform(-40, 40))
                u = -side_n[i] * np.cos(ang) + side_dir[i] * np.sin(ang)  # into the panel
                out_len, in_len = g.uniform(300, 900), g.uniform(300, 1200)
                width = g.uniform(150, 500)
                c = p + u * 0.5 * (in_len - out_len)
                poly = _rect(c, u, in_len + out_len, width)
                kind = "crossing"
                info_side = SIDE_NAMES[i]
            else:
                c = np.array([g.uniform(ext[0], ext[1]), g.uniform(ext[2], ext[3])])
                poly = _rect(c, [np.cos(az), np.sin(az)], g.uniform(300, 1500), g.uniform(200, 800))
                kind = "table"
                info_side = None
            shadows.append(_Shadow(poly, slant, fac, pen_px, pen_px * gsd, kind))
            shadow_info.append({"kind": kind, "side": info_side, "poly_table_mm": poly.tolist(),
                                "slant": slant.tolist(), "factor": fac, "penumbra_px": pen_px})
        if formwork and ro.profile_shadow_sides > 0:
            i = int(g.integers(4))
            if missing is not None and i == missing:
                i = (i + 2) % 4
            ws = {i: _u(g, ro.profile_shadow_inset_mm)}
            if ro.profile_shadow_sides == 2:
                j = (i + (1 if g.random() < 0.5 else 3)) % 4
                if j == missing:
                    j = (i + 2 - (j - i)) % 4
                ws[j] = _u(g, ro.profile_shadow_inset_mm)
            slant = sum(w * side_n[k] for k, w in ws.items()) / t
            tops = tuple(np.array([inner[k], inner[(k + 1) % 4], outer[(k + 1) % 4], outer[k]])
                         for k in range(4) if k != missing)
            fac = _u(g, ro.profile_shadow_darkening)
            pen_px = g.uniform(0.7, 2.5)
            profile_shadow[0] = _ProfileShadow(tops, slant, t, fac, pen_px, pen_px * gsd)
            shadow_info.append({"kind": "profiles", "inset_mm": {SIDE_NAMES[k]: w for k, w in ws.items()},
                                "slant": slant.tolist(), "factor": fac, "penumbra_px": pen_px})
        # the crane beam out of view: a long soft band across the whole image
        gb = streams["beam"]
        beam = gb.random() < ro.beam_shadow_probability
        az = gb.uniform(0, np.pi)
        u = np.array([np.cos(az), np.sin(az)])
        width, pen_mm, fac = _u(gb, ro.beam_width_mm), _u(gb, ro.beam_penumbra_mm), _u(gb, ro.beam_darkening)
        laz = gb.uniform(0, 2 * np.pi)
        slant = np.tan(np.radians(gb.uniform(5, 30))) * np.array([np.cos(laz), np.sin(laz)])
        # its middle line passes through the formwork's bounding box (or the image's, on an empty table)
        lo_b = inner.min(axis=0) if formwork else np.array([ext[0], ext[2]])
        hi_b = inner.max(axis=0) if formwork else np.array([ext[1], ext[3]])
        c = lo_b + gb.random(2) * (hi_b - lo_b)
        if beam:
            span = 2.0 * np.hypot(ext[1] - ext[0], ext[3] - ext[2]) + 2000.0
            poly = _rect(c, u, span, width)
            shadows.append(_Shadow(poly, slant, fac, pen_mm / gsd, pen_mm, "beam"))
            shadow_info.append({"kind": "beam", "side": None, "poly_table_mm": poly.tolist(), "centre_mm": c.tolist(),
                                "direction": u.tolist(), "width_mm": width, "slant": slant.tolist(), "factor": fac,
                                "penumbra_mm": pen_mm, "penumbra_px": pen_mm / gsd})
        # shadows on the table (z = 0), soft polygons in the table plane
        for s in shadows:
            if s.kind == "beam":  # crosses everything (its far corners are far outside the image)
                bb = (0, W - 1, 0, H - 1)
            else:
                bb = _bbox_px(camera, _at_z(s.poly_mm, 0.0), 5 * s.penumbra_px + 2)
            if bb is None:
                continue
            x0, x1, y0, y1 = bb
            cov = _poly_cover(X[y0:y1 + 1, x0:x1 + 1], Y[y0:y1 + 1, x0:x1 + 1], s.poly_mm, s.penumbra_mm)
            img[y0:y1 + 1, x0:x1 + 1] *= 1.0 - np.float32(1.0 - s.factor) * cov
        ps = profile_shadow[0]
        if ps is not None:
            polys = [top - ps.thickness_mm * ps.slant for top in ps.tops_mm]
            bb = _bbox_px(camera, _at_z(np.concatenate(polys), 0.0), 5 * ps.penumbra_px + 2)
            if bb is not None:
                x0, x1, y0, y1 = bb
                xs_, ys_ = X[y0:y1 + 1, x0:x1 + 1], Y[y0:y1 + 1, x0:x1 + 1]
                free = np.ones(xs_.shape, np.float32)
                for poly in polys:
                    free *= 1.0 - _poly_cover(xs_, ys_, poly, ps.penumbra_mm)
                img[y0:y1 + 1, x0:x1 + 1] *= 1.0 - np.float32(1.0 - ps.factor) * (1.0 - free)
    extra["shadows"] = shadow_info
    del X, Y

    # ---------------------------------------------------- fixed edge (faces)
    cam_beyond = bool(fixed_faces) and Cam[1] < extra["fixed_edge"]["y_mm"][1]
    if fixed_faces and not cam_beyond:  # behind the formwork as seen from the camera
        render_faces(img, fixed_faces, camera, aa, texture=texture, rays=rays)

    # -------------------------------------------------------------- magnets
    g = streams["magnets"]
    mag_low, mag_high, mag_info = [], [], []
    ml, md, mh = ro.magnet_size_mm
    if formwork:
        drawn = [k for k in range(4) if k != missing]
        for i in drawn:  # the profiles' feet, under the formwork
            fo = fin[i]["foot_mm"]
            if i == 0 and ro.fixed_edge:
                fo = min(fo, gap - 10.0)
            if fo >= 2.0:
                a, b = outer[i], outer[(i + 1) % 4]
                fp = np.array([a, b, b + fo * side_n[i], a + fo * side_n[i]])
                mag_low += _box_faces(fp, 0.0, -min(10.0, 0.2 * t), camera, 0.9 * fin[i]["outer"],
                                      0.6 * fin[i]["outer"], "foot")
        for _ in range(ro.n_magnets):
            i = int(drawn[int(g.integers(len(drawn)))])
            L = np.linalg.norm(inner[(i + 1) % 4] - inner[i])
            s = g.uniform(0.08, 0.92) * L
            shade_top, shade_side = to_linear(g.uniform(90, 170)), to_linear(g.uniform(45, 80))
            on_top = g.random() < ro.magnet_on_top_fraction
            base_pt = inner[i] + side_dir[i] * s
            pw_i = float(pw_s[i])
            if on_top:
                ov = min(_u(g, ro.magnet_overlap_mm), pw_i - ec - 5.0)
                d0 = pw_i - ov
                foot = _rect(base_pt + side_n[i] * (d0 + 0.5 * md), side_dir[i], ml, md)
                z0, z1 = -t, -t - mh
            else:
                fo = fin[i]["foot_mm"] if i != 0 or not ro.fixed_edge else min(fin[i]["foot_mm"], gap - 10.0)
                d0 = pw_i + (fo if fo >= 2.0 else 0.0) + g.uniform(0.0, 2.0)
                foot = _rect(base_pt + side_n[i] * (d0 + 0.5 * md), side_dir[i], ml, md)
                z0, z1 = 0.0, -min(mh, 0.9 * t)
                if i == 0 and ro.fixed_edge and d0 - pw_i + md > gap - 5.0:
                    continue  # no room between the top profile and the fixed edge
            faces = _box_faces(foot, z0, z1, camera, shade_top, shade_side, "magnet")
            if on_top:  # never over the inner top edge: check with the camera
                pts = camera.project(np.concatenate([_dense_outline(f.vertices_mm) for f in faces]))
                dmin = float(np.max(_poly_distance_px(outline_px, pts)))
                if dmin > -(ec / gsd + 2.0):
                    continue
                mag_high += faces
            else:
                mag_low += faces
            mag_info.append({"side": SIDE_NAMES[i], "on_top": bool(on_top), "footprint_mm": foot.tolist(),
                             "z_mm": [z0, z1]})
    else:
        for _ in range(ro.n_magnets):
            c = np.array([g.uniform(ext[0], ext[1]), g.uniform(ext[2], ext[3])])
            a = g.uniform(0, np.pi)
            foot = _rect(c, [np.cos(a), np.sin(a)], ml, md)
            mag_low += _box_faces(foot, 0.0, -mh, camera, to_linear(g.uniform(90, 170)), to_linear(g.uniform(45, 80)),
                                  "magnet")
            mag_info.append({"side": None, "on_top": False, "footprint_mm": foot.tolist(), "z_mm": [0.0, -mh]})

    # magnets pressed against the inner faces, on the concrete side
    g = streams["inner_magnets"]
    mag_inner_front, mag_inner_back, inner_feet = [], [], []
    if formwork:
        drawn = [k for k in range(4) if k != missing]
        iml, imd, imh = ro.inner_magnet_size_mm
        imh = min(imh, 0.8 * t)
        placed: list[tuple[int, float]] = []
        tries = 0
        while len(placed) < ro.n_inner_magnets and tries < 6 * max(ro.n_inner_magnets, 1):
            tries += 1
            i = int(drawn[int(g.integers(len(drawn)))])
            L = float(np.linalg.norm(inner[(i + 1) % 4] - inner[i]))
            lo_s, hi_s = 0.5 * iml + imd + 10.0, L - 0.5 * iml - imd - 10.0
            s = g.uniform(lo_s, max(lo_s, hi_s))
            gap_i = g.uniform(0.0, 1.0)
            shade_top, shade_side = to_linear(g.uniform(90, 190)), to_linear(g.uniform(45, 90))
            if hi_s <= lo_s or any(k == i and abs(s - s2) < iml + 20.0 for k, s2 in placed):
                continue
            foot = _rect(inner[i] + side_dir[i] * s - side_n[i] * (gap_i + 0.5 * imd), side_dir[i], iml, imd)
            if any(np.max(_signed_dist_convex(foot[:, 0], foot[:, 1], _offset_poly(oc, 20.0))) > 0
                   for _, oc in openings):
                continue  # too close to an opening's box-out
            placed.append((i, s))
            faces = _box_faces(foot, 0.0, -imh, camera, shade_top, shade_side, "magnet")
            (mag_inner_front if inner_seen[i] else mag_inner_back).extend(faces)
            inner_feet.append(foot)
            mag_info.append({"side": SIDE_NAMES[i], "on_top": False, "inside": True, "footprint_mm": foot.tolist(),
                             "z_mm": [0.0, -imh], "gap_mm": gap_i, "along_mm": s})
    extra["magnets"] = mag_info
    render_faces(img, mag_low + mag_inner_back, camera, aa, texture=texture, rays=rays)

    # ------------------------------------------------------------- formwork
    extra["missing_profile"] = ro.missing_profile if formwork else None
    extra["empty_table"] = bool(ro.empty_table)
    if formwork:
        box_shades = {"box_top": shades_lin["box_top"], "box_side": shades_lin["box_side"]}
        faces = scene_faces(corners, design, camera, pw_s, box_shades)
        verticals, tops = [], []
        for f in faces:
            side = _face_side(f, inner, outer)
            if side is not None:
                if side == missing:
                    continue
                key = {"profile_top": "top", "profile_inner": "inner", "profile_outer": "outer"}[f.kind]
                f = Face(f.vertices_mm, fin[side][key], f.front, f.kind, f.extra)
                face_side[id(f)] = side
            (tops if f.kind.endswith("top") else verticals).append(f)
        # vertical faces, then the magnets standing in front of the inner faces (lower than the
        # profiles, so they never reach a top face), then the top faces
        render_faces(img, verticals, camera, aa, texture=texture)
        render_faces(img, mag_inner_front, camera, aa, texture=texture, rays=rays)
        render_faces(img, tops, camera, aa, texture=texture)
    if fixed_faces and cam_beyond:  # the camera is beyond the fixed edge: it stands in front
        render_faces(img, fixed_faces, camera, aa, texture=texture, rays=rays)

    # --------------------------------------------------- embedded parts, rebar
    g = streams["embedded"]
    emb_faces, emb_info = [], []
    margin_px = ec / gsd + 2.0 + 3.0 * blur

    def inside_ok(pts3) -> float:
        """Smallest image distance (px) of points inside the outline and outside the openings."""
        px = camera.project(pts3)
        d = _poly_distance_px(outline_px, px)
        for opx in opening_px:
            d = np.minimum(d, -_poly_distance_px(opx, px))
        return float(d.min())

    if formwork:
        lo, hi = inner.min(axis=0), inner.max(axis=0)
        tries = 0
        while len(emb_info) < ro.n_embedded and tries < 20 * max(ro.n_embedded, 1):
            tries += 1
            c = lo + 150 + g.random(2) * np.maximum(hi - lo - 300, 1.0)
            if g.random() < 0.6:
                r, hgt, kind = g.uniform(30, 40), min(90.0, 0.8 * t) * g.uniform(0.55, 1.0), "electrical_box"
            else:
                r, hgt, kind = g.uniform(12, 20), g.uniform(0.4, 0.8) * t, "anchor"
            if g.random() < 0.5:
                fs = _cylinder_faces(c, r, 0.0, -hgt, camera, to_linear(g.uniform(120, 200)),
                                     to_linear(g.uniform(70, 110)), "embedded")
            else:
                fs = _box_faces(_rect(c, side_dir[0], 2 * r, 2 * r), 0.0, -hgt, camera, to_linear(g.uniform(120, 200)),
                                to_linear(g.uniform(70, 110)), "embedded")
            pts = np.concatenate([_dense_outline(f.vertices_mm, 8) for f in fs])
            if inside_ok(pts) < margin_px + 60.0 / gsd:
                continue
            if any(float(np.max(_signed_dist_convex(np.array([c[0]]), np.array([c[1]]), ft)))
                   > -(r + 20.0) for ft in inner_feet):
                continue  # keep clear of the magnets against the inner faces
            emb_faces += fs
            emb_info.append({"kind": kind, "centre_mm": c.tolist(), "size_mm": 2 * r, "height_mm": hgt})
    extra["embedded"] = emb_info
    render_faces(img, emb_faces, camera, aa, texture=texture, rays=rays)

    g = streams["rebar"]
    bars, bar_faces = [], []
    if formwork and ro.rebar:
        cover = _u(g, ro.rebar_cover_mm)
        z_level = -cover
        for layer, u_dir in enumerate((side_dir[0], -side_dir[3])):  # along the top side, then the left side
            dia = _u(g, ro.rebar_diameter_mm)
            r = 0.5 * dia
            spacing = _u(g, ro.rebar_spacing_mm)
            z_axis = z_level - r
            z_level -= dia
            u_dir = u_dir / np.linalg.norm(u_dir)
            nrm = np.array([-u_dir[1], u_dir[0]])
            # lines across the panel, parallel to u_dir, stepped along nrm
            proj = (inner - centre) @ nrm
            gap_side = _u(g, ro.rebar_end_gap_mm) + r
            v0, v1 = proj.min() + gap_side, proj.max() - gap_side
            nbar = int(np.floor((v1 - v0) / spacing)) + 1
            vs = v0 + 0.5 * ((v1 - v0) - (nbar - 1) * spacing) + spacing * np.arange(nbar)
            for v in vs:
                p = centre + v * nrm
                gap0, gap1 = _u(g, ro.rebar_end_gap_mm), _u(g, ro.rebar_end_gap_mm)
                seg = _clip_line(p, u_dir, _offset_poly(inner, -r))
                if seg is None:
                    continue
                segs = [(seg[0] + gap0, seg[1] - gap1)]
                for oc in [oc for _, oc in openings] + inner_feet:
                    hole = _clip_line(p, u_dir, _offset_poly(oc, r + 0.5 * (gap0 + gap1)))
                    if hole is None:
                        continue
                    new = []
                    for a0, a1 in segs:
                        if hole[1] <= a0 or hole[0] >= a1:
                            new.append((a0, a1))
                        else:
                            if hole[0] > a0:
                                new.append((a0, hole[0]))
                            if hole[1] < a1:
                                new.append((hole[1], a1))
                    segs = new
                for a0, a1 in segs:
                    for _shrink in range(8):
                        if a1 - a0 < 100:
                            break
                        poly = np.array([p + a0 * u_dir - r * nrm, p + a1 * u_dir - r * nrm,
                                         p + a1 * u_dir + r * nrm, p + a0 * u_dir + r * nrm])
                        dmin = inside_ok(_dense_outline(_at_z(poly, z_axis), 32))
                        if dmin >= margin_px:
                            break
                        a0, a1 = a0 + 10.0, a1 - 10.0
                    else:
                        continue
                    if a1 - a0 < 100:
                        continue
                    fx = {"axis": p + a0 * u_dir, "dir": u_dir, "normal": nrm, "radius": r}
                    bar_faces.append(Face(_at_z(poly, z_axis), to_linear(ro.rebar_shade) * g.uniform(0.7, 1.2),
                                          np.array([0, 0, -1.0]), "rebar", fx))
                    bars.append({"layer": layer, "start_mm": [*(p + a0 * u_dir).tolist(), z_axis],
                                 "end_mm": [*(p + a1 * u_dir).tolist(), z_axis], "diameter_mm": dia,
                                 "poly_mm": poly.tolist(), "z_mm": z_axis, "min_distance_px": dmin})
        # lower layer first, then the upper one
    extra["rebar"] = bars
    _render_bars(img, bar_faces, camera, aa, texture)
    render_faces(img, mag_high, camera, aa, texture=texture, rays=rays)

    # ------------------------------------------------------------ occluders
    g = streams["occluders"]
    occ_info = []
    cov = None
    if ro.occluders:
        occ_faces = []
        for o in ro.occluders:
            i = SIDE_NAMES.index(o.side)
            a, b = inner[i], inner[(i + 1) % 4]
            L = float(np.linalg.norm(b - a))
            f = float(o.fraction)
            if o.position == "start":
                s0, s1 = 0.0, f
            elif o.position == "end":
                s0, s1 = 1.0 - f, 1.0
            else:
                c = 0.5 if o.position == "middle" else float(o.position)
                s0, s1 = max(0.0, c - 0.5 * f), min(1.0, c + 0.5 * f)
            # the occluder's chord on the edge line; at a corner it reaches 150 mm beyond it, so
            # the corner itself is well covered (the part beyond is not on this side)
            c0 = s0 - 150.0 / L if s0 <= 0.0 else s0
            c1 = s1 + 150.0 / L if s1 >= 1.0 else s1
            half = 0.5 * (c1 - c0) * L
            mid = a + side_dir[i] * 0.5 * (c0 + c1) * L
            z = -t - 2.0
            shade = to_linear(g.uniform(35, 70) if o.kind == "person" else g.uniform(40, 160))
            if o.kind == "person":
                bsemi = max(0.6 * half, 250.0)
                e = 0.4 * bsemi
                asemi = half / np.sqrt(1 - (e / bsemi) ** 2)
                th = np.linspace(0, 2 * np.pi, 64, endpoint=False)
                cc = mid + side_n[i] * e
                ell = cc + np.outer(asemi * np.cos(th), side_dir[i]) + np.outer(bsemi * np.sin(th), side_n[i])
                rh = 0.55 * min(bsemi, 220.0)
                head = (cc + side_n[i] * (bsemi + 0.6 * rh)) + rh * np.column_stack([np.cos(th), np.sin(th)])
                polys = [ell, head]
            else:
                w = g.uniform(80, 160)
                chord = 2 * half
                alpha = np.arcsin(min(w / chord, 1.0)) if chord > w else np.pi / 2
                sign = 1 if g.random() < 0.5 else -1
                u = side_dir[i] * np.cos(alpha) + sign * side_n[i] * np.sin(alpha)
                Lt = w / np.tan(alpha) + w + 600.0 if alpha < np.pi / 2 else 800.0
                polys = [_rect(mid, u, Lt, w)]
            for poly in polys:
                occ_faces.append(Face(_at_z(poly, z), shade, np.array([0, 0, -1.0]), "occluder"))
            occ_info.append({"side": o.side, "fraction": f, "position": o.position, "kind": o.kind,
                             "span": [s0, s1], "polys_mm": [p.tolist() for p in polys], "z_mm": z})
        cov = np.zeros((H, W), np.float32)
        val = np.zeros((H, W), np.float32)
        for fc in occ_faces:  # "over" compositing, premultiplied
            c1 = np.zeros((H, W), np.float32)
            render_faces(c1, [Face(fc.vertices_mm, 1.0, fc.front, "occluder")], camera, aa)
            v1 = np.zeros((H, W), np.float32)
            render_faces(v1, [fc], camera, aa, texture=texture)
            val = v1 + (1.0 - c1) * val
            cov = c1 + (1.0 - c1) * cov
        img = img * (1.0 - cov) + val
    extra["occluders"] = occ_info
    hidden, visible = {}, {}
    for i, name in enumerate(SIDE_NAMES):
        if not formwork or i == missing:
            hidden[name] = 0.0
            visible[name] = 0.0
            continue
        hf = 0.0
        if cov is not None:
            ts = (np.arange(1000) + 0.5) / 1000
            pts = inner[i] + np.outer(ts, inner[(i + 1) % 4] - inner[i])
            px = camera.project(_at_z(pts, -t))
            vals = _bilinear(cov, px)
            hf = float(np.mean(vals >= 0.5))
        hidden[name] = hf
        visible[name] = 1.0 - hf
    extra["hidden_fraction"] = hidden
    extra["visible_fraction"] = visible

    # ------------------------------------------------- light, blur, noise, JPEG
    g = streams["light"]
    ys, xs = np.mgrid[0:H:8, 0:W:8].astype(np.float32)
    az = g.uniform(0, 2 * np.pi)
    lin = ((xs - W / 2) * np.cos(az) + (ys - H / 2) * np.sin(az)) / (0.5 * np.hypot(W, H)) * 0.5 + 0.5
    lo_l, hi_l = ro.light_range
    if g.random() < 0.5:
        lo_l, hi_l = hi_l, lo_l
    light = lo_l + (hi_l - lo_l) * lin
    cxv, cyv = W / 2 + g.uniform(-0.15, 0.15) * W, H / 2 + g.uniform(-0.15, 0.15) * H
    vig = _r(g, ro.vignetting)
    rho2 = ((xs - cxv) ** 2 + (ys - cyv) ** 2) / ((W / 2) ** 2 + (H / 2) ** 2)
    light *= 1.0 - vig * rho2
    light = cv2.resize(light.astype(np.float32), (light.shape[1] * 8, light.shape[0] * 8),
                       interpolation=cv2.INTER_LINEAR)[:H, :W]
    img *= light
    extra["light"] = {"azimuth_deg": float(np.degrees(az)), "range": [float(lo_l), float(hi_l)],
                      "vignetting": vig}
    if post_sigma > 0.05:
        img = cv2.GaussianBlur(img, (0, 0), post_sigma)
    # sensor noise in linear light (shot noise grows with the signal, read noise does not), then
    # the camera's sRGB encoding to 8 bits
    g = streams["noise"]
    read, gain = _r(g, ro.read_noise_dn), _r(g, ro.shot_noise_gain_dn)
    extra["noise"] = {"read_dn": read, "shot_gain_dn": gain, "extra_dn": float(options.noise), "linear": True}
    if read > 0 or options.noise > 0 or gain > 0:
        var = np.float32(read ** 2 + float(options.noise) ** 2) + np.float32(gain) * np.maximum(img, 0.0)
        img += np.sqrt(var) * g.standard_normal((H, W), dtype=np.float32)
    out = encode_srgb(img)
    q = None
    if ro.jpeg_quality is not None:
        q = int(ro.jpeg_quality)
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, q])
        out = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    return out, _jsonable(extra), q


def _render_bars(img, bar_faces, camera: Camera, sigma_px: float, texture) -> None:
    """Draw rebar strips (horizontal rectangles) in order, through interpolated plane coordinates.

    Cheaper than :func:`render_faces` for many long thin faces; the bars are clutter, kept
    away from every measured edge, so the interpolated mapping (``table_coordinates``) is
    accurate enough (far below 0.01 px for a smooth lens).
    """
    planes: dict[float, tuple] = {}
    for f in bar_faces:
        z = float(f.vertices_mm[0, 2])
        if z not in planes:
            planes[z] = table_coordinates(camera, z, 8)
        XZ, YZ = planes[z]
        bb = _bbox_px(camera, f.vertices_mm, 3.0 + 4.0 * sigma_px)
        if bb is None:
            continue
        x0, x1, y0, y1 = bb
        x, y = XZ[y0:y1 + 1, x0:x1 + 1], YZ[y0:y1 + 1, x0:x1 + 1]
        e = f.extra
        ax, d, n, r = e["axis"], e["dir"], e["normal"], e["radius"]
        L = float(np.linalg.norm(f.vertices_mm[1, :2] - f.vertices_mm[0, :2]))
        gsd = camera.gsd_mm(np.array([ax[0] + 0.5 * L * d[0], ax[1] + 0.5 * L * d[1], z]))
        dx, dy = x - np.float32(ax[0]), y - np.float32(ax[1])
        u = dx * np.float32(n[0]) + dy * np.float32(n[1])
        s = dx * np.float32(d[0]) + dy * np.float32(d[1])
        dist = np.minimum(np.minimum(r - np.abs(u), s), L - s) / np.float32(gsd)
        alpha = _coverage(dist, sigma_px)
        sel = alpha > 0
        if not np.any(sel):
            continue
        P = np.column_stack([x[sel], y[sel], np.full(int(sel.sum()), z, np.float32)]).astype(np.float64)
        region = img[y0:y1 + 1, x0:x1 + 1]
        shade = texture(f, P)
        region[sel] += alpha[sel] * (shade - region[sel])


def _face_side(face: Face, inner, outer) -> int | None:
    """Index of the outline side a formwork face belongs to (None for box-outs)."""
    if "side" in face.extra:
        return int(face.extra["side"])
    if not face.kind.startswith("profile"):
        return None
    a, b = face.vertices_mm[0, :2], face.vertices_mm[1, :2]
    for i in range(4):
        j = (i + 1) % 4
        for P in (inner, outer):
            if np.allclose(a, P[i], atol=1e-6) and np.allclose(b, P[j], atol=1e-6):
                return i
    return None


def _bilinear(im, px) -> np.ndarray:
    H, W = im.shape
    x = np.clip(px[:, 0], 0, W - 1.001)
    y = np.clip(px[:, 1], 0, H - 1.001)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    return ((1 - fx) * (1 - fy) * im[y0, x0] + fx * (1 - fy) * im[y0, x0 + 1] + (1 - fx) * fy * im[y0 + 1, x0]
            + fx * fy * im[y0 + 1, x0 + 1])


def _options_dict(ro: RealisticOptions) -> dict:
    out = {}
    for f in fields(ro):
        v = getattr(ro, f.name)
        if f.name == "occluders":
            v = [{"side": o.side, "fraction": o.fraction, "position": o.position, "kind": o.kind} for o in v]
        out[f.name] = v
    return out


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x
