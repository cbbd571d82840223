"""Reference data for registration: ArUco markers on the table and surveyed points.

Markers file (JSON, see ``docs/calibration.md``)::

    {"dictionary": "DICT_5X5_250",
     "markers": [{"id": 3, "corners_mm": [[x, y, z], [x, y, z], [x, y, z], [x, y, z]]}, ...]}

Corners are in the table frame (mm, z into the table, ``z = 0`` on the table surface) in
OpenCV's marker-corner order: the marker image's top-left, top-right, bottom-right,
bottom-left corner (the outer corners of the black border), which runs clockwise as seen
from the camera. Points file (CSV): header ``u_px,v_px,x_mm,y_mm,z_mm``, one surveyed point a
line, pixel position (OpenCV convention) and table position.

:func:`markers_from_dict` and :func:`parse_points_csv` are pure; :func:`read_markers` and
:func:`read_points` read files.
"""

from __future__ import annotations

import csv
import io as _io
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from .errors import InputError, MarkersError
from .schema import json_type, number, validate

__all__ = [
    "Markers", "markers_from_dict", "read_markers", "aruco_dictionary", "dictionary_names",
    "markers_around", "parse_points_csv", "read_points", "POINTS_HEADER",
]

#: The header of a points CSV file.
POINTS_HEADER = ("u_px", "v_px", "x_mm", "y_mm", "z_mm")


def dictionary_names() -> list[str]:
    """Names of OpenCV's predefined ArUco/AprilTag dictionaries (``DICT_...``)."""
    import cv2

    return sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_") and isinstance(getattr(cv2.aruco, n), int))


def aruco_dictionary(name: str):
    """The ``cv2.aruco.Dictionary`` called ``name`` (e.g. ``"DICT_5X5_250"``).

    Raises
    ------
    MarkersError
        For an unknown name (the message lists a few valid ones).
    """
    import cv2

    if not isinstance(name, str) or name not in dictionary_names():
        raise MarkersError(f"unknown ArUco dictionary {name!r}: use an OpenCV name such as DICT_4X4_50, "
                           "DICT_5X5_250, DICT_6X6_1000, DICT_ARUCO_ORIGINAL or DICT_APRILTAG_36h11")
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def dictionary_size(name: str) -> int:
    """Number of markers in a predefined dictionary."""
    return int(aruco_dictionary(name).bytesList.shape[0])


@dataclass(frozen=True, eq=False)
class Markers:
    """ArUco markers lying in the table frame.

    Attributes
    ----------
    dictionary : str
        OpenCV dictionary name, e.g. ``"DICT_5X5_250"``.
    ids : tuple of int
        Marker ids, unique.
    corners_mm : ndarray, shape (N, 4, 3)
        Outer corners of each marker's black border in the table frame, mm, OpenCV order
        (top-left, top-right, bottom-right, bottom-left of the marker image).
    """

    dictionary: str
    ids: tuple[int, ...]
    corners_mm: np.ndarray

    def __post_init__(self):
        c = np.array(self.corners_mm, dtype=np.float64).reshape(-1, 4, 3)
        c.setflags(write=False)
        object.__setattr__(self, "corners_mm", c)
        object.__setattr__(self, "ids", tuple(int(i) for i in self.ids))
        if len(self.ids) != len(c):
            raise ValueError("one id per marker")

    def __len__(self) -> int:
        return len(self.ids)

    def corners_of(self, marker_id: int) -> np.ndarray:
        """Corners of one marker, shape (4, 3), mm."""
        return self.corners_mm[self.ids.index(int(marker_id))]

    def to_dict(self) -> dict:
        """The markers file's content."""
        return {"dictionary": self.dictionary,
                "markers": [{"id": i, "corners_mm": c.tolist()} for i, c in zip(self.ids, self.corners_mm)]}


# ----------------------------------------------------------------- schema
#: Largest |x|, |y| of a marker corner (mm) and largest |z| (a marker on a post or a wall).
XY_LIMIT_MM, Z_LIMIT_MM = 100_000.0, 10_000.0
#: The largest OpenCV dictionary has 1000 markers, and ids are unique.
MAX_MARKERS = 1000
Corner = Annotated[list[number(ge=-XY_LIMIT_MM, le=XY_LIMIT_MM, unit="mm")], Field(min_length=3, max_length=3)]


class _MarkerModel(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    id: int = Field(ge=0, strict=True)
    corners_mm: Annotated[list[Corner], Field(min_length=4, max_length=4)]

    @field_validator("corners_mm")
    @classmethod
    def _quad(cls, v):
        p = np.asarray(v, float)
        if not np.all(np.isfinite(p)):
            raise ValueError("corner coordinates must be finite numbers")
        if np.any(np.abs(p[:, 2]) > Z_LIMIT_MM):
            raise ValueError(f"z must be a number >= {-Z_LIMIT_MM:g} and <= {Z_LIMIT_MM:g} mm")
        e = np.roll(p, -1, axis=0) - p
        if np.any(np.linalg.norm(e, axis=1) < 1.0):
            raise ValueError("marker sides must be at least 1 mm long")
        # planarity: the fourth corner in the plane of the first three
        n = np.cross(p[1] - p[0], p[3] - p[0])
        if np.linalg.norm(n) < 1e-9:
            raise ValueError("the four corners are collinear")
        n /= np.linalg.norm(n)
        if abs((p[2] - p[0]) @ n) > 0.01 * np.linalg.norm(p[2] - p[0]):
            raise ValueError("the four corners are not in one plane")
        # seen from above (the camera looks along +z), OpenCV's order is clockwise on screen,
        # i.e. a positive shoelace sum in the (x right, y down) table frame
        x, y = p[:, 0], p[:, 1]
        area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        if area <= 0:
            raise ValueError("corners must run clockwise as seen from the camera, in OpenCV's order "
                             "top-left, top-right, bottom-right, bottom-left of the marker")
        return v


class _MarkersModel(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    dictionary: str
    markers: list[_MarkerModel] = Field(min_length=1, max_length=MAX_MARKERS)
    description: str | None = Field(default=None, max_length=10_000)

    @field_validator("dictionary")
    @classmethod
    def _dict(cls, v):
        if v not in dictionary_names():
            raise ValueError(f"unknown ArUco dictionary {v!r}: use an OpenCV name such as DICT_4X4_50, "
                             "DICT_5X5_250, DICT_6X6_1000 or DICT_APRILTAG_36h11")
        return v


def _explain(err: dict, loc: str) -> str | None:
    if err["type"] in ("too_short", "too_long") and loc.endswith("corners_mm"):
        return f"a marker needs exactly 4 corners [[x, y, z] x 4], got {len(err.get('input', []))}"
    if err["type"] in ("too_short", "too_long") and "corners_mm[" in loc:
        return f"a corner needs 3 coordinates [x, y, z] in mm, got {len(err.get('input', []))}"
    if err["type"] == "int_type" and loc.endswith(".id"):
        return f"a marker id must be a whole number >= 0, got {json_type(err.get('input'))}"
    return None


def markers_from_dict(data) -> Markers:
    """Validate a markers file's content.

    Raises
    ------
    MarkersError
        Naming the first offending field, e.g. ``markers[2].corners_mm: ...``.
    """
    if not isinstance(data, dict):
        raise MarkersError("markers file: expected a JSON object with 'dictionary' and 'markers'")
    mk = data.get("markers")
    if isinstance(mk, (list, tuple)) and len(mk) > MAX_MARKERS:
        raise MarkersError(f"markers file: markers: {len(mk)} markers, more than the limit of {MAX_MARKERS}")
    m = validate(_MarkersModel, data, MarkersError, "markers file", _explain)
    n_dict = dictionary_size(m.dictionary)
    seen = set()
    for i, mk in enumerate(m.markers):
        if mk.id >= n_dict:
            raise MarkersError(f"markers file: markers[{i}].id: {mk.id} is not in {m.dictionary} "
                               f"(ids 0..{n_dict - 1})")
        if mk.id in seen:
            raise MarkersError(f"markers file: markers[{i}].id: duplicate id {mk.id}")
        seen.add(mk.id)
    return Markers(m.dictionary, tuple(mk.id for mk in m.markers),
                   np.array([mk.corners_mm for mk in m.markers], float))


def read_markers(path) -> Markers:
    """Read and validate a markers file (JSON).

    Raises
    ------
    MarkersError
        File missing, not JSON, or a field invalid (the message names it and the file).
    """
    from .io import read_json
    from .schema import LIMITS

    data = read_json(path, "markers file", MarkersError, LIMITS["markers_bytes"])
    try:
        return markers_from_dict(data)
    except MarkersError as exc:
        raise MarkersError(f"{exc} ({path})") from None


def markers_around(bounds_mm, marker_mm: float, *, per_side: int = 2, dictionary: str = "DICT_5X5_250",
                   first_id: int = 0, z_mm: float = 0.0) -> Markers:
    """Square markers lying flat on the table, centred on the border of a rectangle.

    Parameters
    ----------
    bounds_mm : (x0, y0, x1, y1)
        The rectangle in the table frame, mm (e.g. the pallet area around the panel).
    marker_mm : float
        Side of each marker's black square, mm.
    per_side : int
        Markers on each side of the rectangle besides the four corners (0: corners only).
    dictionary : str
    first_id : int
    z_mm : float
        Height of the marker plane (0: on the table).

    Returns
    -------
    Markers
        ``4 + 4 * per_side`` markers, upright in the table frame (marker top toward -y).
    """
    x0, y0, x1, y1 = (float(v) for v in bounds_mm)
    centres = []
    for k in range(per_side + 1):
        t = k / (per_side + 1)
        centres += [(x0 + t * (x1 - x0), y0), (x1, y0 + t * (y1 - y0)),
                    (x1 - t * (x1 - x0), y1), (x0, y1 - t * (y1 - y0))]
    h = 0.5 * marker_mm
    quad = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    corners = np.array([np.column_stack([quad + c, np.full(4, z_mm)]) for c in centres])
    return Markers(dictionary, tuple(range(first_id, first_id + len(centres))), corners)


# ----------------------------------------------------------------- points
def parse_points_csv(text: str, source: str = "points file") -> tuple[np.ndarray, np.ndarray]:
    """Parse surveyed reference points.

    Parameters
    ----------
    text : str
        CSV with header ``u_px,v_px,x_mm,y_mm,z_mm``.

    Returns
    -------
    points_px : ndarray, shape (N, 2)
    points_table_mm : ndarray, shape (N, 3)

    Raises
    ------
    InputError
        Wrong header, a non-numeric value (line named), or no rows.
    """
    rows = list(csv.reader(_io.StringIO(text)))
    rows = [r for r in rows if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise InputError(f"{source}: empty; expected a header {','.join(POINTS_HEADER)}")
    header = tuple(c.strip() for c in rows[0])
    if header != POINTS_HEADER:
        raise InputError(f"{source}: header must be {','.join(POINTS_HEADER)}, got {','.join(header)}")
    vals = []
    for k, r in enumerate(rows[1:], start=2):
        if len(r) != 5:
            raise InputError(f"{source}: row {k}: expected 5 values, got {len(r)}")
        try:
            v = [float(c) for c in r]
        except ValueError:
            raise InputError(f"{source}: row {k}: values must be numbers: {','.join(r)}") from None
        if not np.all(np.isfinite(v)):
            raise InputError(f"{source}: row {k}: values must be finite")
        vals.append(v)
    if not vals:
        raise InputError(f"{source}: no points")
    a = np.array(vals, float)
    return np.ascontiguousarray(a[:, :2]), np.ascontiguousarray(a[:, 2:])


def read_points(path) -> tuple[np.ndarray, np.ndarray]:
    """Read a points CSV file (see :func:`parse_points_csv`)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"points file not found: {p}")
    try:
        text = p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"points file is not UTF-8 text: {p}") from None
    return parse_points_csv(text, f"points file {p}")
