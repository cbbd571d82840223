"""The paper's quantitative protocol (its section 5.1, Table 1), on generated scenes.

A grid of 7 values for each of: left side orientation, right side orientation, width and height
deviation (7^4 = 2401 scenes). Width deviations move the right side, height deviations the bottom
side; orientations rotate the left and right sides about their midpoints. Each scene is inspected
and the measured deviations are compared with the truth.

Issue 10's shapes protocol (``--scene shapes``) is in :mod:`formcheck.devtools.shapes_protocol`;
its cases run through :func:`run_cases` too.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import rectangle_design
from ..detect import get_detector
from ..measure import Tolerances
from ..report import build_report
from ..synth import Deviations, SceneOptions, default_camera, generate
from .shapes_protocol import WRONG_EDGE_MM, ShapeSpec, run_shape_case

__all__ = [
    "PAPER_TABLE_1",
    "grid",
    "subset",
    "number_at",
    "run_case",
    "run_cases",
    "summarize",
    "table_text",
    "ValidationSpec",
]

#: The paper's Table 1: parameter -> (MAE, max, RMSE, std), mm or degrees.
PAPER_TABLE_1 = {
    "dw_mm": (0.99, 2.87, 1.16, 0.70),
    "dh_mm": (1.12, 2.11, 1.17, 0.35),
    "dol_deg": (0.019, 0.046, 0.022, 0.012),
    "dor_deg": (0.020, 0.054, 0.024, 0.013),
}
ORIENT_VALUES_DEG = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)
SIZE_VALUES_MM = (-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0)


@dataclass(frozen=True)
class ValidationSpec:
    """Scene settings shared by every case of a validation run."""

    scene: str = "ideal"
    image_size: tuple[int, int] = (2592, 1944)
    width_mm: float = 3000.0
    height_mm: float = 1500.0
    thickness_mm: float = 200.0
    camera_height_mm: float = 4500.0
    detectors: tuple[str, ...] = ("guided", "harris")
    seed: int = 0


def grid() -> list[tuple[float, float, float, float]]:
    """All (dol_deg, dor_deg, dw_mm, dh_mm) cases, 2401 of them."""
    return list(itertools.product(ORIENT_VALUES_DEG, ORIENT_VALUES_DEG, SIZE_VALUES_MM, SIZE_VALUES_MM))


def subset(n: int | None, seed: int) -> list[tuple[int, tuple]]:
    """``(index, case)`` pairs of the grid: all of them, or ``n`` drawn without replacement (seeded),
    in grid order."""
    cases = list(enumerate(grid()))
    if n is None:
        return cases
    idx = np.random.default_rng(seed).choice(len(cases), size=min(n, len(cases)), replace=False)
    return [cases[i] for i in sorted(idx)]


def run_cases(spec, cases: list, jobs: int | None = None, progress=None) -> list[dict]:
    """Every case's rows (:func:`run_case`), on ``jobs`` worker processes (default: all cores);
    ``progress(k)`` is called as cases finish, in order."""
    tasks = [(spec, i, c) for i, c in cases]
    n_jobs = jobs or os.cpu_count() or 1
    rows: list[dict] = []
    results: Iterator[list[dict]]
    if n_jobs == 1:
        results = map(run_case, tasks)
    else:
        ex = ProcessPoolExecutor(n_jobs)
        results = ex.map(run_case, tasks, chunksize=4)
    try:
        for r in results:
            rows += r
            if progress is not None:
                progress(1)
    finally:
        if n_jobs != 1:
            ex.shutdown(cancel_futures=True)
    return rows


_CACHE: dict = {}


def _setup(spec: ValidationSpec):
    key = spec
    if key not in _CACHE:
        d = rectangle_design(spec.width_mm, spec.height_mm, spec.thickness_mm, panel_id="validate")
        _CACHE[key] = (d, default_camera(d, image_size=spec.image_size, height_mm=spec.camera_height_mm))
    return _CACHE[key]


def _realistic_setup(spec: ValidationSpec, seed: int):
    """A realistic case's own pallet: profile height 160-300 mm, the camera tilted up to 8° off
    nadir with lens distortion, the panel placed up to 40 mm off its design position (as the
    photoreal scenes of ../shared/scenes vary them)."""
    import numpy as np

    rng = np.random.default_rng([seed, 7])
    d = rectangle_design(spec.width_mm, spec.height_mm, float(rng.uniform(160.0, 300.0)), panel_id="validate")
    tilt = rng.uniform(0.0, 8.0) * np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a)])
    cam = default_camera(
        d,
        image_size=spec.image_size,
        height_mm=spec.camera_height_mm,
        tilt_deg=(float(tilt[0]), float(tilt[1])),
        dist=(-0.06, 0.02, 0.0, 0.0, 0.0),
    )
    return d, cam, tuple(float(x) for x in rng.uniform(-40.0, 40.0, 2))


def number_at(d, *keys) -> float | None:
    """The finite number at ``d[k0][k1]...`` of a report, or None (missing, None: not measured)."""
    for k in keys:
        if not isinstance(d, dict) or d.get(k) is None:
            return None
        d = d[k]
    return float(d) if isinstance(d, (int, float)) and np.isfinite(d) else None


def side_offset_errors(rep: dict, true_offsets_mm: dict) -> list[float]:
    """|measured − true| offset (mm) of every side the report measured, by the truth's side names,
    whatever became of the rest of the scene."""
    return [
        abs(got - true)
        for name, true in true_offsets_mm.items()
        if (got := number_at(rep, "sides", name, "offset_mm")) is not None
    ]


def _side_offsets(rep: dict, truth: dict) -> dict:
    """How many sides the report measured, and how many of them stand more than ``WRONG_EDGE_MM`` off
    their true offset (another edge): a scene that is not fully measured does not enter the error
    table, and its wrong edges must not hide there."""
    errs = side_offset_errors(rep, {n: s["offset_mm"] for n, s in truth["sides"].items()})
    return {"sides_measured": len(errs), "sides_wrong_edge": sum(e > WRONG_EDGE_MM for e in errs)}


def run_case(args) -> list[dict]:
    """Render one case and inspect it with each detector; one row per detector (a shape case:
    :func:`run_shape_case`)."""
    if isinstance(args[0], ShapeSpec):
        return run_shape_case(*args)
    from .gross_protocol import GrossSpec, run_gross_case  # it builds on this module's scenes

    if isinstance(args[0], GrossSpec):
        return run_gross_case(*args)
    spec, index, (dol, dor, dw, dh) = args

    d, cam = _setup(spec)
    seed = spec.seed * 100003 + index
    placement = (0.0, 0.0)
    if spec.scene == "realistic":
        d, cam, placement = _realistic_setup(spec, seed)
    dev = Deviations(offsets_mm=(0.0, dw, dh, 0.0), rotations_deg=(0.0, dor, 0.0, dol), placement_mm=placement)
    sc = generate(d, cam, dev, options=SceneOptions(kind=spec.scene, seed=seed))
    t = sc.truth
    rows = []
    for name in spec.detectors:
        det = get_detector(name)(sc.image, cam, d)
        rep = build_report(d, cam, det, Tolerances()).to_dict()
        row = {
            "case": index,
            "detector": name,
            "dol_deg": dol,
            "dor_deg": dor,
            "dw_mm": dw,
            "dh_mm": dh,
            "verdict": rep["verdict"],
            **_side_offsets(rep, t),
        }
        keys: list[tuple[str, ...]] = [("width", "deviation_mm"), ("height", "deviation_mm")]
        keys += [("sides", n, "orientation_deviation_deg") for n in ("left", "right")]
        if any(number_at(rep, *k) is None for k in keys):  # a dimension or side not measured
            row.update(
                {
                    "measured": False,
                    "err_dw_mm": None,
                    "err_dh_mm": None,
                    "err_dol_deg": None,
                    "err_dor_deg": None,
                    "reason": "; ".join(rep["reasons"])[:200],
                }
            )
        else:
            row.update(
                {
                    "measured": True,
                    "err_dw_mm": rep["width"]["deviation_mm"] - t["width_deviation_mm"],
                    "err_dh_mm": rep["height"]["deviation_mm"] - t["height_deviation_mm"],
                    "err_dol_deg": rep["sides"]["left"]["orientation_deviation_deg"]
                    - t["sides"]["left"]["orientation_deviation_deg"],
                    "err_dor_deg": rep["sides"]["right"]["orientation_deviation_deg"]
                    - t["sides"]["right"]["orientation_deviation_deg"],
                    "U_dw_mm": rep["width"]["uncertainty"]["U_mm"],
                    "U_dh_mm": rep["height"]["uncertainty"]["U_mm"],
                    "U_dol_deg": rep["sides"]["left"]["uncertainty"]["orientation_deg"],
                    "U_dor_deg": rep["sides"]["right"]["uncertainty"]["orientation_deg"],
                    "truth_in_tolerance": bool(
                        abs(t["width_deviation_mm"]) <= 5
                        and abs(t["height_deviation_mm"]) <= 5
                        and all(abs(v["orientation_deviation_deg"]) <= 1 for v in t["sides"].values())
                    ),
                    "reason": "",
                }
            )
        rows.append(row)
    return rows


def summarize(rows: list[dict]) -> dict:
    """Per detector: MAE, max, RMSE, std of each error, and how many cases were measured."""
    out = {}
    for name in sorted({r["detector"] for r in rows}):
        rs = [r for r in rows if r["detector"] == name]
        ok = [r for r in rs if r["measured"]]
        stats: dict[str, Any] = {"cases": len(rs), "measured": len(ok)}
        for key in ("dw_mm", "dh_mm", "dol_deg", "dor_deg"):
            e = np.array([r[f"err_{key}"] for r in ok], float)
            if len(e) == 0:
                stats[key] = None
                continue
            U = np.array([r.get(f"U_{key}") for r in ok], float)
            stats[key] = {
                "mae": float(np.mean(np.abs(e))),
                "max": float(np.max(np.abs(e))),
                "rmse": float(np.sqrt(np.mean(e**2))),
                "std": float(np.std(e)),
                "within_U": float(np.mean(np.abs(e) <= U)) if np.all(np.isfinite(U)) else None,
            }
        # decisions against the truth: a "pass" on a scene out of tolerance is the worst error
        stats["false_pass"] = sum(1 for r in rs if r["verdict"] == "pass" and r.get("truth_in_tolerance") is False)
        if any("sides_measured" in r for r in rs):  # rows of results written before it was counted lack it
            stats["sides_measured"] = sum(r.get("sides_measured", 0) for r in rs)
            stats["sides_wrong_edge"] = sum(r.get("sides_wrong_edge", 0) for r in rs)
        stats["verdicts"] = {v: sum(1 for r in rs if r["verdict"] == v) for v in ("pass", "fail", "inconclusive")}
        out[name] = stats
    return out


def table_text(summary: dict) -> str:
    """Table 1 layout, each detector beside the paper."""
    lines = []
    head = f"{'parameter':<10}{'source':<22}{'MAE':>10}{'max':>10}{'RMSE':>10}{'std':>10}{'within U':>10}"
    lines.append(head)
    lines.append("-" * len(head))
    for key, unit in (("dw_mm", "mm"), ("dh_mm", "mm"), ("dol_deg", "deg"), ("dor_deg", "deg")):
        fmt = ".3f" if unit == "mm" else ".4f"
        p = PAPER_TABLE_1[key]
        lines.append(f"{key:<10}{'paper':<22}" + "".join(f"{v:>10{fmt}}" for v in p))
        for name, st in summary.items():
            s = st.get(key)
            label = f"{name} ({st['measured']}/{st['cases']})"
            if s is None:
                lines.append(f"{'':<10}{label:<22}{'not measured':>40}")
            else:
                cov = "" if s.get("within_U") is None else f"{100 * s['within_U']:>9.1f}%"
                lines.append(
                    f"{'':<10}{label:<22}" + "".join(f"{s[m]:>10{fmt}}" for m in ("mae", "max", "rmse", "std")) + cov
                )
    lines.append("")
    for name, st in summary.items():
        v = st.get("verdicts", {})
        lines.append(
            f"{name}: verdicts pass {v.get('pass', 0)}, fail {v.get('fail', 0)}, inconclusive "
            f"{v.get('inconclusive', 0)}; false passes (pass on a scene out of tolerance): "
            f"{st.get('false_pass', 0)}"
        )
        if "sides_measured" in st:
            lines.append(
                f"{name}: sides measured {st['sides_measured']} (in every scene, also those not fully measured), "
                f"on another edge (over {WRONG_EDGE_MM:g} mm off): {st['sides_wrong_edge']}"
            )
    return "\n".join(lines)
