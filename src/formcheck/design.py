"""The design: the panel outline and its openings, in the table frame (mm).

The file format (JSON) is described in ``docs/formats.md``; :func:`design_from_dict`
validates it with a pydantic schema and turns it into a frozen :class:`Design`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from .errors import DesignError
from .schema import LIMITS, number, validate

__all__ = ["Design", "Contour", "design_from_dict", "SIDE_NAMES", "signed_area", "contour_sides"]

#: Names of the four sides of a rectangle, in design order (side i runs corner i → i+1).
SIDE_NAMES = ("top", "right", "bottom", "left")


def signed_area(poly) -> float:
    """Shoelace area of a polygon in the table frame (positive: clockwise as seen from the camera)."""
    p = np.asarray(poly, float)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def contour_sides(corners) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sides of a closed polygon.

    Parameters
    ----------
    corners : array_like, shape (N, 2)
        Corners in order (clockwise as seen from the camera).

    Returns
    -------
    start, direction, normal : ndarray, shape (N, 2)
        Start corner, unit direction (corner i → i+1) and unit outward normal of each side.
    """
    c = np.asarray(corners, float)
    d = c[np.r_[1:len(c), 0]] - c
    d = d / np.sqrt((d * d).sum(axis=1))[:, None]
    n = np.column_stack([d[:, 1], -d[:, 0]])
    return c, d, n


@dataclass(frozen=True, eq=False)
class Contour:
    """A closed four-sided contour (the panel outline or an opening), table frame, mm.

    Attributes
    ----------
    id : str
        ``"outline"`` or the opening's id.
    corners_mm : ndarray, shape (4, 2)
        Corners clockwise as seen from the camera, the first at the top left.
    is_opening : bool
        For an opening the formwork (box-out) lies inside the contour, for the outline outside.
    """

    id: str
    corners_mm: np.ndarray
    is_opening: bool = False

    @property
    def side_names(self) -> tuple[str, ...]:
        return SIDE_NAMES

    @property
    def side_lengths_mm(self) -> np.ndarray:
        return np.linalg.norm(np.roll(self.corners_mm, -1, axis=0) - self.corners_mm, axis=1)

    @property
    def width_mm(self) -> float:
        """Nominal width: mean length of the top and bottom sides."""
        L = self.side_lengths_mm
        return float(0.5 * (L[0] + L[2]))

    @property
    def height_mm(self) -> float:
        L = self.side_lengths_mm
        return float(0.5 * (L[1] + L[3]))


@dataclass(frozen=True, eq=False)
class Design:
    """A panel design.

    Attributes
    ----------
    panel_id : str
    outline : Contour
        The inner outline of the formwork (the concrete's outline).
    thickness_mm : float
        Profile height, which is the panel thickness.
    openings : tuple of Contour
    """

    panel_id: str
    outline: Contour
    thickness_mm: float
    openings: tuple[Contour, ...] = ()
    profile_width_mm: float | None = None

    @property
    def contours(self) -> tuple[Contour, ...]:
        return (self.outline, *self.openings)

    def to_dict(self) -> dict:
        return {
            "panel_id": self.panel_id,
            "outline": self.outline.corners_mm.tolist(),
            "thickness": self.thickness_mm,
            "openings": [{"id": o.id, "outline": o.corners_mm.tolist()} for o in self.openings],
            **({} if self.profile_width_mm is None else {"profile_width_mm": self.profile_width_mm}),
        }


# ----------------------------------------------------------------- schema
#: Largest |coordinate| in a design, mm (100 m: beyond any pallet).
COORD_LIMIT_MM = 100_000.0
#: Largest profile height (panel thickness), mm.
THICKNESS_LIMIT_MM = 2000.0

Coord = number(ge=-COORD_LIMIT_MM, le=COORD_LIMIT_MM, unit="mm")
Point = tuple[Coord, Coord]


def _check_quad(v: list[Point]) -> list[Point]:
    if len(v) != 4:
        raise ValueError(f"formcheck measures four-sided contours; got {len(v)} corners")
    p = np.asarray(v, float)
    if not np.all(np.isfinite(p)):
        raise ValueError("corner coordinates must be finite numbers")
    if signed_area(p) <= 0:
        raise ValueError("corners must run clockwise as seen from the camera (x right, y down), "
                         "starting at the top-left corner")
    # convex: every turn the same way
    d = np.roll(p, -1, axis=0) - p
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    if np.any(cross <= 0):
        raise ValueError("the contour must be convex with no repeated corners")
    if int(np.argmin(p[:, 0] + p[:, 1])) != 0:
        raise ValueError("the first corner must be the top-left one (smallest x + y)")
    L = np.linalg.norm(d, axis=1)
    if np.any(L < 1.0):
        raise ValueError("sides must be at least 1 mm long")
    return v


class _OpeningModel(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    id: str = Field(min_length=1, max_length=LIMITS["id_chars"])
    outline: list[Point] = Field(max_length=64)

    @field_validator("outline")
    @classmethod
    def _quad(cls, v):
        return _check_quad(v)


class _DesignModel(BaseModel):
    model_config = ConfigDict(extra="allow", allow_inf_nan=False)
    panel_id: str = Field(min_length=1, max_length=LIMITS["id_chars"])
    outline: list[Point] = Field(max_length=64)
    thickness: number(gt=0, le=THICKNESS_LIMIT_MM, unit="mm") = Field(description="profile height in mm")
    openings: list[_OpeningModel] = Field(default_factory=list, max_length=LIMITS["openings"])
    profile_width_mm: number(ge=10, le=500, unit="mm") | None = Field(
        None, description="width of the profiles' top face; learned from the image when absent")

    @field_validator("outline")
    @classmethod
    def _quad(cls, v):
        return _check_quad(v)


def design_from_dict(data) -> Design:
    """Validate a design file's content and build a :class:`Design`.

    Raises
    ------
    DesignError
        Naming the first offending field, e.g. ``outline: ...``.
    """
    if not isinstance(data, dict):
        raise DesignError("design file: expected a JSON object with panel_id, outline, thickness, openings")
    ops = data.get("openings")
    if isinstance(ops, (list, tuple)) and len(ops) > LIMITS["openings"]:
        raise DesignError(f"design file: openings: {len(ops)} openings, more than the limit of {LIMITS['openings']}")
    m = validate(_DesignModel, data, DesignError, "design file")
    outline = Contour("outline", np.array(m.outline, float))
    openings = []
    seen = set()
    for i, o in enumerate(m.openings):
        if o.id in seen:
            raise DesignError(f"design file: openings[{i}].id: duplicate id {o.id!r}")
        seen.add(o.id)
        c = np.array(o.outline, float)
        if not _inside(c, outline.corners_mm):
            raise DesignError(f"design file: openings[{i}].outline: opening {o.id!r} is not inside the panel outline")
        openings.append(Contour(o.id, c, is_opening=True))
    return Design(m.panel_id, outline, float(m.thickness), tuple(openings),
                  None if m.profile_width_mm is None else float(m.profile_width_mm))


def _inside(points, poly) -> bool:
    s, d, n = contour_sides(poly)
    rel = points[:, None, :] - s[None, :, :]
    return bool(np.all(np.einsum("pkj,kj->pk", rel, n) < 0))


def rectangle_design(width_mm: float, height_mm: float, thickness_mm: float, panel_id: str = "panel",
                     openings=()) -> Design:
    """A rectangular design with its top-left corner at the table origin."""
    outline = Contour("outline", np.array([[0, 0], [width_mm, 0], [width_mm, height_mm], [0, height_mm]], float))
    return Design(panel_id, outline, float(thickness_mm), tuple(openings))
