"""The report: deviations with their uncertainties, the tolerance decision, provenance.

:func:`build_report` is pure: from the design, the camera, a :class:`Detection` and the
tolerances it computes every reported value, its expanded uncertainty U (k = 2) and its
status, and returns an :class:`InspectionResult` whose ``to_dict()`` is the result JSON
(``docs/formats.md``).

Uncertainty: the detector's parameter covariance (edge-fit residuals) and, when the camera
file carries them, the calibration and pose covariances are propagated to first order
through the exact deviation definitions (:func:`formcheck.deviation.propagate`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .camera import Camera
from .design import SIDE_NAMES, Design
from .detect import Detection
from .deviation import DEVIATION_FIELDS, deviation_vector, opening_position_deviation, propagate
from .project import edge_height_mm, to_3d
from .tolerance import FAIL, INCONCLUSIVE, PASS, Tolerances, combine, decide

__all__ = ["InspectionResult", "build_report", "EXIT_CODES"]

#: verdict -> exit code of ``formcheck inspect``
EXIT_CODES = {PASS: 0, FAIL: 1, INCONCLUSIVE: 3}
K_COVERAGE = 2.0
CORNER_NAMES = ("TL", "TR", "BR", "BL")


def _num(x, nd=4):
    if x is None:
        return None
    x = float(x)
    return None if not math.isfinite(x) else round(x, nd)


@dataclass(frozen=True, eq=False)
class InspectionResult:
    """The outcome of one inspection.

    Attributes
    ----------
    verdict : str
        ``"pass"``, ``"fail"`` or ``"inconclusive"``.
    reasons : tuple of str
        Why the verdict is not a clean pass (failures, what could not be measured).
    report : dict
        The result JSON (see ``docs/formats.md``).
    detection : Detection
        What the detector found (for the overlay).
    design : Design
    camera : Camera
        The camera used (after re-registration, if markers were used).
    """

    verdict: str
    reasons: tuple[str, ...]
    report: dict
    detection: Detection
    design: Design
    camera: Camera

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.verdict]

    def to_dict(self) -> dict:
        """The result JSON, exactly as ``formcheck inspect --json`` writes it."""
        return self.report


def _uncertainties(design: Design, det: Detection, camera: Camera):
    """Values and covariance of all deviations of the measured contours.

    Returns ``(ids, values, cov)`` with, per measured contour id, a slice into the joint vector.
    Layout per contour: the 12 DEVIATION_FIELDS, then for openings (dx, dy) in the panel frame.
    """
    meas = {cid: m for cid, m in det.contours.items() if m.ok}
    if "outline" not in meas:
        return {}, np.zeros(0), np.zeros((0, 0))
    order = [c for c in design.contours if c.id in meas]
    sizes = [len(meas[c.id].x) for c in order]
    offs = np.cumsum([0, *sizes])
    x = np.concatenate([meas[c.id].x for c in order])
    cov = np.zeros((len(x), len(x)))
    for k, c in enumerate(order):
        cov[offs[k]:offs[k + 1], offs[k]:offs[k + 1]] = meas[c.id].cov_x

    def values_from_corners(corners_by_id):
        out = []
        for c in order:
            v = deviation_vector(corners_by_id[c.id], c.corners_mm)
            out.append(v)
            if c.is_opening:
                out.append(opening_position_deviation(corners_by_id[c.id], c.corners_mm, corners_by_id["outline"],
                                                      design.outline.corners_mm))
        return np.concatenate(out)

    def f(xx):
        return values_from_corners({c.id: meas[c.id].corners_from(xx[offs[k]:offs[k + 1]]) for k, c in enumerate(order)})

    vals, cov_y, _ = propagate(f, x, cov)
    # calibration / pose: the same image positions seen through a perturbed camera
    cam_cov = camera.param_cov()
    if cam_cov is not None:
        z = edge_height_mm(design)
        corners0 = {c.id: meas[c.id].corners_from(x[offs[k]:offs[k + 1]]) for k, c in enumerate(order)}
        px = {cid: camera.project(to_3d(cc, z)) for cid, cc in corners0.items()}
        theta0 = camera.params()

        def g(theta):
            cam = camera.with_params(theta)
            return values_from_corners({cid: cam.pixel_to_table(p, z) for cid, p in px.items()})

        _, cov_cam, _ = propagate(g, theta0, cam_cov, rel_step=1e-7, abs_step=1e-7)
        cov_y = cov_y + cov_cam
    ids, pos = {}, 0
    for c in order:
        n = 14 if c.is_opening else 12
        ids[c.id] = slice(pos, pos + n)
        pos += n
    return ids, vals, cov_y


def _entry(value, U, lo, hi, extra=None, unit="mm"):
    status = decide(value, lo, hi, U)
    d = {f"deviation_{unit}": _num(value), "tolerance": {f"lower_{unit}": lo, f"upper_{unit}": hi},
         "uncertainty": None if U is None else {f"U_{unit}": _num(U), "k": K_COVERAGE}, "status": status}
    if extra:
        d.update(extra)
    return d


#: The paper's thickness tolerance (+0/-2 mm), applied to the profile height where it is measured.
PROFILE_HEIGHT_TOL_MM = (-2.0, 0.0)


def _cross_section(det: Detection, side: str, design: Design) -> dict:
    """Which edges carried a side (``edges_used``) and, where the inner top edge and the inner foot
    were both measured, the profile height from their parallax (``profile_height``).

    The profile height's status is reported, not (yet) part of the verdict: a true profile height
    equal to the design lies on the upper limit of +0/-2 mm, so under ISO 14253-1 it can never be
    proven to pass, and the foot edge, down among magnets, grime and shadows, is not yet reliable
    enough to fail a panel on (docs/detector.md)."""
    d = (det.diagnostics.get("sides") or {}).get("outline", {}).get(side)
    if not d:
        return {}
    out = {"edges_used": d.get("edges_used")}
    h = d.get("height")
    if h is not None and math.isfinite(h["height_mm"]) and math.isfinite(h["std_mm"]):
        dev = h["height_mm"] - design.thickness_mm
        U = K_COVERAGE * h["std_mm"]
        lo, hi = PROFILE_HEIGHT_TOL_MM
        out["profile_height"] = {"measured_mm": _num(h["height_mm"]), "design_mm": _num(design.thickness_mm),
                                 "deviation_mm": _num(dev), "uncertainty": {"U_mm": _num(U), "k": K_COVERAGE},
                                 "tolerance": {"lower_mm": lo, "upper_mm": hi}, "status": decide(dev, lo, hi, U),
                                 "in_verdict": False}
    return out


def build_report(design: Design, camera: Camera, det: Detection, tol: Tolerances, provenance: dict | None = None,
                 registration: dict | None = None) -> InspectionResult:
    """Turn a detection into deviations, uncertainties, statuses and the verdict (pure)."""
    reasons: list[str] = []
    statuses: list[str] = []
    outline = det.contours.get("outline")
    rep: dict = {
        "verdict": INCONCLUSIVE, "reasons": [], "panel_id": design.panel_id, "detector": det.detector,
        "measured_edge": {"description": "inner top edge of the profiles", "z_mm": edge_height_mm(design)},
        "width": None, "height": None, "sides": {}, "diagonals": [], "corners_mm": None, "corners_seen": None,
        "openings": [], "tolerances": tol.to_dict(), "camera": registration or {"pose_source": "camera file"},
        "diagnostics": _diag(det.diagnostics),
        "provenance": provenance or {},
    }
    if det.reason:
        reasons.append(det.reason)
    if outline is None or not outline.ok:
        if outline is not None and outline.reason:
            reasons.append(f"panel not measured: {outline.reason}")
        if outline is not None:
            rep["sides"] = {s.name: _side_stats(s) for s in outline.sides}
        if not reasons:
            reasons.append("panel not found")
        rep["reasons"] = reasons
        return InspectionResult(INCONCLUSIVE, tuple(reasons), rep, det, design, camera)

    ids, vals, cov = _uncertainties(design, det, camera)
    U = K_COVERAGE * np.sqrt(np.clip(np.diag(cov), 0, None))
    sl = ids["outline"]
    v, u = vals[sl], U[sl]
    F = {name: i for i, name in enumerate(DEVIATION_FIELDS)}
    W, H = design.outline.width_mm, design.outline.height_mm
    tw, th = tol.for_length(W), tol.for_length(H)
    corners = outline.corners_mm
    rep["width"] = _entry(v[F["width"]], u[F["width"]], -tw, tw,
                          {"design_mm": _num(W), "measured_mm": _num(W + v[F["width"]])})
    rep["height"] = _entry(v[F["height"]], u[F["height"]], -th, th,
                           {"design_mm": _num(H), "measured_mm": _num(H + v[F["height"]])})
    statuses += [rep["width"]["status"], rep["height"]["status"]]
    for key, t in (("width", tw), ("height", th)):
        if rep[key]["status"] == FAIL:
            reasons.append(f"{key} deviation {v[F[key]]:+.1f} mm is outside ±{t:g} mm")
        elif rep[key]["status"] == INCONCLUSIVE:
            reasons.append(f"{key} deviation {v[F[key]]:+.2f} ± {u[F[key]]:.2f} mm is within its uncertainty of "
                           f"the ±{t:g} mm limit")
    sides_by_name = {s.name: s for s in outline.sides}
    for i, name in enumerate(SIDE_NAMES):
        o, uo = v[F[f"orientation_{name}"]], u[F[f"orientation_{name}"]]
        off, uoff = v[F[f"offset_{name}"]], u[F[f"offset_{name}"]]
        st_o = decide(o, -tol.orientation_deg, tol.orientation_deg, uo)
        st = [st_o]
        if tol.position_mm is not None:
            st.append(decide(off, -tol.position_mm, tol.position_mm, uoff))
        s_stats = sides_by_name.get(name)
        if tol.straightness_mm is not None and s_stats is not None and math.isfinite(s_stats.straightness_mm):
            st.append(decide(s_stats.straightness_mm, -tol.straightness_mm, tol.straightness_mm, None))
        status = combine(st)
        entry = {
            "orientation_deviation_deg": _num(o, 5), "offset_mm": _num(off),
            "tolerance": {"orientation_deg": tol.orientation_deg, "offset_mm": tol.position_mm,
                          "straightness_mm": tol.straightness_mm},
            "uncertainty": {"orientation_deg": _num(uo, 5), "offset_mm": _num(uoff), "k": K_COVERAGE},
            "status": status,
        }
        if s_stats is not None:
            entry.update(_side_stats(s_stats))
        entry.update(_cross_section(det, name, design))
        rep["sides"][name] = entry
        statuses.append(status)
        if st_o == FAIL:
            reasons.append(f"side {name} is rotated {o:+.2f}° (tolerance ±{tol.orientation_deg:g}°)")
        elif st_o == INCONCLUSIVE:
            reasons.append(f"side {name} orientation {o:+.3f} ± {uo:.3f}° is within its uncertainty of the "
                           f"±{tol.orientation_deg:g}° limit")
        elif status == FAIL:
            bow = s_stats.straightness_mm if s_stats is not None else float("nan")
            reasons.append(f"side {name} is out of tolerance: offset {off:+.1f} mm, straightness {bow:.1f} mm")
        elif status == INCONCLUSIVE:
            reasons.append(f"side {name}: offset {off:+.2f} ± {uoff:.2f} mm is within its uncertainty of a limit")
    D = [np.linalg.norm(design.outline.corners_mm[2] - design.outline.corners_mm[0]),
         np.linalg.norm(design.outline.corners_mm[3] - design.outline.corners_mm[1])]
    for k, (nm, key) in enumerate((("TL-BR", "diagonal_1"), ("TR-BL", "diagonal_2"))):
        val, uu = v[F[key]], u[F[key]]
        lim = tol.diagonal_mm
        e = {"name": nm, "design_mm": _num(D[k]), "measured_mm": _num(D[k] + val), "deviation_mm": _num(val),
             "uncertainty": {"U_mm": _num(uu), "k": K_COVERAGE},
             "tolerance": None if lim is None else {"lower_mm": -lim, "upper_mm": lim},
             "status": None if lim is None else decide(val, -lim, lim, uu)}
        if e["status"]:
            statuses.append(e["status"])
        rep["diagonals"].append(e)
    rep["corners_mm"] = {CORNER_NAMES[i]: [_num(corners[i, 0]), _num(corners[i, 1])] for i in range(4)}
    rep["corners_seen"] = {CORNER_NAMES[i]: bool(outline.corners_seen[i]) for i in range(4)}
    for w in outline.warnings:
        reasons.append(w)
        statuses.append(INCONCLUSIVE)
    # openings
    for op in design.openings:
        m = det.contours.get(op.id)
        if m is None or not m.ok:
            why = m.reason if m is not None else "not measured"
            reasons.append(f"opening {op.id} not measured: {why}")
            statuses.append(INCONCLUSIVE)
            rep["openings"].append({"id": op.id, "status": INCONCLUSIVE, "reason": why})
            continue
        so = ids[op.id]
        vo, uo = vals[so], U[so]
        t = tol.opening_mm
        e = {"id": op.id,
             "width": _entry(vo[F["width"]], uo[F["width"]], -t, t, {"design_mm": _num(op.width_mm)}),
             "height": _entry(vo[F["height"]], uo[F["height"]], -t, t, {"design_mm": _num(op.height_mm)}),
             "position_x": _entry(vo[12], uo[12], -t, t),
             "position_y": _entry(vo[13], uo[13], -t, t),
             "corners_mm": {CORNER_NAMES[i]: [_num(m.corners_mm[i, 0]), _num(m.corners_mm[i, 1])] for i in range(4)},
             "sides": {s.name: _side_stats(s) for s in m.sides}}
        e["status"] = combine([e[k]["status"] for k in ("width", "height", "position_x", "position_y")])
        for k in ("width", "height", "position_x", "position_y"):
            if e[k]["status"] == FAIL:
                reasons.append(f"opening {op.id} {k.replace('_', ' ')} deviation {e[k]['deviation_mm']:+.1f} mm "
                               f"is outside ±{t:g} mm")
            elif e[k]["status"] == INCONCLUSIVE:
                reasons.append(f"opening {op.id} {k.replace('_', ' ')} deviation {e[k]['deviation_mm']:+.2f} mm is "
                               f"within its uncertainty of the ±{t:g} mm limit")
        for w in m.warnings:
            reasons.append(w)
            statuses.append(INCONCLUSIVE)
        statuses.append(e["status"])
        rep["openings"].append(e)
    verdict = combine(statuses)
    rep["verdict"] = verdict
    rep["reasons"] = reasons
    return InspectionResult(verdict, tuple(reasons), rep, det, design, camera)


def _side_stats(s) -> dict:
    return {"n_points": int(s.n_points), "fraction_seen": _num(s.fraction_seen, 3), "rms_mm": _num(s.rms_mm),
            "straightness_mm": _num(s.straightness_mm), "reason": s.reason}


def _diag(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, np.ndarray) or k == "timings_s":
            continue
        if isinstance(v, float):
            out[k] = _num(v)
        elif isinstance(v, dict):
            out[k] = {kk: (_num(vv) if isinstance(vv, float) else vv) for kk, vv in v.items()}
        else:
            out[k] = v
    return out
