"""The detection stage: find the formwork in the image and measure its contours.

Two implementations of one stage, chosen by name (``--detector``):

- ``guided`` (default, :mod:`formcheck.detect.guided`): model-guided sub-pixel edge
  measurement in bands across each predicted side, robust line fits, corners by intersection;
- ``harris`` (:mod:`formcheck.detect.harris`): the reference paper's baseline, Harris corners
  matched to the projected design corners (:mod:`formcheck.match`).

Each returns a :class:`Detection`: per contour either a parameter vector with its
covariance and the function that turns it into corners (so uncertainties propagate into every
deviation), or the reason it could not be measured.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..deviation import line_intersection

__all__ = ["SideStats", "ContourMeasurement", "Detection", "DETECTORS", "get_detector", "lines_to_corners",
           "PARAM_RANGES", "check_detector_params"]


@dataclass(frozen=True)
class SideStats:
    """Evidence behind one measured side.

    Attributes
    ----------
    name : str
    n_points : int
        Edge points used in the fit (inliers).
    fraction_seen : float
        Fraction of the side's length (0..1) where the edge was found and used.
    rms_mm : float
        RMS residual of the inliers about the fitted line, mm.
    straightness_mm : float
        Largest deviation of the (smoothed) edge from its fitted line, mm: a bowed profile.
    reason : str or None
        Why the side could not be measured, if it could not.
    """

    name: str
    n_points: int = 0
    fraction_seen: float = 0.0
    rms_mm: float = float("nan")
    straightness_mm: float = float("nan")
    reason: str | None = None


def lines_to_corners(x, ref_start, ref_dir, ref_normal) -> np.ndarray:
    """Corners from four side lines in band coordinates.

    Side i is the line ``ref_start[i] + a_i·m_i + u·(ref_dir[i] + b_i·m_i)`` where
    ``x = [a_0, b_0, ..., a_3, b_3]`` and ``m_i = ref_normal[i]``; corner i is the
    intersection of sides i-1 and i. Shapes: x (8,), refs (4, 2); returns (4, 2).
    """
    x = np.asarray(x, float).reshape(4, 2)
    p = ref_start + x[:, :1] * ref_normal
    d = ref_dir + x[:, 1:] * ref_normal
    prev = np.array([3, 0, 1, 2])
    return line_intersection(p[prev], d[prev], p, d)


@dataclass(frozen=True, eq=False)
class ContourMeasurement:
    """One measured contour (outline or opening).

    Attributes
    ----------
    id : str
    reason : str or None
        None when measured; otherwise why not (the corners are then None).
    x, cov_x : ndarray
        Parameters and their covariance (``kind`` says which).
    kind : str
        ``"lines"``: x are (a, b) per side for :func:`lines_to_corners` with ``ref``;
        ``"corners"``: x are the four corners (x0, y0, ..., x3, y3), mm.
    ref : tuple of ndarray or None
        ``(start, dir, normal)`` of the band frames for ``"lines"``.
    sides : tuple of SideStats
    corners_seen : ndarray of bool, shape (4,)
    edge_points_px : tuple of ndarray
        Per side, the image positions of the edge points used (for the overlay).
    """

    id: str
    reason: str | None = None
    x: np.ndarray | None = None
    cov_x: np.ndarray | None = None
    kind: str = "corners"
    ref: tuple | None = None
    sides: tuple[SideStats, ...] = ()
    corners_seen: np.ndarray = field(default_factory=lambda: np.ones(4, bool))
    edge_points_px: tuple = ()
    warnings: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.reason is None

    def corners_from(self, x) -> np.ndarray:
        """Corners (4, 2) in mm for a parameter vector (the measured one or a perturbed one)."""
        if self.kind == "lines":
            return lines_to_corners(x, *self.ref)
        return np.asarray(x, float).reshape(4, 2)

    @property
    def corners_mm(self) -> np.ndarray | None:
        return None if self.x is None else self.corners_from(self.x)


@dataclass(frozen=True, eq=False)
class Detection:
    """What a detector found.

    Attributes
    ----------
    detector : str
    contours : dict of str to ContourMeasurement
        Keyed by contour id (``"outline"`` and each opening's id).
    reason : str or None
        A global failure (e.g. panel not found); None otherwise.
    diagnostics : dict
        Detector-specific facts for the report and overlay (JSON-serialisable values or arrays).
    """

    detector: str
    contours: dict
    reason: str | None = None
    diagnostics: dict = field(default_factory=dict)


#: detector name -> (module, function)
DETECTORS = {
    "guided": ("formcheck.detect.guided", "detect"),
    "harris": ("formcheck.detect.harris", "detect"),
}


def detector_param_names(name: str) -> list[str]:
    """Names of the parameters a detector accepts (for checking user input before a run)."""
    import dataclasses
    import inspect

    import sys

    fn = get_detector(name)
    params = getattr(sys.modules[fn.__module__], "GuidedParams", None)
    if params is not None:
        return [f.name for f in dataclasses.fields(params)]
    sig = inspect.signature(fn)
    return [n for n, prm in sig.parameters.items() if prm.kind is inspect.Parameter.KEYWORD_ONLY]


@dataclass(frozen=True)
class ParamRange:
    """The values a detector parameter may take (checked before a run: ``docs/detector.md``).

    ``lo``/``hi`` bound a number (``lo_open``/``hi_open``: the bound itself excluded);
    ``integer``: a whole number; ``choices``: one of these values; ``nullable``: None allowed.
    Upper bounds keep the run's time and memory bounded (a wider search costs more).
    """

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    choices: tuple = ()
    nullable: bool = False

    def describe(self) -> str:
        if self.choices:
            return "one of " + ", ".join(str(c) for c in self.choices)
        what = "a whole number" if self.integer else "a finite number"
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {self.hi:g}")
        return f"{what} {' and '.join(parts)}".strip() + (" (or none)" if self.nullable else "")

    def ok(self, v) -> bool:
        import math
        import numbers

        if v is None:
            return self.nullable
        if self.choices:
            return any(v == c and type(v) is type(c) for c in self.choices)
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            return False
        if self.integer and not isinstance(v, numbers.Integral):
            return False
        f = float(v) if abs(v) < 1e308 else math.inf
        if not math.isfinite(f):
            return False
        if self.lo is not None and (f <= self.lo if self.lo_open else f < self.lo):
            return False
        if self.hi is not None and (f >= self.hi if self.hi_open else f > self.hi):
            return False
        return True


_R = ParamRange
#: detector -> parameter -> allowed values. Parameters a detector has that are not listed here are
#: checked by the detector only.
PARAM_RANGES = {
    "guided": {
        "polarity": _R(choices=("auto", "rising", "falling")),
        "coarse_search_mm": _R(0, 400, lo_open=True),
        "max_angle_deg": _R(0, 15, lo_open=True),
        "strip_mm": _R(1, 200),
        "min_contrast": _R(0, 5, lo_open=True),  # a step of log linear light (0.05: 5 % of the light)
        "min_profile_width_mm": _R(1, 1000),
        "max_profile_width_mm": _R(1, 1000),
        "ambiguity": _R(0, 1, lo_open=True),
        "fine_halfwidth_mm": _R(0, 100, lo_open=True, nullable=True),
        "end_margin_mm": _R(0, 1000),
        "min_fraction_seen": _R(0, 1, lo_open=True),
        "min_points": _R(3, 100_000, integer=True),
        "corner_reach": _R(0, 1),
        "max_rms_px": _R(0, 100, lo_open=True),
        "systematic_px": _R(0, 10),
        "edge_on_px": _R(0, 1000),
        "edge_on_bias_px": _R(0, 10),
        "max_step_mm": _R(0, 1000, lo_open=True),
    },
    "harris": {
        "block_size": _R(2, 31, integer=True),
        "ksize": _R(choices=(1, 3, 5, 7)),
        "k": _R(0, 0.25, lo_open=True),
        "rel_threshold": _R(0, 1, lo_open=True, hi_open=True),
        "nms_radius_px": _R(1, 100, integer=True),
        "subpix_window_px": _R(1, 50, integer=True),
        "search_radius_px": _R(0, 500, lo_open=True),
        "corner_sigma_px": _R(0, 100, lo_open=True),
        "clahe": _R(choices=(True, False)),
        "roi_margin_px": _R(0, 2000),
    },
}


def check_detector_params(name: str, params) -> dict:
    """Check a detector's parameters (names and ranges, :data:`PARAM_RANGES`) before it runs.

    Returns the parameters as a dict. Raises :class:`~formcheck.errors.InputError` naming the
    first bad one and what it may be.
    """
    from collections.abc import Mapping

    from ..errors import InputError

    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise InputError(f"detector_params must be a dict of parameter names to values, got {type(params).__name__}")
    params = dict(params)
    known = detector_param_names(name)
    unknown = sorted(str(k) for k in params if k not in known)
    if unknown:
        raise InputError(f"bad detector parameter for {name}: {', '.join(unknown)} (known: {', '.join(known)})")
    ranges = PARAM_RANGES.get(name, {})
    for k, v in params.items():
        r = ranges.get(k)
        if r is not None and not r.ok(v):
            shown = repr(v) if isinstance(v, str) else str(v)
            raise InputError(f"detector parameter {k} must be {r.describe()}, got {shown[:40]}")
    if name == "guided" and {"min_profile_width_mm", "max_profile_width_mm"} <= set(known):
        lo = params.get("min_profile_width_mm")
        hi = params.get("max_profile_width_mm")
        if lo is not None and hi is not None and lo > hi:
            raise InputError("detector parameters: min_profile_width_mm must not exceed max_profile_width_mm")
    return params


def get_detector(name: str):
    """The ``detect(gray, camera, design, **params) -> Detection`` function of a detector."""
    import importlib

    from ..errors import InputError

    if name not in DETECTORS:
        raise InputError(f"unknown detector {name!r}: choose one of {', '.join(DETECTORS)}")
    mod, fn = DETECTORS[name]
    return getattr(importlib.import_module(mod), fn)
