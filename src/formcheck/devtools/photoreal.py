"""Scoring on scene sets from another renderer (``../shared/scenes``): every case inspected, its
errors against the case's truth, and a summary (measured, MAE, wrong edges, false passes, U
coverage). Used by ``make bench`` and by ``tests/detect/test_photoreal.py``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..design import SIDE_NAMES
from ..pipeline import inspect
from .protocol import WRONG_EDGE_MM, number_at, side_offset_errors

__all__ = ["photoreal"]

SIDES = SIDE_NAMES


def _named(rep: dict, dv: dict) -> list:
    """(kind, error, U, name) of every value the report measured: width ``w``, height ``h`` and each
    side's orientation ``o`` (a side or dimension not measured is left out)."""
    out = []
    for k, key in (("w", "width"), ("h", "height")):
        v, U = number_at(rep, key, "deviation_mm"), number_at(rep, key, "uncertainty", "U_mm")
        if v is not None:
            out.append((k, v - dv[f"{key}_mm"], np.inf if U is None else U, key))
    for n in SIDES:
        sd = (rep.get("sides") or {}).get(n) or {}
        v, U = number_at(sd, "orientation_deviation_deg"), number_at(sd, "uncertainty", "orientation_deg")
        if v is not None:
            out.append(("o", v - dv["orientation_deg"][n], np.inf if U is None else U, n))
    return out


def photoreal(set_dir) -> dict | None:
    """Score the guided detector on a set of scenes from another renderer (``../shared/scenes/NAME``:
    ``manifest.json`` and per case an image, ``design.json``, ``camera.yaml`` and ``truth.json``).

    Returns per case the verdict, the expected verdict and the errors with their U, and a summary:
    measured, MAE and max of width/height, orientation MAE, wrong edges (width or height over 5 mm
    off; and ``sides_wrong_edge``: sides over 5 mm off their true offset, in every case, also those
    not fully measured), false passes and the fraction of errors within U; None when the set is not
    there.
    """

    root = Path(set_dir)
    if not (root / "manifest.json").is_file():
        return None
    cases = []
    for c in json.loads((root / "manifest.json").read_text())["cases"]:
        d = root / c["case"]
        t = json.loads((d / "truth.json").read_text())
        rep = inspect(d / t["image"], d / "design.json", d / "camera.yaml", command="bench").to_dict()
        named = _named(rep, t["deviations"])
        errs = [(k, e, U) for k, e, U, _ in named]
        # fully measured as ../shared/scenes/score.py counts it: width, height, and the orientations
        # of the left, right and bottom sides
        full = len([n for _, _, _, n in named if n in ("width", "height", "left", "right", "bottom")]) == 5
        # every side measured, also in a case not fully measured: more than 5 mm off is another edge
        offs = side_offset_errors(rep, t["deviations"].get("offset_mm", {}))
        cases.append(
            {
                "case": c["case"],
                "expected": t["expected"],
                "verdict": rep["verdict"],
                "errors": errs,
                "measured": full,
                "side_offset_errors_mm": offs,
            }
        )

    def arr(k):
        return np.array([abs(e) for c in cases for kk, e, _ in c["errors"] if kk == k])

    w, h, o = arr("w"), arr("h"), arr("o")
    dims = np.concatenate([w, h])
    within = [abs(e) <= U for c in cases for _, e, U in c["errors"]]
    summary = {
        "cases": len(cases),
        "measured": sum(c["measured"] for c in cases),
        "mae_w_mm": float(w.mean()) if len(w) else None,
        "mae_h_mm": float(h.mean()) if len(h) else None,
        "max_mm": float(dims.max()) if len(dims) else None,
        "mae_o_deg": float(o.mean()) if len(o) else None,
        "bias_mm": float(np.mean([e for c in cases for k, e, _ in c["errors"] if k in "wh"])) if len(dims) else None,
        "wrong_edges": int(np.sum(dims > WRONG_EDGE_MM)),
        "sides_wrong_edge": sum(e > WRONG_EDGE_MM for c in cases for e in c["side_offset_errors_mm"]),
        "sides_measured": sum(len(c["side_offset_errors_mm"]) for c in cases),
        "false_passes": sum(c["verdict"] == "pass" and c["expected"] in ("fail", "not-pass") for c in cases),
        "within_U": float(np.mean(within)) if within else None,
        "verdicts_right": sum(
            c["verdict"] == c["expected"] or (c["expected"] == "not-pass" and c["verdict"] != "pass")
            for c in cases
            if c["expected"] != "borderline"
        ),
    }
    return {"summary": summary, "cases": cases}
