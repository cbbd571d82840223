"""The guided detector's plan: everything measuring a design through a camera needs before any
pixel (the sides' bands, their inner faces, the planes of their top edges and the grids their
coarse bands are sampled on). The pipeline makes it while the image decodes
(:func:`formcheck.detect.get_planner`) and hands it to :func:`formcheck.detect.guided.detect`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..camera import Camera
from ..design import Design, edge_height_mm
from .bands import contour_bands, face_geometry, side_grid
from .params import GuidedParams, parse_params

__all__ = ["plan", "plan_parsed", "GuidedPlan", "MAX_GSD_MM"]


#: Coarsest ground sampling the guided detector measures at, mm per pixel: beyond it a profile's top
#: face is a couple of pixels wide and its edges cannot be told apart.
MAX_GSD_MM = 10.0


@dataclass(frozen=True)
class GuidedPlan:
    """What measuring ``design`` through ``camera`` needs before any pixel (:func:`plan`): the
    ground sampling at the profile tops and on the table at the design's centre (mm per px), and by
    contour id the sides' bands, their
    inner faces (:func:`~formcheck.detect.bands.face_geometry`), the plane of their top edges (mm)
    and the grids their coarse bands are sampled on (none when the image is too coarse to measure)."""

    camera: Camera
    design: Design
    params: GuidedParams
    gsd: float
    bands: dict
    faces: dict
    z: dict
    grids: dict
    gsd_foot: float


def plan(camera: Camera, design: Design, **params) -> GuidedPlan:
    """The pixel-free part of :func:`detect`, for ``detect(..., plan=...)``: the pipeline makes it
    while the image decodes. Raises what :func:`detect` raises for the same parameters."""
    return plan_parsed(camera, design, parse_params(GuidedParams, params, "guided"))


def plan_parsed(camera: Camera, design: Design, p: GuidedParams) -> GuidedPlan:
    centre = design.outline.corners_mm.mean(axis=0)
    gsd = camera.gsd_mm([centre[0], centre[1], edge_height_mm(design)])
    z_of = {c.id: edge_height_mm(design, c) for c in design.contours}  # a box-out may be of its own height
    bands_of = {c.id: contour_bands(c) for c in design.contours}
    faces = {cid: [face_geometry(camera, b, z_of[cid]) for b in bands] for cid, bands in bands_of.items()}
    width_design = getattr(design, "profile_width_mm", None)
    w_max = width_design + 5.0 if width_design else p.max_profile_width_mm
    grids = {}
    if not gsd > MAX_GSD_MM:  # as detect() tests it (NaN too)
        grids = {
            cid: [
                side_grid(
                    camera,
                    b,
                    -z_of[cid],
                    gsd,
                    search_mm=p.coarse_search_mm,
                    width_max_mm=w_max,
                    face_visible=f[0] is not None,
                )
                for b, f in zip(bands, faces[cid])
            ]
            for cid, bands in bands_of.items()
        }
    gsd_foot = camera.gsd_mm([centre[0], centre[1], 0.0])
    return GuidedPlan(camera, design, p, gsd, bands_of, faces, z_of, grids, gsd_foot)
