"""Gross shuttering errors (``formcheck validate --scene gross``, :class:`GrossSpec`): a false pass
is the worst bug formcheck can have, and the paper's protocol (deviations within ±15 mm, most
panels failing) and issue 10's (within a few millimetres) rarely meet the errors a plant makes:
a profile set a few centimetres or a whole profile width off.

Each case is a realistic rectangle of ``validate --scene realistic`` (its own profile height,
tilted camera, lens distortion and placement, :func:`formcheck.devtools.protocol._realistic_setup`)
with one side set :data:`GROSS_OFFSETS_MM` off, outward or inward. Every such panel is out of
tolerance (8 mm is over the ±5 mm of both extents), so its verdict must be fail or inconclusive:
a pass is a false pass. One row per case: the verdict, and the displaced side's error against the
truth and its U where it was measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design import SIDE_NAMES
from ..detect import get_detector
from ..measure import Tolerances
from ..report import build_report
from ..synth import Deviations, SceneOptions, generate

__all__ = [
    "GROSS_OFFSETS_MM",
    "N_GROSS_SCENES",
    "GrossSpec",
    "gross_cases",
    "run_gross_case",
    "summarize_gross",
    "gross_table_text",
]

#: How far one side is set off (mm; negative: inward). 8 mm: just beyond the tolerance; 30 mm: a
#: profile set against the wrong mark; 60 mm: a whole profile width.
GROSS_OFFSETS_MM = (-60.0, -30.0, -8.0, 8.0, 30.0, 60.0)
#: Scenes of the full protocol; each is run with every side and offset.
N_GROSS_SCENES = 6


@dataclass(frozen=True)
class GrossSpec:
    """Settings shared by every case of a gross-error run (the guided detector)."""

    image_size: tuple[int, int] = (2592, 1944)
    seed: int = 0


def gross_cases(n: int | None, seed: int) -> list[tuple[int, tuple[int, int, float]]]:
    """``(index, (scene, side, offset_mm))`` of the protocol: all ``N_GROSS_SCENES`` × 4 sides × the
    offsets, or ``n`` of them drawn without replacement (seeded), in order."""
    cases = [(s, k, off) for s in range(N_GROSS_SCENES) for k in range(len(SIDE_NAMES)) for off in GROSS_OFFSETS_MM]
    out = list(enumerate(cases))
    if n is None:
        return out
    idx = np.random.default_rng([seed, 11]).choice(len(out), size=min(n, len(out)), replace=False)
    return [out[i] for i in sorted(idx)]


def run_gross_case(spec: GrossSpec, index: int, case: tuple[int, int, float]) -> list[dict]:
    """Render one case and inspect it with the guided detector: one row."""
    from .protocol import ValidationSpec, _realistic_setup

    scene, k, off = case
    seed = spec.seed * 100003 + 1000 + scene  # the scene's texture and layout, whatever side is set off
    d, cam, placement = _realistic_setup(ValidationSpec(scene="realistic", image_size=spec.image_size), seed)
    offsets = [0.0] * 4
    offsets[k] = off
    sc = generate(
        d,
        cam,
        Deviations(offsets_mm=tuple(offsets), placement_mm=placement),
        options=SceneOptions(kind="realistic", seed=seed),
    )
    det = get_detector("guided")(sc.image, cam, d)
    rep = build_report(d, cam, det, Tolerances()).to_dict()
    side = (rep.get("sides") or {}).get(SIDE_NAMES[k]) or {}
    measured = side.get("offset_mm")
    U = (side.get("uncertainty") or {}).get("offset_mm")
    truth = sc.truth["sides"][SIDE_NAMES[k]]["offset_mm"]
    return [
        {
            "case": index,
            "scene": scene,
            "side": SIDE_NAMES[k],
            "offset_mm": off,
            "verdict": rep["verdict"],
            "side_measured": measured is not None,
            "side_error_mm": None if measured is None else float(measured - truth),
            "side_U_mm": U,
        }
    ]


def summarize_gross(rows: list[dict]) -> dict:
    """Verdicts by offset, the false passes (with their cases), and the displaced sides: how many
    were measured, how many within their U, how many on another edge (over 5 mm off)."""
    from .protocol import WRONG_EDGE_MM

    by: dict = {}
    for r in rows:
        v = by.setdefault(f"{r['offset_mm']:+g}", {"pass": 0, "fail": 0, "inconclusive": 0})
        v[r["verdict"]] = v.get(r["verdict"], 0) + 1
    meas = [r for r in rows if r["side_measured"]]
    e = np.array([abs(r["side_error_mm"]) for r in meas], float)
    U = np.array([r["side_U_mm"] for r in meas], float)
    return {
        "cases": len(rows),
        "verdicts_by_offset": by,
        "false_passes": [(r["case"], r["scene"], r["side"], r["offset_mm"]) for r in rows if r["verdict"] == "pass"],
        "sides_measured": len(meas),
        "sides_within_U": int(np.sum(e <= U)) if len(meas) else 0,
        "sides_on_another_edge": int(np.sum(e > WRONG_EDGE_MM)) if len(meas) else 0,
    }


def gross_table_text(summary: dict) -> str:
    """The summary as the table ``validate`` prints."""
    lines = ["offset mm      fail  inconclusive   pass", "-" * 40]
    for off, v in sorted(summary["verdicts_by_offset"].items(), key=lambda kv: float(kv[0])):
        lines.append(f"{off:>9s} {v['fail']:9d} {v['inconclusive']:13d} {v['pass']:6d}")
    fp = summary["false_passes"]
    lines += [
        "",
        f"false passes: {len(fp)} of {summary['cases']}" + ("" if not fp else f" (case, scene, side, offset: {fp})"),
        f"displaced sides measured: {summary['sides_measured']}, within their U: {summary['sides_within_U']}, "
        f"on another edge (over 5 mm off): {summary['sides_on_another_edge']}",
    ]
    return "\n".join(lines)
