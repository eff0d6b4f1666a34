"""``rsl-bridge compare``: Cycles' render of a shader against the reference evaluator.

    rsl-bridge compare FILE.sl [--scene plane|patch|sphere|FILE.blend]
                       [--mode exact|physical] [--spp N] [--size N] [--lights RIG.toml]
                       -o DIR

Renders headless with Cycles CPU (a child process: this one imports no bpy), evaluates the
reference on the same shading points, and writes ``DIR/report.json`` and
``DIR/compare.png`` (Cycles | reference | error heat map with its scale).

Shading points: for the built-in scenes the analytic ray caster (``scenes.shade_points``,
which agrees with Cycles' Position/Normal/UV passes to 1e-6 and also gives dPdu, du, ...);
for a .blend file Cycles' own passes at 1 spp with a tiny filter
(``reference.images.inputs_from_passes``). The Normal pass faces the viewer, so on a .blend
the reference sees back-facing surfaces with N flipped toward the eye (RSL keeps the
surface's own orientation): compare back-facing views on the built-in scenes.

Pixel filter: at 1 spp Cycles renders with a 0.01-pixel filter (its one sample at the
pixel centre, compared exactly with the reference at the centres); above 1 spp with
Cycles' own Blackman-Harris filter (``--filter-width``, default 1.5), and the reference
integrates each pixel over the same filter from ``--supersample`` squared sub-samples
(``reference/pixelfilter.py``), so the error falls as the samples grow.

Judging (``reference/judge.py``, docs/numerics.md): a comparison passes when at most
0.02% of the pixel values are off by more than 0.004 and none by more than 0.01 (OSL's
test suite), the error of a value being ``|cycles - reference| / max(1, |reference|)``:
absolute up to 1, relative above. Edge pixels, where the float32 reference or the
reference on float32-rounded inputs parts from the float64 one by more than 0.004 (a
threshold falling the other way), are judged against the nearest of the three, counted
in ``edge_pixels`` and shown cyan in compare.png; pixels where float32 overflowed (Cycles
writes black) are named in ``float32_overflow_pixels`` and shown magenta. ``derivatives``
says which derivative built-ins ran and from what seeds.

A run first removes the folder's previous report.json and compare.png, so a failed run
never leaves an old verdict beside new files.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .reference import judge as J
from .reference import pixelfilter as pf

FAIL_THRESHOLD = J.FAIL_THRESHOLD
FAIL_FRACTION = J.FAIL_FRACTION
HARD_THRESHOLD = J.HARD_THRESHOLD
metrics = J.metrics

@dataclass
class Comparison:
    cycles: np.ndarray  # (H, W, 3)
    reference: np.ndarray  # (H, W, 3), float64
    report: dict[str, Any]
    edge: np.ndarray | None = None  # (H, W) edge pixels (reference/judge.py)
    overflow: np.ndarray | None = None  # (H, W) float32 overflow pixels
    error: np.ndarray | None = None  # (H, W) the judged error (worst channel)


@dataclass
class ReferencePictures:
    """The float64 picture (the judge), the float32 and rounded-input variants, and the
    pixels where float32 overflowed."""

    ref64: np.ndarray
    variants: list[np.ndarray]
    overflow: np.ndarray
    layers: int = 1  # surfaces shaded along the eye rays (transparency)


def compare(path: str | Path, scene: str = "plane", mode: str = "exact", spp: int = 1,
            size: int = 64, lights: Any = None, out_dir: str | Path | None = None,
            options: Any = None, shader: str | None = None,
            filter_width: float | None = None,
            supersample: int = pf.DEFAULT_SUPERSAMPLE,
            max_bounces: int | None = None) -> Comparison:
    """Render ``path`` with Cycles and evaluate it with the reference; see module doc.
    ``filter_width``: Cycles' pixel filter width (default: 0.01, the pixel centre, at 1
    spp; Cycles' own 1.5 above); the reference integrates over the same filter with
    ``supersample`` x ``supersample`` sub-samples per pixel (built-in scenes).
    ``max_bounces``: Cycles' bounce limit (physical mode: 0 renders the direct light
    only, all the reference computes, where the scene's surfaces light each other)."""
    from .api import Options, translate_file
    from .blender.client import render_subprocess
    from .diagnostics import CompileError, Reporter
    from .pipeline import light_shaders
    from .reference.images import flatten
    from .reference.machine import Options as EvalOptions

    blend = str(scene).endswith(".blend")
    if filter_width is None:
        filter_width = pf.EXACT_WIDTH if spp <= 1 or blend else pf.DEFAULT_WIDTH
    k = supersample if not blend and pf.needs_supersampling(filter_width, supersample) else 1
    opts = dataclasses.replace(options, mode=mode) if options is not None else Options(mode=mode)
    t0 = time.perf_counter()
    tr = translate_file(path, opts, lights=lights, shader=shader)
    translate_s = time.perf_counter() - t0
    if not tr.ok or tr.osl is None or tr.shader is None:
        raise CompileError([d for d in tr.diagnostics if d.is_error])
    if tr.shader.kind == "displacement":
        # Cycles displaces the mesh and shades it with a grey diffuse material: no picture
        # of the shader's own to compare (the reference gives P and N, no colour)
        d = Reporter().report("E5002", construct="comparing a displacement shader's "
                              "picture (Cycles shades the displaced mesh grey)")
        d.where = (str(path), 1, 1)
        raise CompileError([d])
    work = Path(out_dir) if out_dir is not None else Path(".")
    rendered = render_subprocess(tr.osl, scene, tr.rig, resolution=size, samples=spp,
                                 out_dir=work / "render", passes=True,
                                 filter_width=filter_width, volume=tr.volume,
                                 interior=tr.interior, max_bounces=max_bounces)
    cycles = np.asarray(rendered["combined"], np.float64)[..., :3]
    rep = Reporter()
    used = light_shaders(tr.rig, rep) if tr.rig is not None else []
    t1 = time.perf_counter()
    spaces = {**(tr.rig.coordsys if tr.rig is not None else {}),
              **(rendered.get("coordsys") or {})}  # what the render's shader got
    points, fine, info, behind = _shading_points(scene, size, rendered, k, spaces)
    params = dict(opts.params) if getattr(opts, "params", None) else None
    # physical mode's lights are Cycles lamps, whose shaders have no ray differentials
    evaluator = EvalOptions(light_derivatives=mode != "physical")
    pics = reference_pictures(tr.shader, used, fine, info, params, rep, k, filter_width,
                              behind, evaluator)
    reference_s = time.perf_counter() - t1
    _, hit = flatten(points)
    verdict = J.judge(cycles, pics.ref64, pics.variants, pics.overflow)
    report = J.metrics(cycles, pics.ref64, diff=verdict.diff)
    report.update(verdict.report())
    report.update({
        "shader": tr.shader.name, "file": str(path), "scene": str(scene), "mode": mode,
        "spp": spp, "size": size, "hit_pixels": int(hit.sum()),
        "filter_width": filter_width, "reference_supersample": k, "layers": pics.layers,
        "float64_only": {key: v for key, v in J.metrics(cycles, pics.ref64).items()
                         if key in ("rmse", "max_abs_error", "fraction_over_tolerance",
                                    "passes")},
        "derivatives": derivative_report(tr.shader, used, points),
        "render_seconds": rendered.get("seconds"),
        "render_wall_seconds": rendered.get("wall_seconds"),
        "translate_seconds": translate_s, "reference_seconds": reference_s,
        "tolerance": {"value": FAIL_THRESHOLD, "fraction": FAIL_FRACTION,
                      "hard": HARD_THRESHOLD, "relative_above": 1.0},
        "warnings": [f"{d.code}: {d.message}" for d in tr.diagnostics + rep.items
                     if not d.is_error],
    })
    return Comparison(cycles, pics.ref64, report, verdict.edge, verdict.overflow,
                      verdict.diff.max(axis=-1))


def _shading_points(scene: Any, size: int, rendered: dict, k: int,
                    spaces: dict[str, Any] | None = None) -> tuple[dict, dict, Any, Any]:
    """(pixel-centre points, the points the reference shades (K x K per pixel when
    filtered), SceneInfo, the next surfaces behind given points or None) for a built-in
    scene or a .blend's passes (which hold the first surface only). ``spaces``: named
    coordinate systems, name -> 16 numbers (space to world)."""
    coordsys = {n: np.asarray(m, np.float64).reshape(4, 4) for n, m in (spaces or {}).items()}
    from .reference.images import inputs_from_passes, scene_info
    from .scenes import get_scene, shade_scene

    if not str(scene).endswith(".blend"):
        sc = get_scene(str(scene))
        points = shade_scene(sc, size, size)
        fine = points if k == 1 else shade_scene(sc, size, size, supersample=k)

        def behind(pts: dict) -> dict:
            return shade_scene(sc, size, size, supersample=k, behind=pts)

        return points, fine, scene_info(sc, size, size, coordsys), behind
    from .reference.spaces import SceneInfo
    from .scenes import Camera

    cam = rendered.get("camera")
    if not cam:
        from .blender.client import RenderError

        raise RenderError(f"{scene} has no camera", kind="job")
    camera = Camera(tuple(cam["location"]), tuple(cam["direction"]), tuple(cam["up"]),
                    cam["lens_mm"], cam["sensor_mm"])
    points = inputs_from_passes(rendered, camera)
    return points, points, SceneInfo(camera, size, size, coordsys=coordsys), None


def reference_pictures(shader: Any, used: list, points: dict, info: Any, params: Any,
                       rep: Any, k: int = 1, width: float = pf.DEFAULT_WIDTH,
                       behind: Any = None, evaluator: Any = None) -> ReferencePictures:
    """The reference's float64 picture and its float32 / float32-input variants
    (reference/judge.py), surfaces composited front to back where ``Oi`` < 1
    (reference/composite.py, with ``behind`` giving the next surfaces), each filtered
    over ``k`` x ``k`` sub-samples when ``k`` > 1; ``evaluator``: the evaluator's
    ``reference.machine.Options``."""
    from .reference.composite import composite
    from .reference.images import evaluate_image

    def run(pts: dict, dtype: type, reporter: Any, rounded: bool = False
            ) -> tuple[np.ndarray, np.ndarray, int]:
        def shade(p: dict) -> dict:
            return evaluate_image(shader, used, _rounded(p) if rounded else p, scene=info,
                                  reporter=reporter, params=params, dtype=dtype,
                                  options=evaluator)

        img, layers = composite(shade, pts, behind or _nothing_behind)
        ci, bad = img["Ci"], img["nonfinite"].astype(np.float64)
        if k > 1:
            ci, bad = pf.filter_image(ci, k, width), pf.filter_image(bad, k, width)
        return ci, bad, layers

    ref64, bad64, layers = run(points, np.float64, rep)
    quiet = type(rep)()  # the variants' warnings repeat the float64 run's
    ref32, bad32, _ = run(points, np.float32, quiet)
    rounded, _, _ = run(points, np.float64, quiet, rounded=True)
    return ReferencePictures(ref64, [ref32, rounded], (bad32 > 0) & ~(bad64 > 0), layers)


def _nothing_behind(points: dict) -> dict:
    return {**points, "hit": np.zeros_like(np.asarray(points["hit"], bool))}


def _rounded(points: dict) -> dict:
    """The shading points rounded to float32 (as Cycles holds them)."""
    return {key: (np.asarray(v, np.float32).astype(np.float64)
                  if isinstance(v, np.ndarray) and v.dtype.kind == "f" else v)
            for key, v in points.items()}


def derivative_report(shader: Any, used: list, points: dict) -> dict[str, Any]:
    """report.json's ``derivatives``: which derivative built-ins run and their seeds."""
    from .reference import derivs

    calls = sorted(derivs.derivative_calls([shader] + [u.shader for u in used]))
    seeded = all(key in points for key in derivs.SEED_KEYS)
    return {
        "used": bool(calls), "calls": calls,
        "seeds": ("Cycles' compact ray differential on the scene (scenes.py)" if seeded
                  else "none: shading points from render passes carry no derivatives, "
                       "every derivative is 0"),
        "method": f"derivative lanes, forward differences of {derivs.H} pixel, float64",
    }


def heat(err: np.ndarray, scale: float) -> np.ndarray:
    """Error -> colour: black, red, yellow, white as the error goes 0 -> scale."""
    x = np.clip(err / scale, 0.0, 1.0)[..., None]
    return np.concatenate([np.clip(3 * x, 0, 1), np.clip(3 * x - 1, 0, 1),
                           np.clip(3 * x - 2, 0, 1)], axis=-1)


EDGE_COLOUR = (0.0, 0.8, 0.9)
OVERFLOW_COLOUR = (0.9, 0.0, 0.9)


def error_map(cmp: Comparison) -> tuple[np.ndarray, float]:
    """The heat map of the judged error, edge pixels cyan, overflow pixels magenta; and
    its scale (the largest error outside those pixels, at least 0.01)."""
    err = cmp.error if cmp.error is not None else \
        np.abs(cmp.cycles - cmp.reference).max(axis=-1)
    marked = np.zeros(err.shape, bool)
    for m in (cmp.edge, cmp.overflow):
        if m is not None:
            marked |= m
    rest = err[~marked]
    scale = max(HARD_THRESHOLD, float(rest.max()) if rest.size else 0.0)
    img = heat(err, scale)
    for m, colour in ((cmp.edge, EDGE_COLOUR), (cmp.overflow, OVERFLOW_COLOUR)):
        if m is not None:
            img[m] = colour
    return img, scale


def write_picture(cmp: Comparison, path: Path) -> None:
    """Cycles | reference | error heat map (edge pixels cyan, float32 overflow magenta),
    with the heat map's scale and the counts under it."""
    import OpenImageIO as oiio

    from .demo import label, save_png

    errmap, scale = error_map(cmp)
    h, w = errmap.shape[:2]
    zoom = max(1, 192 // max(h, w))
    tiles = [np.clip(cmp.cycles, 0, 1), np.clip(cmp.reference, 0, 1), errmap]
    tiles = [np.kron(t, np.ones((zoom, zoom, 1))) for t in tiles]
    th, tw = tiles[0].shape[:2]
    pad, head, foot = 6, 24, 58
    sheet = np.full((head + th + foot, 3 * tw + 4 * pad, 3), 0.1)
    for i, t in enumerate(tiles):
        x = pad + i * (tw + pad)
        sheet[head:head + th, x:x + tw] = t
    bar_x, bar_y = 2 * (tw + pad) + pad, head + th + 8
    ramp = heat(np.linspace(0, scale, tw)[None, :].repeat(10, 0), scale)
    sheet[bar_y:bar_y + 10, bar_x:bar_x + tw] = ramp
    r = cmp.report
    key_y = bar_y + 36
    keys = ((EDGE_COLOUR, f"edge pixels: {r.get('edge_pixels', 0)}"),
            (OVERFLOW_COLOUR, f"float32 overflow: {r.get('float32_overflow_pixels', 0)}"))
    for i, (colour, _text) in enumerate(keys):
        x = pad + i * (tw + pad)
        sheet[key_y:key_y + 10, x:x + 10] = colour
    buf = oiio.ImageBuf(oiio.ImageSpec(sheet.shape[1], sheet.shape[0], 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(), np.ascontiguousarray(sheet.astype(np.float32)))
    label(buf, pad, 17, f"Cycles ({r['mode']}, {r['spp']} spp)")
    label(buf, pad + tw + pad, 17, "reference (numpy)")
    label(buf, bar_x, 17, "|difference|")
    label(buf, bar_x, bar_y + 26, f"0 .. {scale:.3g}")
    verdict = "PASS" if r["passes"] else "differs"
    label(buf, pad, bar_y + 26, f"max {r['max_abs_error']:.2g}  rmse {r['rmse']:.2g}  "
          f"{verdict}")
    for i, (_colour, text) in enumerate(keys):
        label(buf, pad + i * (tw + pad) + 14, key_y + 10, text)
    save_png(path, buf.get_pixels(oiio.FLOAT))


# ------------------------------------------------------------------ command line


from .cli_render import positive_int  # noqa: E402  (--size/--spp: whole numbers >= 1)


def add_arguments(p) -> None:
    p.add_argument("file", metavar="FILE.sl")
    p.add_argument("--scene", default="plane", help="plane, patch, sphere or a .blend file")
    p.add_argument("--mode", choices=("exact", "physical"), default="exact")
    p.add_argument("--spp", type=positive_int, default=1, help="samples per pixel (default 1)")
    p.add_argument("--size", type=positive_int, default=64,
                   help="image size in pixels (default 64)")
    p.add_argument("--filter-width", type=float, default=None, metavar="PX",
                   help="Cycles' pixel filter width (default: 0.01 = the pixel centre at "
                        "1 spp, Cycles' 1.5 above); the reference integrates the same filter")
    p.add_argument("--supersample", type=int, default=pf.DEFAULT_SUPERSAMPLE, metavar="K",
                   help="the reference's sub-samples per pixel and axis for a wide filter")
    p.add_argument("--lights", metavar="RIG.toml", help="the light rig (default: the scene's)")
    p.add_argument("-I", dest="include", action="append", default=[], metavar="DIR")
    p.add_argument("-D", dest="define", action="append", default=[], metavar="NAME[=VAL]")
    p.add_argument("-o", dest="out", required=True, metavar="DIR", help="output folder")


def run(args) -> int:
    from .api import Options
    from .blender.client import RenderError
    from .diagnostics import CompileError
    from .diagnostics.render import render_all_text
    from .scenes import SCENE_NAMES

    if not str(args.scene).endswith(".blend") and args.scene not in SCENE_NAMES:
        print(f"rsl-bridge compare: error[E0003]: unknown scene '{args.scene}' (choose "
              f"{', '.join(SCENE_NAMES)} or a .blend file)", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        for stale in ("report.json", "compare.png"):  # never an old verdict beside new files
            (out / stale).unlink(missing_ok=True)
    except OSError as exc:
        print(f"rsl-bridge compare: error[E0002]: cannot write '{out}': {exc.strerror}",
              file=sys.stderr)
        return 2
    defines = dict((d.split("=", 1) + ["1"])[:2] for d in args.define)
    opts = Options(include_dirs=[Path(d) for d in args.include], defines=defines,
                   mode=args.mode)
    print(f"[compare] translating and rendering {args.file} on {args.scene} "
          f"({args.mode}, {args.spp} spp) ...", file=sys.stderr)
    try:
        cmp = compare(args.file, args.scene, args.mode, args.spp, args.size, args.lights,
                      out, opts, filter_width=args.filter_width,
                      supersample=args.supersample)
    except CompileError as exc:
        print(render_all_text(exc.diagnostics, None), file=sys.stderr)
        io = any(d.code in ("E0001", "E0002", "E0005") for d in exc.diagnostics)
        return 2 if io else 1
    except RenderError as exc:
        print(f"rsl-bridge compare: error: the render failed: {exc}", file=sys.stderr)
        return 1
    (out / "report.json").write_text(json.dumps(cmp.report, indent=2) + "\n")
    write_picture(cmp, out / "compare.png")
    r = cmp.report
    print(f"[compare] rmse {r['rmse']:.3g}, max {r['max_abs_error']:.3g}, "
          f"{100 * r['fraction_over_tolerance']:.3f}% over {FAIL_THRESHOLD}: "
          f"{'within' if r['passes'] else 'outside'} OSL's tolerance; wrote "
          f"{out / 'report.json'} and {out / 'compare.png'}", file=sys.stderr)
    return 0
