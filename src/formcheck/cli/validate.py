"""``formcheck validate``: the paper's protocol (or issue 10's shapes), in parallel, with a progress bar."""

from __future__ import annotations

import csv
import dataclasses
import io as _io
import os
import sys
import time
from pathlib import Path

import click

from .. import files as fio
from ..devtools.gross_protocol import GrossSpec, gross_cases, gross_table_text, summarize_gross
from ..devtools.protocol import ValidationSpec, run_cases, subset, summarize, table_text
from ..devtools.shapes_protocol import ShapeSpec, shape_cases, shapes_table_text, summarize_shapes
from . import run_guarded
from .common import force_option, parse_image_size


def _plan(scene: str, detector: str | None, subset_n, image_size, seed):
    """The run's spec, cases, summary function, table function and its spec as JSON."""
    size = parse_image_size(image_size)
    if scene in ("shapes", "shapes-realistic"):
        if detector not in (None, "guided"):
            raise click.BadParameter(
                f"--scene {scene} is inspected with the guided detector only "
                "(the harris baseline measures four-sided panels)",
                param_hint="'--detector'",
            )
        shapes = ShapeSpec(kind="realistic" if scene == "shapes-realistic" else "ideal", image_size=size, seed=seed)
        js = {**dataclasses.asdict(shapes), "scene": scene, "image_size": list(size), "detectors": ["guided"]}
        return shapes, shape_cases(subset_n, seed), summarize_shapes, shapes_table_text, js
    if scene == "gross":
        if detector not in (None, "guided"):
            raise click.BadParameter(
                "--scene gross is inspected with the guided detector only", param_hint="'--detector'"
            )
        gross = GrossSpec(image_size=size, seed=seed)
        js = {**dataclasses.asdict(gross), "scene": scene, "image_size": list(size), "detectors": ["guided"]}
        return gross, gross_cases(subset_n, seed), summarize_gross, gross_table_text, js
    dets = ("guided", "harris") if detector in (None, "both") else (detector,)
    spec = ValidationSpec(scene=scene, image_size=size, detectors=dets, seed=seed)
    return spec, subset(subset_n, seed), summarize, table_text, {**spec.__dict__, "image_size": list(spec.image_size)}


@click.command("validate")
@click.option(
    "--out",
    "outdir",
    default="validate-output",
    show_default=True,
    type=click.Path(file_okay=False),
    help="Folder for results.csv and results.json.",
)
@click.option(
    "--detector",
    type=click.Choice(["guided", "harris", "both"]),
    default=None,
    help="Detector(s) to run [default: both; guided for --scene shapes, shapes-realistic and gross].",
)
@click.option(
    "--scene",
    type=click.Choice(["ideal", "realistic", "shapes", "shapes-realistic", "gross"]),
    default="ideal",
    show_default=True,
    help="ideal/realistic: the paper's 2401 rectangles; shapes: polygons, polygonal and round openings, "
    "pallets of several elements (40 ideal scenes, random deviations); shapes-realistic: the same 40 "
    "cases rendered realistic (sRGB JPEG, finishes, fixed edge, magnets, dirt, shadows); gross: 144 "
    "realistic rectangles with one side set 8, 30 or 60 mm off either way, every one out of tolerance "
    "(its false passes).",
)
@click.option(
    "--subset",
    "subset_n",
    type=click.IntRange(min=1),
    default=None,
    help="Run N cases drawn (seeded) from the protocol's.",
)
@click.option("--image-size", default="2592x1944", show_default=True, help="WIDTHxHEIGHT of the scenes, pixels.")
@click.option("--jobs", type=click.IntRange(1, 256), default=None, help="Worker processes (default: all cores).")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True)
@force_option
def validate(outdir, detector, scene, subset_n, image_size, jobs, seed, force):
    """Run the paper's quantitative protocol and print Table 1 beside the paper's.

    7 values each of left/right side orientation (-1.5..1.5 deg), width and height
    deviation (-15..15 mm): 2401 generated scenes, each inspected and compared with truth.
    Errors: width/height in mm, orientations in degrees. With --scene shapes (or
    shapes-realistic): every side, extent, opening and circle of issue 10's shapes against the
    truth, the fraction of errors within their U, the straight sides on another edge, and the
    verdicts against the truth (false passes). With --scene gross: the verdicts of panels with one
    side set grossly off (each a fail or inconclusive, never a pass) and that side's errors.
    """

    def run():
        spec, cases, summarize_fn, table_fn, spec_json = _plan(scene, detector, subset_n, image_size, seed)
        out = Path(outdir)
        csv_path, json_path = out / "results.csv", out / "results.json"
        for p in (csv_path, json_path):
            fio.check_output(p, force)
        n_jobs = jobs or os.cpu_count() or 1
        t0 = time.perf_counter()
        with click.progressbar(length=len(cases), label=f"{len(cases)} scenes ({scene})", file=sys.stderr) as bar:
            rows = run_cases(spec, cases, n_jobs, bar.update)
        elapsed = time.perf_counter() - t0
        summary = summarize_fn(rows)
        buf = _io.StringIO()
        w = csv.DictWriter(buf, fieldnames=sorted({k for r in rows for k in r}))
        w.writeheader()
        w.writerows(rows)
        summary_json = fio.json_bytes(
            {"spec": spec_json, "cases": len(cases), "elapsed_s": elapsed, "jobs": n_jobs, "summary": summary}
        )
        fio.write_files([(csv_path, buf.getvalue().encode("utf-8")), (json_path, summary_json)], force)  # first:
        # the results are kept even when stdout is closed before the table is printed
        click.echo(table_fn(summary))
        click.echo(f"\n{len(cases)} scenes, {elapsed:.0f} s on {n_jobs} process(es)")
        click.echo(f"results {csv_path} {json_path}")
        return 0

    sys.exit(run_guarded(run))
