"""Synthetic pallet scenes with known deviations (``formcheck synth``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..camera import Camera
from ..design import Design
from .render import render_faces
from .scene import Deviations, OpeningDeviation, default_camera, scene_faces, true_corners, truth_dict

__all__ = ["Scene", "SceneOptions", "generate", "Deviations", "OpeningDeviation", "default_camera"]


@dataclass(frozen=True)
class SceneOptions:
    """How a scene looks.

    Attributes
    ----------
    kind : str
        ``"ideal"`` (clean table, sharp edges, no noise) or ``"realistic"``.
    profile_width_mm : float
        Width of the shuttering profiles' top face.
    blur_px : float
        Optical blur (standard deviation), pixels.
    noise : float
        Sensor noise standard deviation, grey levels (realistic scenes add their own).
    seed : int
    shades : dict
        Grey levels of the formwork faces for ideal scenes (keys ``top``, ``inner``, ``outer``,
        ``box_top``, ``box_side``).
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
    truth : dict
        True corners and deviations (see :func:`formcheck.synth.scene.truth_dict`).
    """

    image: np.ndarray
    camera: Camera
    design: Design
    truth: dict
    jpeg_quality: int | None = None


def generate(design: Design, camera: Camera, deviations: Deviations = Deviations(),
             openings: dict[str, OpeningDeviation] | None = None, options: SceneOptions = SceneOptions(),
             markers=None) -> Scene:
    """Render a scene of ``design`` built with ``deviations``, seen by ``camera``.

    ``markers`` (a :class:`formcheck.markers.Markers`) are painted on the table: in ideal
    scenes before the noise, in realistic ones over the finished image.
    """
    corners = true_corners(design, deviations, openings)
    truth = truth_dict(design, corners, deviations, openings)
    W, H = camera.image_size
    rng = np.random.default_rng(options.seed)
    if options.kind == "realistic":
        from .realistic import render_realistic

        img, extra, quality = render_realistic(design, camera, corners, options, rng)
        truth["scene"] = extra
        if markers is not None:
            from .boards import draw_markers

            img = np.clip(np.rint(draw_markers(img.astype(np.float32), camera, markers, blur_px=options.blur_px)),
                          0, 255).astype(np.uint8)
        return Scene(img, camera, design, truth, quality)
    if options.kind != "ideal":
        raise ValueError(f"unknown scene kind {options.kind!r}")
    image = np.full((H, W), options.table_shade, np.float32)
    faces = scene_faces(corners, design, camera, options.profile_width_mm, options.shades)
    render_faces(image, faces, camera, options.blur_px)
    if markers is not None:
        from .boards import draw_markers

        draw_markers(image, camera, markers, blur_px=options.blur_px)
    if options.noise > 0:
        image += rng.normal(0.0, options.noise, image.shape).astype(np.float32)
    img = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    truth["scene"] = {"kind": "ideal", "profile_width_mm": options.profile_width_mm, "blur_px": options.blur_px,
                      "noise": options.noise, "seed": options.seed}
    return Scene(img, camera, design, truth)
