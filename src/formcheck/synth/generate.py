"""Scene generation: one element (:func:`generate`) or a pallet of several (:func:`generate_pallet`).

Both build each element with its deviations (:func:`formcheck.synth.scene.true_element`), check
that the elements can be drawn as laid out (:func:`formcheck.synth.layout.check_layout`), render
them (ideal: :func:`formcheck.synth.faces.scene_faces` and
:func:`formcheck.synth.render.render_faces`; realistic:
:func:`formcheck.synth.realistic.render_elements`) and record the truth in the definitions of
:mod:`formcheck.measure.deviation` (:mod:`formcheck.synth.truth`; layout in ``docs/scenes.md``).
Table frame and units of ``docs/conventions.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..camera import Camera
from ..design import Circle, Design, Pallet
from ..errors import SceneError
from ..imaging.transfer import SRGB, linearize
from .faces import DEFAULT_SHADES, scene_faces
from .layout import check_layout
from .render import encode_srgb, render_faces, to_linear
from .scene import Deviations, TrueElement, true_element, truth_dict
from .truth import element_truth, pallet_truth

__all__ = ["Scene", "SceneOptions", "ElementDeviations", "generate", "generate_pallet"]


@dataclass(frozen=True)
class SceneOptions:
    """How a scene looks.

    Attributes
    ----------
    kind : str
        ``"ideal"`` (clean table, sharp edges, no noise) or ``"realistic"``.
    profile_width_mm : float
        Width of the shuttering profiles' top face (a design that states ``profile_width_mm``
        overrides it).
    blur_px : float
        Optical blur (standard deviation), pixels.
    noise : float
        Sensor noise standard deviation in *linear* grey levels (0..255 linear-light scale),
        added before the sRGB encoding (realistic scenes add their own).
    seed : int
    table_shade : float
        Grey level of the table: the sRGB-encoded value (as the camera writes it) of the bare
        table; every grey level of the options is given this way and rendered in linear light.
    shades : dict
        Grey levels of the formwork faces (keys ``top``, ``inner``, ``outer``, ``box_top``,
        ``box_side``; defaults :data:`formcheck.synth.scene.DEFAULT_SHADES`), sRGB-encoded values
        like ``table_shade``; realistic scenes use them when ``profile_finish`` is off.
    realistic : dict
        Overrides of :class:`formcheck.synth.options.RealisticOptions`.

    Images are computed in linear light (coverage, blur, shading, noise) and sRGB-encoded to
    uint8 at the very end, as a camera does (the default transfer curve of a camera file).
    """

    kind: str = "ideal"
    profile_width_mm: float = 60.0
    blur_px: float = 0.6
    noise: float = 0.0
    seed: int = 0
    table_shade: float = 120.0
    shades: dict = field(default_factory=dict)
    realistic: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Scene:
    """A generated scene: the image and everything needed to inspect and to score it.

    Attributes
    ----------
    image : ndarray, shape (H, W) uint8
    camera : Camera
    design : Design
        The (first) element.
    truth : dict
        True geometry and deviations (``docs/scenes.md``, "What the truth file records").
    jpeg_quality : int or None
        The JPEG round trip's quality (realistic scenes).
    pallet : Pallet or None
        The pallet of a :func:`generate_pallet` scene.
    """

    image: np.ndarray
    camera: Camera
    design: Design
    truth: dict
    jpeg_quality: int | None = None
    pallet: Pallet | None = None


@dataclass(frozen=True)
class ElementDeviations:
    """The deviations one element of a pallet is built with.

    Attributes
    ----------
    outline : Deviations
        Its outline's sides and its placement.
    openings : dict
        By opening id: :class:`~formcheck.synth.scene.OpeningDeviation` (polygons) or
        :class:`~formcheck.synth.scene.CircleDeviation` (circles); the others as designed.
    """

    outline: Deviations = Deviations()
    openings: dict = field(default_factory=dict)


#: linear-light levels of the markers' black and white cells (sRGB-encoded 30 and 220)
_MARKER_SHADES = {"black": to_linear(30.0), "white": to_linear(220.0)}


def _draw_markers_linear(image, camera, markers, blur_px):
    """Paint markers into a linear-light float image (in place)."""
    # lazy: the boards' module loads the calibration and registration stages, which a scene
    # without markers (and the CLI's start-up) does not need
    from .boards import draw_markers

    return draw_markers(image, camera, markers, blur_px=blur_px, transfer="linear", **_MARKER_SHADES)


def _one_panel(design: Design) -> bool:
    """A four-sided element with four-sided (polygonal) openings: its truth keeps the one-panel keys."""
    return design.is_rectangle and not any(isinstance(o, Circle) for o in design.openings)


#: The defaults of :func:`generate` (frozen: shared safely).
_AS_DESIGNED, _DEFAULT_OPTIONS = Deviations(), SceneOptions()


def generate(
    design: Design,
    camera: Camera,
    deviations: Deviations = _AS_DESIGNED,
    openings: dict | None = None,
    options: SceneOptions = _DEFAULT_OPTIONS,
    markers=None,
) -> Scene:
    """Render a scene of one element ``design`` built with ``deviations``, seen by ``camera``.

    ``openings`` maps opening ids to their deviations (:class:`~formcheck.synth.scene.OpeningDeviation`,
    :class:`~formcheck.synth.scene.CircleDeviation`). ``markers`` (a :class:`formcheck.registration.Markers`)
    are painted on the table, in linear light (black and white cells encode to 30 and 220): in
    ideal scenes before the noise, in realistic ones over the finished image (decoded, painted,
    encoded again). A four-sided element with four-sided openings keeps the one-panel truth keys
    (:func:`~formcheck.synth.scene.truth_dict`) beside ``elements``.
    """
    te = true_element(design, deviations, openings)
    truth = truth_dict(design, te.corners, deviations, openings) if _one_panel(design) else {}
    truth["elements"] = {design.panel_id: element_truth(te)}
    img, truth["scene"], quality = _render((te,), camera, options, markers)
    return Scene(img, camera, design, truth, quality)


def generate_pallet(
    pallet: Pallet,
    camera: Camera,
    deviations_by_element: dict | None = None,
    options: SceneOptions = _DEFAULT_OPTIONS,
    markers=None,
) -> Scene:
    """Render a pallet of one or more elements, each built with its own deviations.

    Parameters
    ----------
    pallet : Pallet
        Its elements' profiles must not overlap on the table, nor in the image.
    camera : Camera
    deviations_by_element : dict, optional
        By element id: :class:`ElementDeviations` or just its outline's
        :class:`~formcheck.synth.scene.Deviations`; the others as designed.
    options : SceneOptions
    markers : Markers, optional
        As :func:`generate`.

    Returns
    -------
    Scene
        Its truth holds ``pallet_id``, ``elements`` (by id) and ``scene``.

    Raises
    ------
    SceneError
        (a ValueError) Deviations that do not fit an element, elements that overlap, an unknown element id.
    """
    devs = dict(deviations_by_element or {})
    unknown = sorted(set(devs) - {e.panel_id for e in pallet.elements})
    if unknown:
        raise SceneError(f"deviations for unknown elements: {', '.join(unknown)}")
    tes = []
    for e in pallet.elements:
        d = devs.get(e.panel_id, ElementDeviations())
        d = d if isinstance(d, ElementDeviations) else ElementDeviations(d)
        tes.append(true_element(e, d.outline, d.openings))
    truth = pallet_truth(pallet, tes)
    img, truth["scene"], quality = _render(tuple(tes), camera, options, markers)
    return Scene(img, camera, pallet.elements[0], truth, quality, pallet)


def _render(elements: tuple[TrueElement, ...], camera: Camera, options: SceneOptions, markers):
    """The image (uint8), the scene description and the JPEG quality of the elements' scene."""
    rng = np.random.default_rng(options.seed)
    if options.kind == "realistic":
        # lazy: the realistic renderer's twenty modules take 50-80 ms to import, which ideal
        # scenes (and the CLI's start-up) do not need
        from .realistic import render_elements

        img, extra, quality = render_elements(elements, camera, options, rng)
        if markers is not None:
            lin = linearize(img, SRGB).copy()
            img = encode_srgb(_draw_markers_linear(lin, camera, markers, options.blur_px))
        return img, extra, quality
    if options.kind != "ideal":
        raise ValueError(f"unknown scene kind {options.kind!r}")
    return _render_ideal(elements, camera, options, markers, rng), _ideal_info(elements, options), None


def _widths(te: TrueElement, options: SceneOptions) -> float:
    """An element's profile width in an ideal scene: its design's, else the options', mm."""
    pw = te.design.profile_width_mm
    return float(options.profile_width_mm if pw is None else pw)


def _render_ideal(elements, camera: Camera, options: SceneOptions, markers, rng) -> np.ndarray:
    """A flat table and the exact formwork of every element, in linear light, then sRGB (uint8)."""
    W, H = camera.image_size
    widths = [_widths(te, options) for te in elements]
    check_layout(elements, [np.full(te.design.outline.n_sides, w) for te, w in zip(elements, widths)], camera)
    image = np.full((H, W), to_linear(options.table_shade), np.float32)
    shades = {k: to_linear(v) for k, v in {**DEFAULT_SHADES, **options.shades}.items()}
    faces = []
    for te, pw in zip(elements, widths):
        faces += scene_faces(te.corners, te.design, camera, pw, shades, te.circles)
    render_faces(image, faces, camera, options.blur_px)
    if markers is not None:
        _draw_markers_linear(image, camera, markers, options.blur_px)
    if options.noise > 0:
        image += rng.normal(0.0, options.noise, image.shape).astype(np.float32)
    return encode_srgb(image)


def _ideal_info(elements, options: SceneOptions) -> dict:
    """The ideal scene's description; ``profile_width_mm`` by element id when there are several."""
    pws = {te.design.panel_id: _widths(te, options) for te in elements}
    pw = next(iter(pws.values())) if len(pws) == 1 else pws
    return {
        "kind": "ideal",
        "profile_width_mm": pw,
        "blur_px": options.blur_px,
        "noise": options.noise,
        "seed": options.seed,
        "encoding": "srgb",
    }
