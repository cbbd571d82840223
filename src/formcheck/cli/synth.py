"""``formcheck synth``: render a scene with known deviations: a rectangular panel, a pallet file's
elements (``--pallet``) or a built-in example pallet (``--example``)."""

from __future__ import annotations

import math
import sys

import click
import numpy as np

from .. import files as fio
from ..files.scene_files import scene_paths, write_scene
from ..registration import markers_around
from ..synth.examples import EXAMPLES, example_pallet
from ..synth.randomdev import DeviationRanges, random_deviations
from ..synth.scenefiles import build_pallet_scene, build_scene
from . import run_guarded
from .common import force_option, parse_image_size


class _Range(click.ParamType):
    """A finite number within [lo, hi] (``lo_open``: > lo). click's FloatRange lets nan through."""

    name = "number"

    def __init__(self, lo: float, hi: float, lo_open: bool = False):
        self.lo, self.hi, self.lo_open = lo, hi, lo_open

    def convert(self, value, param, ctx):
        try:
            x = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number", param, ctx)
        if not math.isfinite(x) or (x <= self.lo if self.lo_open else x < self.lo) or x > self.hi:
            self.fail(
                f"must be a finite number {'>' if self.lo_open else '>='} {self.lo:g} and <= {self.hi:g}, "
                f"got {value!r}",
                param,
                ctx,
            )
        return x


#: --name -> largest |value| of each comma-separated number (a scene beyond them is not a pallet)
LIMITS = {
    "--offsets": 500.0,
    "--rotations": 10.0,
    "--placement": 5000.0,
    "--tilt": 45.0,
    "--distortion": 1.0,
    "--opening": 100_000.0,
}


def _floats(text, n, name):
    """The comma-separated numbers of option ``name``: ``n`` of them (an int, or a tuple of the counts
    allowed), finite and within the option's limit."""
    counts = (n,) if isinstance(n, int) else tuple(n)
    want = str(counts[0]) if len(counts) == 1 else ", ".join(map(str, counts[:-1])) + f" or {counts[-1]}"
    try:
        vals = [float(x) for x in str(text).split(",")]
    except ValueError:
        raise click.BadParameter(f"{name}: expected {want} comma-separated numbers, got {text!r}") from None
    if len(vals) not in counts:
        raise click.BadParameter(f"{name}: expected {want} comma-separated numbers, got {len(vals)}")
    lim = LIMITS.get(name)
    if not all(math.isfinite(v) for v in vals) or (lim is not None and any(abs(v) > lim for v in vals)):
        raise click.BadParameter(
            f"{name}: expected {len(vals)} finite numbers"
            + (f" within ±{lim:g}" if lim is not None else "")
            + f", got {text!r}"
        )
    return tuple(vals)


#: the options of a rectangular panel: refused beside --pallet and --example
PANEL_OPTIONS = ("width", "height", "thickness", "offsets", "rotations", "placement", "openings")


def _dist(distortion) -> tuple:
    return _floats(distortion, (4, 5, 8, 12, 14), "--distortion")  # OpenCV's lens models


def _placement(placement) -> tuple:
    pl = _floats(placement, (2, 3), "--placement")  # dx,dy or dx,dy,deg
    if len(pl) == 3 and abs(pl[2]) > 45:
        raise click.BadParameter(f"--placement: the rotation must be within ±45 degrees, got {pl[2]:g}")
    return pl


def _echo_paths(paths: dict) -> None:
    for k, p in paths.items():
        click.echo(f"{k:<7} {p}")


def _element_truth_line(eid: str, t: dict) -> str:
    """``truth W1: extent x +1.23 mm, y -0.50 mm; D1 x +0.10 mm, y ...; R1 diameter +0.30 mm``."""
    parts = []
    for cid, dv in t["deviations"].items():
        name = "" if cid == "outline" else f"{cid} "
        vals = [f"{k.replace('extent_', '')} {dv[k]:+.2f} mm" for k in ("extent_x", "extent_y") if k in dv]
        if "diameter" in dv:
            vals.append(f"diameter {dv['diameter']:+.2f} mm")
        if cid == "outline" and not vals:
            vals.append("no extents")
        if vals:
            parts.append(name + ("extent " if cid == "outline" and "extent_x" in dv else "") + ", ".join(vals))
    return f"truth {eid}: " + "; ".join(parts)


def _pallet_markers(pallet, marker_mm: float, profile_width: float):
    pts = np.concatenate([e.outline.corners_mm for e in pallet.elements])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    m = 3 * marker_mm + profile_width
    return markers_around((lo[0] - m, lo[1] - m, hi[0] + m, hi[1] + m), marker_mm, per_side=1)


def _refuse_panel_options(given: set) -> None:
    """A pallet's elements come from their file: the panel's options would be ignored, so refuse them."""
    for name in PANEL_OPTIONS:
        if name in given:
            flag = "--opening" if name == "openings" else f"--{name}"
            raise click.BadParameter(
                f"{flag}: not with --pallet or --example (the elements come from the pallet; "
                "--random-deviations deviates them)"
            )


@click.command("synth")
@click.argument("outdir", type=click.Path(file_okay=False))
@click.option("--width", type=_Range(100, 20_000), default=3000.0, show_default=True, help="Panel width (x), mm.")
@click.option("--height", type=_Range(100, 20_000), default=1500.0, show_default=True, help="Panel height (y), mm.")
@click.option(
    "--thickness",
    type=_Range(0, 2000, lo_open=True),
    default=200.0,
    show_default=True,
    help="Panel thickness = profile height, mm.",
)
@click.option(
    "--offsets", default="0,0,0,0", show_default=True, help="Outward offset of the top,right,bottom,left sides, mm."
)
@click.option(
    "--rotations",
    default="0,0,0,0",
    show_default=True,
    help="Rotation of the top,right,bottom,left sides about their midpoints, degrees (+x toward +y).",
)
@click.option(
    "--placement", default="0,0,0", show_default=True, help="Panel shift dx,dy (mm) and rotation (deg) on the table."
)
@click.option(
    "--opening",
    "openings",
    multiple=True,
    metavar="X,Y,W,H",
    help="A designed opening (box-out): top-left x,y and size w,h in mm. Repeatable.",
)
@click.option(
    "--pallet",
    "pallet_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="Render the elements of this pallet file (or one-panel design file) instead of a panel.",
)
@click.option(
    "--example",
    type=click.Choice(sorted(EXAMPLES)),
    default=None,
    help="Render a built-in pallet: shapes = an L-shaped wall with a door and a round opening, a slab "
    "with two round openings, a wall with a notch, a cut corner and a window.",
)
@click.option(
    "--random-deviations",
    "random_mm",
    type=_Range(0, 50),
    default=0.0,
    show_default=True,
    help="With --pallet/--example: deviate every side, element and opening by up to this many mm "
    "(rotations up to a tenth of it in degrees), seeded by --seed (0: as designed).",
)
@click.option(
    "--camera-height",
    type=_Range(0, 50_000, lo_open=True),
    default=4500.0,
    show_default=True,
    help="Camera centre above the table, mm.",
)
@click.option("--image-size", default="2592x1944", show_default=True, help="WIDTHxHEIGHT, pixels.")
@click.option("--distortion", default="0,0,0,0,0", show_default=True, help="OpenCV k1,k2,p1,p2,k3.")
@click.option("--tilt", default="0,0", show_default=True, help="Camera tilt off nadir about x,y, degrees.")
@click.option(
    "--kind",
    type=click.Choice(["ideal", "realistic"]),
    default="ideal",
    show_default=True,
    help="ideal: clean table; realistic: texture, stains, plotter lines, rebar, magnets, shadows, noise, JPEG.",
)
@click.option(
    "--profile-width",
    type=_Range(1, 1000),
    default=60.0,
    show_default=True,
    help="Width of the profiles' top face, mm (a design's own wins).",
)
@click.option(
    "--noise", type=_Range(0, 100), default=0.0, show_default=True, help="Extra Gaussian noise (grey levels, σ)."
)
@click.option("--blur", type=_Range(0, 20), default=0.6, show_default=True, help="Optical blur σ, pixels.")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True, help="Random seed.")
@click.option("--format", "image_format", type=click.Choice(["png", "jpg"]), default="png", show_default=True)
@click.option(
    "--markers",
    "marker_mm",
    type=_Range(0, 1000),
    default=0.0,
    show_default=True,
    help="Put ArUco markers of this size (mm) on the table around the panel and write markers.json (0: none).",
)
@force_option
@click.pass_context
def synth(
    ctx,
    outdir,
    width,
    height,
    thickness,
    offsets,
    rotations,
    placement,
    openings,
    pallet_file,
    example,
    random_mm,
    camera_height,
    image_size,
    distortion,
    tilt,
    kind,
    profile_width,
    noise,
    blur,
    seed,
    image_format,
    marker_mm,
    force,
):
    """Render a synthetic pallet scene with known deviations into OUTDIR.

    Writes scene.png (or .jpg), camera.yaml, design.json (a pallet file with --pallet or
    --example) and truth.json (the true corners and the true deviations by the definitions in
    docs/conventions.md).
    """
    dist, tl, size = _dist(distortion), _floats(tilt, 2, "--tilt"), parse_image_size(image_size)
    if 0 < marker_mm < 10:
        raise click.BadParameter(f"--markers: a marker is at least 10 mm (0: none), got {marker_mm:g}")
    common = dict(
        camera_height=camera_height,
        image_size=size,
        distortion=dist,
        tilt=tl,
        kind=kind,
        seed=seed,
        noise=noise,
        blur=blur,
        profile_width=profile_width,
    )
    given = {k for k in ctx.params if ctx.get_parameter_source(k) == click.core.ParameterSource.COMMANDLINE}
    if pallet_file is not None or example is not None:
        if pallet_file is not None and example is not None:
            raise click.BadParameter("--pallet and --example: give one of them")
        _refuse_panel_options(given)
        sys.exit(
            run_guarded(
                lambda: _run_pallet(outdir, force, image_format, pallet_file, example, random_mm, marker_mm, common)
            )
        )
    if random_mm > 0:
        raise click.BadParameter(
            "--random-deviations: only with --pallet or --example (a panel takes --offsets, "
            "--rotations and --placement)"
        )
    ops = [_floats(o, 4, "--opening") for o in openings]
    pl = _placement(placement)
    offs, rots = _floats(offsets, 4, "--offsets"), _floats(rotations, 4, "--rotations")
    if camera_height <= thickness:
        raise click.BadParameter(
            f"--camera-height ({camera_height:g} mm) must be above the panel's top (--thickness {thickness:g} mm)"
        )
    panel = dict(
        width=width, height=height, thickness=thickness, offsets=offs, rotations=rots, placement=pl, openings=ops
    )
    sys.exit(run_guarded(lambda: _run_panel(outdir, force, image_format, marker_mm, panel, common)))


def _run_panel(outdir, force, image_format, marker_mm, panel: dict, common: dict) -> int:
    """Render and write the rectangular panel's scene; print its files and truth."""
    scene_paths(outdir, force, image_format, markers=marker_mm > 0)  # refuse before rendering
    markers = None
    if marker_mm > 0:
        m = 3 * marker_mm + common["profile_width"]
        markers = markers_around((-m, -m, panel["width"] + m, panel["height"] + m), marker_mm, per_side=1)
    scene = build_scene(**panel, **common, markers=markers)
    _echo_paths(write_scene(scene, outdir, force, image_format, markers=markers))
    t = scene.truth
    click.echo(f"truth: width {t['width_deviation_mm']:+.2f} mm, height {t['height_deviation_mm']:+.2f} mm")
    return 0


def _run_pallet(outdir, force, image_format, pallet_file, example, random_mm, marker_mm, common: dict) -> int:
    """Render and write a pallet's scene; print its files and each element's truth."""
    scene_paths(outdir, force, image_format, markers=marker_mm > 0)  # refuse before reading and rendering
    pallet = fio.read_pallet(pallet_file) if pallet_file is not None else example_pallet(example)
    devs = {}
    if random_mm > 0:
        r = DeviationRanges(
            offset_mm=random_mm,
            rotation_deg=random_mm / 10,
            placement_mm=random_mm,
            placement_deg=random_mm / 10,
            opening_mm=random_mm,
        )
        devs = random_deviations(pallet, np.random.default_rng([common["seed"], 11]), r)
    markers = _pallet_markers(pallet, marker_mm, common["profile_width"]) if marker_mm > 0 else None
    scene = build_pallet_scene(pallet, devs, **common, markers=markers)
    _echo_paths(write_scene(scene, outdir, force, image_format, markers=markers))
    for eid, t in scene.truth["elements"].items():
        click.echo(_element_truth_line(eid, t))
    return 0
