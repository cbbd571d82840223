"""Issue 10's validation protocol on shapes (``formcheck validate --scene shapes``, :class:`ShapeSpec`).

:data:`N_SHAPE_CASES` ideal scenes cycling through :data:`SHAPES` (an L-shaped wall with a door and
a round opening, a wall with a notch, a cut corner and a window, a slab with two round openings, and
the three on one pallet), each with seeded random deviations
(:func:`formcheck.synth.randomdev.random_deviations`); every element is inspected with the guided
detector and judged by :func:`formcheck.report.build_pallet_report`, and every deviation of every
contour is compared with the truth, in the definitions of :mod:`formcheck.measure.deviation` (one
row per value, and one per element for its verdict). The cases run through
:func:`formcheck.devtools.protocol.run_cases` like the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..design import Pallet
from ..detect import get_detector
from ..measure import K_COVERAGE, Tolerances, deviation_covariance
from ..measure.uncertainty import contour_layout
from ..report import build_pallet_report
from ..synth import SceneOptions, default_camera, generate_pallet
from ..synth.examples import example_pallet, l_wall, notched_wall, round_slab
from ..synth.randomdev import DeviationRanges, random_deviations

__all__ = [
    "SHAPES",
    "N_SHAPE_CASES",
    "SHAPE_TARGETS",
    "ShapeSpec",
    "shape_cases",
    "run_shape_case",
    "summarize_shapes",
    "shapes_table_text",
]

#: The shapes cycled through by the cases: one element each, and the three on one pallet.
SHAPES = ("l_wall", "notched_wall", "round_slab", "pallet")
#: Cases of the full shapes protocol.
N_SHAPE_CASES = 40
#: A side measured this far (mm) from its true offset was measured on another edge (a profile's
#: edges are centimetres apart; a good side is off by tenths). Shared with the paper's protocol.
WRONG_EDGE_MM = 5.0
#: The groups of straight sides' offsets (a side far off its true offset stands on another edge).
SIDE_GROUPS = ("side offset", "opening side offset")
#: Issue 10's accuracy targets on ideal shapes: largest mean absolute error of a group, mm.
SHAPE_TARGETS = {"side offset": 0.02, "opening size": 0.02, "circle diameter": 0.05}


@dataclass(frozen=True)
class ShapeSpec:
    """Settings shared by every case of a shapes run (the guided detector): ``kind`` "ideal" (the
    accuracy targets' scenes) or "realistic" (sRGB JPEG with the realistic layers, as
    ``synth --kind realistic``: finishes, the fixed steel edge, magnets, dirt, shadows, noise)."""

    kind: Literal["ideal", "realistic"] = "ideal"
    image_size: tuple[int, int] = (2592, 1944)
    camera_height_mm: float = 4500.0
    seed: int = 0
    ranges: DeviationRanges = DeviationRanges(
        offset_mm=3.0, rotation_deg=0.6, placement_mm=20.0, placement_deg=0.3, opening_mm=4.0
    )

    def __post_init__(self):
        if self.kind not in ("ideal", "realistic"):
            raise ValueError(f"shapes: unknown scene kind {self.kind!r} (ideal or realistic)")


def shape_cases(n: int | None, seed: int) -> list[tuple[int, str]]:
    """``(index, shape)`` of the shapes protocol: all :data:`N_SHAPE_CASES`, or ``n`` of them drawn
    without replacement (seeded), in order."""
    cases = [(i, SHAPES[i % len(SHAPES)]) for i in range(N_SHAPE_CASES)]
    if n is None:
        return cases
    idx = np.random.default_rng([seed, 10]).choice(len(cases), size=min(n, len(cases)), replace=False)
    return [cases[i] for i in sorted(idx)]


def _shape_pallet(shape: str) -> Pallet:
    if shape == "pallet":
        return example_pallet("shapes")
    make = {"l_wall": l_wall, "notched_wall": notched_wall, "round_slab": round_slab}[shape]
    return Pallet(shape, (make((0.0, 0.0)),))


def _group(kind: str, field: str) -> str:
    """The summary group of a contour's deviation field."""
    base = field.rsplit("_", 1)[0] if field[-1].isdigit() else field
    if kind == "outline":
        return {
            "offset": "side offset",
            "orientation": "side orientation",
            "extent_x": "element extent",
            "extent_y": "element extent",
        }.get(base, "element diagonal")
    if field == "diameter":
        return "circle diameter"
    return {
        "offset": "opening side offset",
        "orientation": "opening side orientation",
        "extent_x": "opening size",
        "extent_y": "opening size",
        "position_x": "opening position",
        "position_y": "opening position",
    }.get(base, "opening diagonal")


def _in_tolerance(design, truth: dict, tol: Tolerances) -> bool:
    """Whether an element's true deviations are within the tolerances the report judges: extents
    (by nominal length), the outline's orientations, the openings' sizes and positions."""
    t = tol.for_type(design.element_type)
    layout = contour_layout(design)
    for cid, (fields, extents) in layout.items():
        v = truth[cid]
        for f in fields:
            if cid == "outline" and f.startswith("extent_"):
                ok = abs(v[f]) <= t.for_length(extents[f[-1]][2])
            elif cid == "outline":
                ok = not f.startswith("orientation") or abs(v[f]) <= t.orientation_deg
            else:
                ok = not f.startswith(("extent", "position", "diameter")) or abs(v[f]) <= t.opening_mm
            if not ok:
                return False
    return True


def _value_rows(base: dict, design, det, camera, truth: dict) -> list[dict]:
    """One row per deviation of every contour of an element: its error against the truth and U."""
    ids, vals, cov = deviation_covariance(design, det, camera)
    U = K_COVERAGE * np.sqrt(np.clip(np.diag(cov), 0, None)) if len(vals) else vals
    rows = []
    for cid, (fields, _) in contour_layout(design).items():
        kind = "outline" if cid == "outline" else ("circle" if cid in design.circles_by_id else "polygon")
        m = det.contours.get(cid)
        ok = cid in ids
        for k, f in enumerate(fields):
            row = {
                **base,
                "contour": cid,
                "kind": kind,
                "field": f,
                "group": _group(kind, f),
                "truth": truth[cid][f],
                "measured": ok,
            }
            if ok and np.isfinite(vals[ids[cid]][k]):
                row.update(error=float(vals[ids[cid]][k] - truth[cid][f]), U=float(U[ids[cid]][k]), reason="")
            elif ok:  # the contour is measured, this value rests on a side that is not
                row.update(measured=False, error=None, U=None, reason="rests on a side not measured")
            else:
                why = (m.reason if m is not None and m.reason else det.reason or "not measured") or ""
                row.update(error=None, U=None, reason=why[:200])
            rows.append(row)
    return rows


def run_shape_case(spec: ShapeSpec, index: int, shape: str) -> list[dict]:
    """Render one shapes case, inspect every element with the guided detector, judge the pallet;
    rows of :func:`_value_rows` and one ``field == "verdict"`` row per element."""
    pallet = _shape_pallet(shape)
    cam = default_camera(pallet, image_size=spec.image_size, height_mm=spec.camera_height_mm)
    seed = spec.seed * 100003 + index
    devs = random_deviations(pallet, np.random.default_rng([seed, 10]), spec.ranges)
    sc = generate_pallet(pallet, cam, devs, SceneOptions(kind=spec.kind, seed=seed))
    detect = get_detector("guided")
    dets = {e.panel_id: detect(sc.image, cam, e) for e in pallet.elements}
    rep = build_pallet_report(pallet, cam, dets, Tolerances())
    verdicts = {e["id"]: e["verdict"] for e in rep.report["elements"]}
    rows = []
    for e in pallet.elements:
        truth = sc.truth["elements"][e.panel_id]["deviations"]
        base = {"case": index, "shape": shape, "element": e.panel_id, "scene_kind": spec.kind}
        rows += _value_rows(base, e, dets[e.panel_id], cam, truth)
        rows.append(
            {
                **base,
                "contour": "",
                "kind": "element",
                "field": "verdict",
                "group": "verdict",
                "verdict": verdicts[e.panel_id],
                "truth_in_tolerance": _in_tolerance(e, truth, Tolerances()),
            }
        )
    return rows


def _stats(rs: list[dict]) -> dict:
    ok = [r for r in rs if r["measured"]]
    e = np.abs(np.array([r["error"] for r in ok], float))
    out: dict = {"values": len(rs), "measured": len(ok)}
    if len(ok):
        U = np.array([r["U"] for r in ok], float)
        out.update(
            mae=float(e.mean()), max=float(e.max()), rmse=float(np.sqrt(np.mean(e**2))), within_U=float(np.mean(e <= U))
        )
    return out


def summarize_shapes(rows: list[dict]) -> dict:
    """Per group (and per shape): values, measured, MAE, max, RMSE and the fraction within U; the
    targets met; the verdicts against the truth (``confusion[verdict][in|out]``) and false passes."""
    vals = [r for r in rows if r["field"] != "verdict"]
    groups = sorted({r["group"] for r in vals})
    out: dict = {
        "groups": {g: _stats([r for r in vals if r["group"] == g]) for g in groups},
        "by_shape": {
            s: {g: _stats(rs) for g in groups if (rs := [r for r in vals if r["shape"] == s and r["group"] == g])}
            for s in SHAPES
            if any(r["shape"] == s for r in vals)
        },
    }
    kinds = sorted({r.get("scene_kind", "ideal") for r in rows})
    out["kind"] = kinds[0] if len(kinds) == 1 else "mixed"
    out["targets"] = {
        g: {"mae_max": lim, "met": (out["groups"].get(g, {}).get("mae") is not None and out["groups"][g]["mae"] <= lim)}
        for g, lim in SHAPE_TARGETS.items()
    }
    # every straight side measured: one more than WRONG_EDGE_MM off its true offset stands on another edge
    errs = [abs(r["error"]) for r in vals if r["group"] in SIDE_GROUPS and r["measured"]]
    out["sides_measured"] = len(errs)
    out["sides_wrong_edge"] = sum(e > WRONG_EDGE_MM for e in errs)
    ver = [r for r in rows if r["field"] == "verdict"]
    conf = {
        v: {
            t: sum(1 for r in ver if r["verdict"] == v and r["truth_in_tolerance"] == (t == "in"))
            for t in ("in", "out")
        }
        for v in ("pass", "fail", "inconclusive")
    }
    out["elements"] = len(ver)
    out["confusion"] = conf
    out["false_pass"] = conf["pass"]["out"]
    return out


_UNITS = {"side orientation": "deg", "opening side orientation": "deg"}


def shapes_table_text(summary: dict) -> str:
    """The shapes summary as a table: one line per group, the targets, the verdicts against the truth."""
    head = f"{'group':<26}{'unit':<6}{'measured':>12}{'MAE':>10}{'max':>10}{'RMSE':>10}{'within U':>10}{'target':>10}"
    lines = [head, "-" * len(head)]
    for g, st in summary["groups"].items():
        unit = _UNITS.get(g, "mm")
        fmt = ".4f" if unit == "deg" else ".3f"
        cnt = f"{st['measured']}/{st['values']}"
        tgt = SHAPE_TARGETS.get(g)
        tail = "" if tgt is None else f"{'≤' + format(tgt, 'g'):>10}"
        if "mae" not in st:
            lines.append(f"{g:<26}{unit:<6}{cnt:>12}{'not measured':>40}{tail}")
            continue
        lines.append(
            f"{g:<26}{unit:<6}{cnt:>12}"
            + "".join(f"{st[m]:>10{fmt}}" for m in ("mae", "max", "rmse"))
            + f"{100 * st['within_U']:>9.1f}%"
            + tail
        )
    lines.append("")
    met = [f"{g} {'met' if t['met'] else 'NOT met'}" for g, t in summary["targets"].items()]
    kind = summary.get("kind", "ideal")
    lines.append(
        ("targets (MAE)" if kind == "ideal" else f"targets (MAE, set for ideal scenes; these are {kind})")
        + ": "
        + ", ".join(met)
    )
    if "sides_measured" in summary:
        lines.append(
            f"straight sides measured: {summary['sides_measured']}, on another edge (over {WRONG_EDGE_MM:g} mm off): "
            f"{summary['sides_wrong_edge']}"
        )
    c = summary["confusion"]
    lines.append(
        f"verdicts of {summary['elements']} elements against the truth (in/out of tolerance): "
        + ", ".join(f"{v} {c[v]['in']}/{c[v]['out']}" for v in ("pass", "fail", "inconclusive"))
        + f"; false passes: {summary['false_pass']}"
    )
    return "\n".join(lines)
