"""The scenes the commands render: the rectangular panel of ``formcheck synth`` and ``formcheck
demo`` (:func:`build_scene`), a pallet (:func:`build_pallet_scene`, ``formcheck synth
--pallet/--example``), and the checks of their options. Their files are written by
:mod:`formcheck.files.scene_files`."""

from __future__ import annotations

import numpy as np

from ..design import Contour, Pallet, design_from_dict, rectangle_design
from ..errors import InputError, SceneError
from .generate import Scene, SceneOptions, generate, generate_pallet
from .scene import Deviations, default_camera

__all__ = ["build_scene", "build_pallet_scene", "check_distortion", "check_markers"]


def check_distortion(cam) -> None:
    """Refuse a lens model that folds the image (not one-to-one out to beyond the frame's corners):
    no lens does that, and rendering through it has no end. Raises InputError."""
    K, d = cam.camera_matrix, np.zeros(5)
    d[: min(5, len(cam.dist_coeffs))] = np.asarray(cam.dist_coeffs, float)[:5]
    W, H = cam.image_size
    r_max = 1.5 * np.hypot(max(K[0, 2], W - K[0, 2]) / K[0, 0], max(K[1, 2], H - K[1, 2]) / K[1, 1])
    r = np.linspace(0.0, r_max, 400)
    k1, k2, p1, p2, k3 = d
    slope = 1 + 3 * k1 * r**2 + 5 * k2 * r**4 + 7 * k3 * r**6  # d(r * radial(r)) / dr
    if np.any(slope < 0.2) or abs(p1) > 0.1 or abs(p2) > 0.1:
        raise InputError(
            "--distortion: this lens model folds the image (not one-to-one across the frame): use smaller coefficients"
        )


def check_markers(markers, cam, camera_height_mm: float) -> None:
    """Refuse markers narrower than 10 px in the image (InputError)."""
    side_mm = float(np.linalg.norm(markers.corners_mm[0, 1] - markers.corners_mm[0, 0]))
    side_px = side_mm * float(cam.camera_matrix[0, 0]) / camera_height_mm
    if side_px < 10:
        raise InputError(
            f"--markers: {side_mm:g} mm markers are {side_px:.1f} px wide in this image; "
            "give at least 10 px (larger markers or a larger --image-size)"
        )


def build_scene(
    width,
    height,
    thickness,
    offsets,
    rotations,
    placement,
    camera_height,
    image_size,
    distortion,
    tilt,
    kind,
    seed,
    noise,
    blur,
    profile_width,
    openings=(),
    realistic=None,
    markers=None,
) -> Scene:
    """The rectangular panel scene of ``formcheck synth`` (sizes in mm, angles in degrees).

    ``openings``: (x, y, w, h) of each rectangular box-out, mm; ``placement``: (dx, dy[, deg]);
    the camera is :func:`~formcheck.synth.scene.default_camera` at ``camera_height`` mm.
    """
    ops = []
    for k, (ox, oy, ow, oh) in enumerate(openings):
        ops.append(
            Contour(f"O{k + 1}", np.array([[ox, oy], [ox + ow, oy], [ox + ow, oy + oh], [ox, oy + oh]], float), True)
        )
    design = rectangle_design(width, height, thickness, panel_id="synthetic", openings=ops)
    design = design_from_dict(design.to_dict())  # validates openings inside the outline
    cam = default_camera(design, image_size=image_size, height_mm=camera_height, dist=distortion, tilt_deg=tilt)
    check_distortion(cam)
    if markers is not None:
        check_markers(markers, cam, camera_height)
    dev = Deviations(
        offsets_mm=offsets,
        rotations_deg=rotations,
        placement_mm=placement[:2],
        placement_deg=placement[2] if len(placement) > 2 else 0.0,
    )
    opts = SceneOptions(
        kind=kind, seed=seed, noise=noise, blur_px=blur, profile_width_mm=profile_width, realistic=realistic or {}
    )
    try:
        return generate(design, cam, dev, options=opts, markers=markers)
    except SceneError as exc:  # a layout the deviations make undrawable: an opening outside the outline built
        raise InputError(f"the panel as built with these deviations cannot be drawn: {exc}") from None


def build_pallet_scene(
    pallet: Pallet,
    deviations: dict,
    camera_height,
    image_size,
    distortion,
    tilt,
    kind,
    seed,
    noise,
    blur,
    profile_width,
    realistic=None,
    markers=None,
) -> Scene:
    """A pallet's scene (``formcheck synth --pallet/--example``), seen by
    :func:`~formcheck.synth.scene.default_camera` framing all its elements.

    ``deviations``: by element id (:func:`~formcheck.synth.generate.generate_pallet`). Raises
    InputError for a camera below an element's top and for elements the renderer cannot draw as
    laid out (overlapping profiles, openings outside their outline).
    """
    top = max(max([e.thickness_mm] + [o.thickness_mm or 0.0 for o in e.openings]) for e in pallet.elements)
    if camera_height <= top:
        raise InputError(f"--camera-height ({camera_height:g} mm) must be above the formwork's top ({top:g} mm)")
    cam = default_camera(pallet, image_size=image_size, height_mm=camera_height, dist=distortion, tilt_deg=tilt)
    check_distortion(cam)
    if markers is not None:
        check_markers(markers, cam, camera_height)
    opts = SceneOptions(
        kind=kind, seed=seed, noise=noise, blur_px=blur, profile_width_mm=profile_width, realistic=realistic or {}
    )
    try:
        return generate_pallet(pallet, cam, deviations, opts, markers=markers)
    except SceneError as exc:
        raise InputError(f"pallet {pallet.pallet_id}: {exc}") from None
