"""The page ``make bench`` writes (``docs/benchmarks.md``): its sections from the figures of
:mod:`formcheck.devtools.bench`, and the sections other commands write (the station's), kept."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import cv2
import numpy as np

from .. import __version__
from .gross_protocol import gross_table_text
from .protocol import table_text
from .shapes_protocol import N_SHAPE_CASES, shapes_table_text

__all__ = ["render_md"]


def _fmt_s(t):
    return f"{1000 * t[0]:.1f} ms (min {1000 * t[1]:.1f})"


def render_md(
    sp: dict,
    su: dict,
    acc: dict,
    validations: dict,
    photo: dict | None = None,
    pallet: dict | None = None,
    keep: str = "",
    shapes: dict | None = None,
    gross: dict | None = None,
) -> str:
    """The benchmarks page: speed (one panel, and a pallet of elements), start-up, accuracy on
    generated scenes (rectangles, and issue 10's shapes) and photoreal scenes, validation runs;
    ``keep``: sections written by other commands (the station's), kept as they are."""
    L = _speed_md(sp) + _pallet_md(pallet) + _startup_md(su) + _accuracy_md(acc) + _shapes_md(shapes)
    L += _gross_md(gross)
    L += _photoreal_md(photo)
    for name, path in validations.items():
        data = json.loads(Path(path).read_text())
        L += _table_block(
            f"### Validation run, {name}: {data['cases']} cases, {data['elapsed_s'] / 60:.1f} min on {data['jobs']} processes",
            table_text(data["summary"]),
            f"From `make validate` (`formcheck validate --scene {data['spec']['scene']}`, {path}).",
        )
    return "\n".join(L) + "\n" + (("\n" + keep.strip() + "\n") if keep.strip() else "")


def _table_block(title: str, table: str, intro: str | None = None) -> list:
    """A titled plain-text table (a fenced block), with an optional line before it."""
    return [title, "", *([intro, ""] if intro else []), "```", table, "```", ""]


def _tables_md(heading: str, intro: str, runs: dict, table) -> list:
    """A section: its heading and intro, then one titled table per run (title -> run, whose
    ``summary`` ``table`` renders)."""
    L = [heading, "", intro, ""]
    for title, a in runs.items():
        L += _table_block(title, table(a["summary"]))
    return L


def _speed_md(sp: dict) -> list:
    L = [
        "# Benchmarks",
        "",
        f"Written by `make bench` (`python -m formcheck.devtools.bench`), formcheck {__version__}, on "
        f"{platform.machine()} with {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"OpenCV {cv2.__version__}, NumPy {np.__version__}, on {time.strftime('%Y-%m-%d')}. "
        "Times are medians of repeated runs in one warm process; OpenCV limited to one thread. Each ratio "
        "to `cv2.imread` comes from runs taken in turns with it (the machine's state drifts over a run).",
        "",
        "## Speed: one 12 MP image",
        "",
        f"Image: {sp['image']}.",
        "",
        "| what | time |",
        "|---|---|",
        f"| `cv2.imread` (colour, the reference) | {_fmt_s(sp['imread_s'])} |",
        f"| `formcheck.inspect`, guided, decode included, overlay excluded | {_fmt_s(sp['inspect_s'])} |",
        f"| `formcheck.inspect`, harris baseline | {_fmt_s(sp['inspect_harris_s'])} |",
        "",
        f"Ratio inspect / imread: **{sp['inspect_s'][0] / sp['imread_s'][0]:.2f}** (requirement: at most 1.5)."
        + _rounds_note(sp, 2),
        "",
        "Stages of the guided inspection, timed in turns with the two above. Inside `inspect` they overlap: "
        "the image decodes row by row in another thread while the detector's plan is made and the outline's "
        "coarse search starts on the rows decoded so far (`docs/architecture.md`):",
        "",
        "| stage | time |",
        "|---|---|",
    ]
    for k, v in sp["stages_s"].items():
        L.append(f"| {k} | {_fmt_s(v)} |")
    if sp.get("guided_substages_s"):
        L += ["", "Inside the guided detector (one run):", "", "| sub-stage | time |", "|---|---|"]
        for k, v in sp["guided_substages_s"].items():
            L.append(f"| {k} | {1000 * v:.1f} ms |")
    return L + [""]


def _rounds_note(sp: dict, digits: int) -> str:
    """The spread of the ratio over the rounds (each round's two times taken one after the other),
    where the benchmark recorded it: the reference's own time drifts with the machine's state."""
    r = sp.get("ratio_rounds")
    if not r:
        return ""
    lo, med, hi = (f"{x:.{digits}f}" for x in r)
    return f" Round by round: median {med}, 10-90 % {lo}-{hi}."


def _pallet_md(pa: dict | None) -> list:
    if not pa:
        return []
    return [
        "## Speed: a pallet of elements in one 12 MP image",
        "",
        f"Image: {pa['image']}.",
        "",
        "| what | time |",
        "|---|---|",
        f"| `cv2.imread` (colour, the reference) | {_fmt_s(pa['imread_s'])} |",
        f"| `formcheck.inspect`, guided, every element | {_fmt_s(pa['inspect_s'])} |",
        "",
        f"Ratio inspect / imread: **{pa['inspect_s'][0] / pa['imread_s'][0]:.1f}** (requirement: at most 3)."
        + _rounds_note(pa, 1)
        + f" Verdicts: {pa['verdicts']}.",
        "",
    ]


def _startup_md(su: dict) -> list:
    return [
        "## Start-up",
        "",
        "Requirement: under 1 s.",
        "",
        f"- `{su['command']}`: {_fmt_s(su['inspect_help_s'])};",
        f"- a fresh Python importing everything `inspect` runs (OpenCV, NumPy, pydantic, the pipeline): "
        f"{_fmt_s(su['inspect_imports_s'])}.",
        "",
    ]


def _accuracy_md(acc: dict) -> list:
    L = _tables_md(
        "## Accuracy on generated scenes",
        "Errors of the measured deviations against the generator's truth, on the paper's protocol "
        "(7 values each of left/right side orientation -1.5..1.5°, width and height deviation -15..15 mm), "
        "5 MP camera 4.5 m above the table (about 1.5 mm per pixel), each detector beside the paper's Table 1. "
        "`(measured/cases)`: scenes where the detector produced a measurement. `within U`: fraction of "
        "the errors no larger than the reported expanded uncertainty U (k = 2; about 95 % expected).",
        {f"### {k} scenes: random subset of {a['cases']} cases ({a['elapsed_s']:.0f} s)": a for k, a in acc.items()},
        table_text,
    )
    L += [
        "### Reading the numbers",
        "",
        "- The Harris baseline's error comes from locating four corners only, each to a fraction of a pixel, "
        "with `cornerSubPix` pulled toward the inside of the blurred L-shaped corner of the profiles; width and "
        "height combine two corners per side. It scales with the ground sampling distance: at about 1.5 mm per "
        "pixel it is a third to a half of the paper's Table 1, and with a camera of a quarter of the resolution "
        "(about 3 mm per pixel) it lands on the paper's figures (about 1 mm), so the paper's images were "
        "probably of that coarser kind (its image size and camera height are not given). Harris does not "
        "measure the scenes where a corner moved beyond its 25 px search radius (large rotation with large "
        "width change), as the paper's matching assumes.",
        "- The guided detector measures every side from hundreds of sub-pixel edge points along its whole length, "
        "at the height of the edge it measures, so its errors are one to two orders of magnitude smaller.",
        "- On the realistic scenes (sRGB; per-side finishes, glossy tops, the fixed steel edge, magnets against "
        "the profiles, dirt at the edges, rebar, plotter lines, shadows, noise, JPEG; profile height 160-300 mm and "
        "the camera up to 8° off nadir) the Harris baseline finds the corners only when no clutter corner is "
        "nearer to the projected design corner than the true one, as the paper observed on factory images. The "
        "guided detector measures width and height on about a third of them (ambiguous edges, roles that "
        "disagree leave a side not measured): these scenes are harder than the photoreal `dev_factory` set "
        "below. A side that is not measured no longer sinks its panel: the sides that are measured are still "
        "judged, so most of these scenes, built out of tolerance, are found to fail.",
        "- Not yet right (issue 7): counting every side measured, also in the scenes the table leaves out because "
        "a dimension is not measured, a few per cent of the guided detector's sides on the realistic scenes stand "
        "on another edge, centimetres off with a U of tenths (the `sides measured` line under the table). None of "
        "their panels passes (they fail or are inconclusive); on `dev_factory` no side does.",
        "",
    ]
    return L


def _shapes_md(shapes: dict | None) -> list:
    if not shapes:
        return []
    L = _tables_md(
        "## Accuracy on generated shapes (issue 10)",
        "`formcheck validate --scene shapes` (and `shapes-realistic`): an L-shaped wall with a door and a round "
        "opening, a wall with a notch, a cut corner and a window, a slab with two round openings, and the three "
        "on one pallet, with random deviations; every side, extent, opening and circle against the truth, with "
        "the guided detector. The targets (MAE) are issue 10's, for ideal scenes.",
        {
            f"### {k} shapes: {a['cases']} of the {N_SHAPE_CASES} cases ({a['elapsed_s']:.0f} s)": a
            for k, a in shapes.items()
        },
        shapes_table_text,
    )
    if "realistic" in shapes:
        L += [
            "Not yet right (issues 7 and 10): on the realistic shapes some straight sides stand on another edge, "
            "up to a profile width or more off with a U of tenths, more often than on the realistic rectangles; "
            "the verdicts line says whether any of them turned into a false pass.",
            "",
        ]
    return L


def _gross_md(gross: dict | None) -> list:
    if not gross:
        return []
    return [
        "## Gross errors: false passes",
        "",
        *_table_block(
            f"### {gross['cases']} realistic rectangles, one side set off ({gross['elapsed_s']:.0f} s)",
            gross_table_text(gross["summary"]),
            "`formcheck validate --scene gross`: 6 realistic rectangles of `--scene realistic`, each side in turn "
            "set 60, 30 or 8 mm off, outward or inward; every panel is out of tolerance, so each must fail or be "
            "inconclusive, and a pass is a false pass.",
        ),
    ]


def _photoreal_md(photo: dict | None) -> list:
    L: list = []
    for name, ph in (photo or {}).items():
        if ph is None:
            continue
        m = ph["summary"]
        f = lambda v, d=3: "-" if v is None else f"{v:.{d}f}"  # noqa: E731
        L += [
            f"### Photoreal scenes from another renderer: `{name}`",
            "",
            "From `../shared/scenes` (path-traced or flat-shaded sRGB images with truth, from a renderer that is "
            "not ours), inspected in this run:",
            "",
            "| measured | width MAE | height MAE | max | orientation MAE | bias | wrong edges (sides) | false passes | "
            "within U | verdicts right |",
            "|---|---|---|---|---|---|---|---|---|---|",
            f"| {m['measured']}/{m['cases']} | {f(m['mae_w_mm'])} mm | {f(m['mae_h_mm'])} mm | {f(m['max_mm'])} mm | "
            f"{f(m['mae_o_deg'], 4)}° | {f(m['bias_mm'])} mm | {m['wrong_edges']} "
            f"({m.get('sides_wrong_edge', 0)} of {m.get('sides_measured', 0)}) | {m['false_passes']} | "
            f"{f(None if m['within_U'] is None else 100 * m['within_U'], 1)} % | {m['verdicts_right']} |",
            "",
        ]
    return L


def _kept_sections(text: str) -> str:
    """The sections of the page that other commands write (between ``<!-- NAME: begin`` and
    ``<!-- NAME: end -->`` markers: the station's), to be written back unchanged."""
    out, keep = [], False
    for line in text.splitlines():
        if line.startswith("<!-- ") and ": begin" in line:
            keep = True
        if keep:
            out.append(line)
        if line.startswith("<!-- ") and ": end" in line:
            keep = False
            out.append("")
    return "\n".join(out)
