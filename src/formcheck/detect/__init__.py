"""The detection stage: find the formwork in the image and measure its contours.

Two implementations of one stage, chosen by name (``--detector``), each with its option set
(:mod:`formcheck.detect.params`):

- ``guided`` (default, :mod:`formcheck.detect.guided`): model-guided sub-pixel edge
  measurement. Its steps are modules of their own, in the order they run:
  :mod:`~formcheck.detect.bands` (a side's frame and coarse samples),
  :mod:`~formcheck.detect.coarse` (lines and proposals),
  :mod:`~formcheck.detect.crosssection` (which edge is which),
  :mod:`~formcheck.detect.subpixel` (edge points and one edge's fits),
  :mod:`~formcheck.detect.linefit` (robust line fits),
  :mod:`~formcheck.detect.side` (a side's measurement and uncertainty),
  :mod:`~formcheck.detect.circle` (round openings: centre and diameter on the plane of their top
  edge, ``kind="circle"``);
- ``harris`` (:mod:`formcheck.detect.harris`): the reference paper's baseline, Harris corners
  matched to the projected design corners (:mod:`formcheck.detect.match`).

Each returns a :class:`Detection` (:mod:`formcheck.detect.result`). A new detector is a module
with ``detect(gray, camera, design, **params) -> Detection`` and a pydantic option set, added to
:data:`DETECTORS` (``docs/architecture.md``); it may also offer ``plan(camera, design, **params)``,
its pixel-free work, which the pipeline makes while the image decodes (:func:`get_planner`), and
its ``detect`` may take ``ready=``, to start on the rows decoded so far (:func:`reads_rows`).
"""

from __future__ import annotations

import importlib

from pydantic import BaseModel

from ..errors import InputError
from .params import GuidedParams, HarrisParams, ParamRange, param_ranges, parse_params
from .result import ContourMeasurement, Detection, SideStats, lines_to_corners

__all__ = [
    "SideStats",
    "ContourMeasurement",
    "Detection",
    "DETECTORS",
    "get_detector",
    "get_planner",
    "reads_rows",
    "lines_to_corners",
    "PARAM_RANGES",
    "ParamRange",
    "check_detector_params",
    "detector_param_names",
    "GuidedParams",
    "HarrisParams",
]

#: detector name -> (module, function, option set). The modules are imported when first used.
DETECTORS: dict[str, tuple[str, str, type[BaseModel]]] = {
    "guided": ("formcheck.detect.guided", "detect", GuidedParams),
    "harris": ("formcheck.detect.harris", "detect", HarrisParams),
}

#: detector -> parameter -> the values it may take.
PARAM_RANGES = {name: param_ranges(model) for name, (_, _, model) in DETECTORS.items()}


def _entry(name: str):
    if name not in DETECTORS:
        raise InputError(f"unknown detector {name!r}: choose one of {', '.join(DETECTORS)}")
    return DETECTORS[name]


def detector_param_names(name: str) -> list[str]:
    """Names of the parameters a detector accepts (for checking user input before a run)."""
    return list(_entry(name)[2].model_fields)


def check_detector_params(name: str, params) -> dict:
    """Check a detector's parameters (names and ranges, :data:`PARAM_RANGES`) before it runs.

    Returns the parameters as a dict. Raises :class:`~formcheck.errors.InputError` naming the
    first bad one and what it may be.
    """
    parse_params(_entry(name)[2], params, name)
    return dict(params or {})


def get_detector(name: str):
    """The ``detect(gray, camera, design, **params) -> Detection`` function of a detector."""
    mod, fn, _ = _entry(name)
    return getattr(importlib.import_module(mod), fn)


def get_planner(name: str):
    """A detector's ``plan(camera, design, **params)``, or None when it has none: the part of its
    work that needs no pixel, made while the image decodes and handed to its ``detect`` as
    ``plan=`` (``docs/architecture.md``)."""
    mod, _, _ = _entry(name)
    return getattr(importlib.import_module(mod), "plan", None)


def reads_rows(name: str) -> bool:
    """Whether a detector's ``detect`` takes ``ready=``: it can start on an image still decoding from
    the top, waiting for the rows it reads (:class:`formcheck.files.ImageReading`)."""
    import inspect

    return "ready" in inspect.signature(get_detector(name)).parameters
