"""Projection of the design into the image (the paper's section 3.4).

The design is projected at the height of the edge formcheck measures: the inner top edge of
the profiles, z = -thickness (``docs/conventions.md``).
"""

from __future__ import annotations

import numpy as np

from .camera import Camera
from .design import Contour, Design

__all__ = ["edge_height_mm", "project_contour", "to_3d"]


def edge_height_mm(design: Design) -> float:
    """z of the measured edge in the table frame: ``-thickness`` (above the table)."""
    return -float(design.thickness_mm)


def to_3d(points_xy, z_mm: float) -> np.ndarray:
    p = np.asarray(points_xy, float).reshape(-1, 2)
    return np.column_stack([p, np.full(len(p), float(z_mm))])


def project_contour(contour: Contour, camera: Camera, z_mm: float, samples_per_side: int = 1) -> np.ndarray:
    """Image positions of a contour's corners (``samples_per_side == 1``), shape (4, 2), or of
    its outline sampled along each side (lens distortion bends straight sides), shape (4·k, 2)."""
    c = contour.corners_mm
    if samples_per_side <= 1:
        return camera.project(to_3d(c, z_mm))
    t = np.linspace(0.0, 1.0, samples_per_side, endpoint=False)[:, None]
    pts = np.concatenate([c[i] + t * (c[(i + 1) % 4] - c[i]) for i in range(4)])
    return camera.project(to_3d(pts, z_mm))
