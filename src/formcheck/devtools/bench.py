"""``make bench``: speed and accuracy figures, written to ``docs/benchmarks.md``.

Run as ``python -m formcheck.devtools.bench --out docs/benchmarks.md``. Everything it reports it
measures in this run on this machine; the full 2401-scene tables come from
``formcheck validate`` result files when they are given (``--validation NAME=results.json``).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Literal

import click
import cv2

from .. import files as fio
from ..design import Pallet, pallet_from_dict, rectangle_design
from ..detect import get_detector
from ..detect.guided import plan as guided_plan
from ..measure import Tolerances
from ..overlay import draw_overlay
from ..pipeline import inspect
from ..report import build_report
from ..synth import Deviations, SceneOptions, default_camera, generate
from ..synth.generate import generate_pallet
from .benchpage import _kept_sections, render_md
from .gross_protocol import GrossSpec, gross_cases, summarize_gross
from .photoreal import photoreal
from .protocol import ValidationSpec, run_cases, subset, summarize
from .shapes_protocol import ShapeSpec, shape_cases, summarize_shapes

#: Cases of each shapes table (of the protocol's 40; ideal and realistic).
SHAPE_CASES = 20


def _in_turns(fns: dict, n: int, rounds: dict | None = None) -> dict:
    """``(median, min)`` of each function, timed in turns, round after round: all see the same state
    of a shared machine (its load and the cost of fresh memory drift by tens of percent over a run),
    so their ratios and sums hold where times taken one block after the other do not. Each round
    starts one function later, so that none always follows the same other. ``rounds``, when given,
    receives each function's times (s), round by round."""
    ts: dict = {k: [] for k in fns}
    keys = list(fns)
    for r in range(n):
        for k in keys[r % len(keys) :] + keys[: r % len(keys)]:
            t = time.perf_counter()
            fns[k]()
            ts[k].append(time.perf_counter() - t)
    if rounds is not None:
        rounds.update(ts)
    return {k: (statistics.median(v), min(v)) for k, v in ts.items()}


def _round_ratios(rounds: dict, num: str = "inspect", den: str = "imread") -> tuple[float, float, float]:
    """The ratio ``num / den`` of each round's two times (taken one after the other, in one state of
    the machine): its 10th, 50th and 90th percentiles."""
    r = sorted(a / b for a, b in zip(rounds[num], rounds[den]))
    q = statistics.quantiles(r, n=10, method="inclusive") if len(r) > 1 else [r[0]] * 9
    return q[0], statistics.median(r), q[-1]


def _median_time(fn, n):
    """``(median, min)`` of ``n`` runs of ``fn`` (:func:`_in_turns` of one)."""
    return _in_turns({"": fn}, n)[""]


def speed(kind: str, repeats: int) -> dict:

    cv2.setNumThreads(1)

    d = rectangle_design(3000, 1500, 200, panel_id="bench")
    cam = default_camera(d, image_size=(4000, 3000), dist=(-0.05, 0.02, 0, 0, 0))
    sc = generate(
        d,
        cam,
        Deviations(offsets_mm=(1, 2, -1, 0), rotations_deg=(0.2, 0.4, 0, 0.1), placement_mm=(20, -15)),
        options=SceneOptions(kind=kind, noise=3.0 if kind == "ideal" else 0.0, seed=1),
    )
    tmp = Path(tempfile.mkdtemp(prefix="formcheck-bench-"))
    img_path = tmp / "pallet.jpg"
    ok, buf = cv2.imencode(".jpg", sc.image, [cv2.IMWRITE_JPEG_QUALITY, 90])
    img_path.write_bytes(buf.tobytes())
    fio.write_camera(tmp / "camera.yaml", cam)
    fio.write_json(tmp / "design.json", d.to_dict())
    out: dict[str, Any] = {
        "image": f"{cam.image_size[0]}x{cam.image_size[1]} JPEG q90 ({kind} scene), "
        f"{img_path.stat().st_size / 1e6:.1f} MB"
    }
    # warm up
    cv2.imread(str(img_path))
    inspect(img_path, tmp / "design.json", tmp / "camera.yaml", command="bench")
    gray = fio.read_image(img_path)
    det_fn = get_detector("guided")
    det = det_fn(gray, cam, d)
    sub = det.diagnostics.get("timings_s", {})
    stages = {
        "read + decode (grey) + hash": lambda: fio.read_image_hashed(img_path),
        "read design + camera": lambda: (fio.read_design(tmp / "design.json"), fio.read_camera(tmp / "camera.yaml")),
        "detect (guided), its plan included": lambda: det_fn(gray, cam, d),
        "of which the plan (no pixel; made while the image decodes)": lambda: guided_plan(cam, d),
        "deviations + uncertainty + verdict": lambda: build_report(d, cam, det, Tolerances()),
    }
    rounds: dict = {}
    got = _in_turns(
        {
            "imread": lambda: cv2.imread(str(img_path)),
            "inspect": lambda: inspect(img_path, tmp / "design.json", tmp / "camera.yaml", command="bench"),
            **stages,
        },
        repeats,
        rounds,
    )
    out["imread_s"], out["inspect_s"] = got["imread"], got["inspect"]
    out["ratio_rounds"] = _round_ratios(rounds)
    st = {k: got[k] for k in stages}
    out["inspect_harris_s"] = _median_time(
        lambda: inspect(img_path, tmp / "design.json", tmp / "camera.yaml", detector="harris", command="bench"),
        max(3, repeats // 3),
    )
    res = build_report(d, cam, det, Tolerances())
    colour = cv2.imread(str(img_path))
    if colour is None:
        raise RuntimeError(f"cannot read back the benchmark image {img_path}")
    st["overlay (not counted)"] = _median_time(lambda: draw_overlay(colour, res), max(3, repeats // 3))
    out["stages_s"] = st
    out["guided_substages_s"] = sub
    out["cv2_threads"] = cv2.getNumThreads()
    return out


def _bench_pallet() -> Pallet:
    """Four 2 m x 2 m elements, each with two rectangular and one round opening (12 openings)."""
    els: list[dict] = []
    for k in range(4):
        x0 = 200.0 + 2400.0 * k
        ops: list[dict] = [
            {
                "id": f"D{k}{j}",
                "outline": [
                    [x0 + 200 + 700 * j, 500],
                    [x0 + 600 + 700 * j, 500],
                    [x0 + 600 + 700 * j, 1100],
                    [x0 + 200 + 700 * j, 1100],
                ],
            }
            for j in range(2)
        ]
        ops.append({"id": f"R{k}", "circle": {"center": [x0 + 1000, 1700], "diameter": 200}})
        els.append(
            {
                "id": f"E{k}",
                "thickness": 200,
                "outline": [[x0, 200], [x0 + 2000, 200], [x0 + 2000, 2200], [x0, 2200]],
                "openings": ops,
            }
        )
    return pallet_from_dict({"pallet_id": "bench", "elements": els})


def pallet_speed(repeats: int) -> dict:
    """The 12 MP time of a pallet of 4 elements with 12 openings (issue 10), beside ``cv2.imread``."""
    pallet = _bench_pallet()
    cam = default_camera(pallet, image_size=(4000, 3000), height_mm=7000)
    sc = generate_pallet(pallet, cam, options=SceneOptions(kind="ideal", seed=2))
    tmp = Path(tempfile.mkdtemp(prefix="formcheck-bench-pallet-"))
    img_path = tmp / "pallet.jpg"
    ok, buf = cv2.imencode(".jpg", sc.image, [cv2.IMWRITE_JPEG_QUALITY, 90])
    img_path.write_bytes(buf.tobytes())
    fio.write_camera(tmp / "camera.yaml", cam)
    fio.write_json(tmp / "pallet.json", pallet.to_dict())
    res = inspect(img_path, tmp / "pallet.json", tmp / "camera.yaml", command="bench")
    rounds: dict = {}
    got = _in_turns(
        {
            "imread": lambda: cv2.imread(str(img_path)),
            "inspect": lambda: inspect(img_path, tmp / "pallet.json", tmp / "camera.yaml", command="bench"),
        },
        max(3, repeats // 2),
        rounds,
    )
    return {
        "image": f"4000x3000 JPEG q90, {len(pallet.elements)} elements with "
        f"{sum(len(e.openings) for e in pallet.elements)} openings (ideal scene)",
        "imread_s": got["imread"],
        "inspect_s": got["inspect"],
        "ratio_rounds": _round_ratios(rounds),
        "verdicts": ", ".join(f"{e['id']} {e['verdict']}" for e in res.report["elements"]),
    }


def startup(repeats: int) -> dict:
    exe = Path(sys.executable).with_name("formcheck")
    cmd = (
        [str(exe), "inspect", "--help"]
        if exe.exists()
        else [sys.executable, "-m", "formcheck.cli", "inspect", "--help"]
    )
    t = _median_time(lambda: subprocess.run(cmd, capture_output=True, check=True), repeats)
    code = (
        "import formcheck.cli.inspect, formcheck.pipeline, formcheck.detect.guided, formcheck.report, "
        "formcheck.overlay, formcheck.files"
    )
    t_imp = _median_time(lambda: subprocess.run([sys.executable, "-c", code], check=True), repeats)
    return {
        "inspect_help_s": t,
        "command": " ".join(Path(c).name if i == 0 else c for i, c in enumerate(cmd)),
        "inspect_imports_s": t_imp,
    }


def _protocol_run(spec, cases: list, summarize_fn) -> dict:
    """A protocol's ``cases`` run on all cores: their summary, how many, and how long (s)."""
    t = time.perf_counter()
    rows = run_cases(spec, cases)
    return {"summary": summarize_fn(rows), "cases": len(cases), "elapsed_s": time.perf_counter() - t}


def accuracy(scene: str, n: int, image_size=(2592, 1944)) -> dict:
    """The protocol's summary on ``n`` cases (seed 0) of ``scene``, on all cores."""
    return _protocol_run(ValidationSpec(scene=scene, image_size=image_size), subset(n, 0), summarize)


def shapes_accuracy(kind: Literal["ideal", "realistic"], n: int) -> dict:
    """Issue 10's shapes protocol (``validate --scene shapes``, of ``kind`` scenes) on ``n`` cases, on all cores."""
    return _protocol_run(ShapeSpec(kind=kind), shape_cases(n, 0), summarize_shapes)


def gross_errors() -> dict:
    """The gross-error protocol (``validate --scene gross``), all its cases, on all cores."""
    return _protocol_run(GrossSpec(), gross_cases(None, 0), summarize_gross)


#: The photoreal scene sets beside the repository (``../shared/scenes``), when present.
DEFAULT_SCENES = Path(__file__).resolve().parents[4] / "shared" / "scenes"


@click.command(help=__doc__)
@click.option(
    "--out",
    default="docs/benchmarks.md",
    show_default=True,
    type=click.Path(dir_okay=False),
    help="Markdown file to write.",
)
@click.option("--repeats", default=25, show_default=True, type=click.IntRange(1, 1000), help="Timed runs per figure.")
@click.option(
    "--accuracy-cases",
    default=120,
    show_default=True,
    type=click.IntRange(1, 2401),
    help="Scenes per accuracy table when no validation result is given.",
)
@click.option(
    "--validation", multiple=True, metavar="NAME=results.json", help="Include a full `formcheck validate` result."
)
@click.option("--skip-accuracy", is_flag=True, help="Leave out the accuracy tables.")
@click.option(
    "--scenes",
    default=str(DEFAULT_SCENES),
    show_default=True,
    type=click.Path(file_okay=False),
    help="Folder of photoreal scene sets (dev_factory, dev_ideal) to score, when present.",
)
def main(out, repeats, accuracy_cases, validation, skip_accuracy, scenes):
    bad = [v for v in validation if "=" not in v]
    if bad:
        raise click.BadParameter(f"expected NAME=results.json, got {bad[0]!r}", param_hint="--validation")
    sp = speed("realistic", repeats)
    click.echo(f"speed: imread {sp['imread_s'][0] * 1000:.1f} ms, inspect {sp['inspect_s'][0] * 1000:.1f} ms", err=True)
    pa = pallet_speed(repeats)
    su = startup(5)
    acc = {}
    vals = dict(v.split("=", 1) for v in validation)
    if not skip_accuracy and not vals:  # the validation runs, when given, are the accuracy figures
        for scene in ("ideal", "realistic"):
            acc[scene] = accuracy(scene, accuracy_cases)
            click.echo(f"accuracy {scene}: done", err=True)
    shapes = {}
    if not skip_accuracy:
        for kind in ("ideal", "realistic"):
            shapes[kind] = shapes_accuracy(kind, SHAPE_CASES)
            click.echo(f"shapes {kind}: done", err=True)
    gross = None
    if not skip_accuracy:
        gross = gross_errors()
        click.echo("gross errors: done", err=True)
    photo = {name: photoreal(Path(scenes) / name) for name in ("dev_factory", "dev_ideal")}
    old = Path(out).read_text() if Path(out).exists() else ""
    text = render_md(sp, su, acc, vals, photo, pa, keep=_kept_sections(old), shapes=shapes, gross=gross)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(text)
    click.echo(text)


if __name__ == "__main__":
    main()
