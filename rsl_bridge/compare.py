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

Tolerance (OSL's test suite): a comparison passes when at most 0.02% of the
pixel values differ by more than 0.004 and none by more than 0.01.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .reference import pixelfilter as pf

FAIL_THRESHOLD = 0.004
FAIL_FRACTION = 0.0002
HARD_THRESHOLD = 0.01


@dataclass
class Comparison:
    cycles: np.ndarray  # (H, W, 3)
    reference: np.ndarray  # (H, W, 3)
    report: dict[str, Any]


def metrics(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None) -> dict[str, Any]:
    """Error statistics of ``a`` against ``b`` (over ``mask``'s pixels when given)."""
    diff = np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64))
    if mask is not None:
        diff = diff[mask]
    diff = diff.reshape(-1)
    if diff.size == 0:
        return {"rmse": 0.0, "max_abs_error": 0.0, "psnr": math.inf,
                "fraction_over_tolerance": 0.0, "values": 0, "passes": True}
    rmse = float(np.sqrt(np.mean(diff ** 2)))
    over = float(np.mean(diff > FAIL_THRESHOLD))
    worst = float(diff.max())
    return {
        "rmse": rmse,
        "max_abs_error": worst,
        "mean_abs_error": float(diff.mean()),
        "psnr": float(20 * math.log10(1.0 / rmse)) if rmse > 0 else math.inf,
        "fraction_over_tolerance": over,
        "fraction_over_hard": float(np.mean(diff > HARD_THRESHOLD)),
        "values": int(diff.size),
        "passes": bool(over <= FAIL_FRACTION and worst <= HARD_THRESHOLD),
    }


def compare(path: str | Path, scene: str = "plane", mode: str = "exact", spp: int = 1,
            size: int = 64, lights: Any = None, out_dir: str | Path | None = None,
            options: Any = None, shader: str | None = None,
            filter_width: float | None = None,
            supersample: int = pf.DEFAULT_SUPERSAMPLE) -> Comparison:
    """Render ``path`` with Cycles and evaluate it with the reference; see module doc.
    ``filter_width``: Cycles' pixel filter width (default: 0.01, the pixel centre, at 1
    spp; Cycles' own 1.5 above); the reference integrates over the same filter with
    ``supersample`` x ``supersample`` sub-samples per pixel (built-in scenes)."""
    from .api import Options, translate_file
    from .blender.client import render_subprocess
    from .diagnostics import CompileError, Reporter
    from .ir.lights import light_shaders
    from .reference.images import evaluate_image, flatten, inputs_from_passes, scene_info
    from .scenes import get_scene, shade_scene

    blend = str(scene).endswith(".blend")
    if filter_width is None:
        filter_width = pf.EXACT_WIDTH if spp <= 1 or blend else pf.DEFAULT_WIDTH
    filtered = not blend and pf.needs_supersampling(filter_width, supersample)

    opts = dataclasses.replace(options, mode=mode) if options is not None else Options(mode=mode)
    t0 = time.perf_counter()
    tr = translate_file(path, opts, lights=lights, shader=shader)
    translate_s = time.perf_counter() - t0
    if not tr.ok or tr.osl is None or tr.shader is None:
        raise CompileError([d for d in tr.diagnostics if d.is_error])
    work = Path(out_dir) if out_dir is not None else Path(".")
    rendered = render_subprocess(tr.osl, scene, tr.rig, resolution=size, samples=spp,
                                 out_dir=work / "render", passes=True,
                                 filter_width=filter_width)
    cycles = np.asarray(rendered["combined"], np.float64)[..., :3]
    rep = Reporter()
    used = light_shaders(tr.rig, rep) if tr.rig is not None else []
    t1 = time.perf_counter()
    if blend:
        from .reference.spaces import SceneInfo
        from .scenes import Camera

        cam = rendered.get("camera")
        if not cam:
            from .blender.client import RenderError

            raise RenderError(f"{scene} has no camera", kind="job")
        camera = Camera(tuple(cam["location"]), tuple(cam["direction"]), tuple(cam["up"]),
                        cam["lens_mm"], cam["sensor_mm"])
        points = inputs_from_passes(rendered, camera)
        info = SceneInfo(camera, size, size)
    else:
        sc = get_scene(str(scene))
        points = shade_scene(sc, size, size)
        info = scene_info(sc, size, size)
    params = dict(opts.params) if getattr(opts, "params", None) else None
    if filtered:
        fine = shade_scene(sc, size, size, supersample=supersample)
        images = evaluate_image(tr.shader, used, fine, scene=info, reporter=rep,
                                params=params)
        reference = pf.filter_image(images["Ci"], supersample, filter_width)
    else:
        images = evaluate_image(tr.shader, used, points, scene=info, reporter=rep,
                                params=params)
        reference = np.asarray(images["Ci"], np.float64)
    reference_s = time.perf_counter() - t1
    _, hit = flatten(points)
    report = metrics(cycles, reference)
    report.update({
        "shader": tr.shader.name, "file": str(path), "scene": str(scene), "mode": mode,
        "spp": spp, "size": size, "hit_pixels": int(hit.sum()),
        "filter_width": filter_width,
        "reference_supersample": supersample if filtered else 1,
        "render_seconds": rendered.get("seconds"),
        "render_wall_seconds": rendered.get("wall_seconds"),
        "translate_seconds": translate_s, "reference_seconds": reference_s,
        "tolerance": {"value": FAIL_THRESHOLD, "fraction": FAIL_FRACTION,
                      "hard": HARD_THRESHOLD},
        "warnings": [f"{d.code}: {d.message}" for d in tr.diagnostics + rep.items
                     if not d.is_error],
    })
    return Comparison(cycles, reference, report)


def heat(err: np.ndarray, scale: float) -> np.ndarray:
    """Error -> colour: black, red, yellow, white as the error goes 0 -> scale."""
    x = np.clip(err / scale, 0.0, 1.0)[..., None]
    return np.concatenate([np.clip(3 * x, 0, 1), np.clip(3 * x - 1, 0, 1),
                           np.clip(3 * x - 2, 0, 1)], axis=-1)


def write_picture(cmp: Comparison, path: Path) -> None:
    """Cycles | reference | error heat map, with the heat map's scale under it."""
    import OpenImageIO as oiio

    from .demo import label, save_png

    err = np.abs(cmp.cycles - cmp.reference).max(axis=-1)
    scale = max(HARD_THRESHOLD, float(err.max()))
    h, w = err.shape
    zoom = max(1, 192 // max(h, w))
    tiles = [np.clip(cmp.cycles, 0, 1), np.clip(cmp.reference, 0, 1), heat(err, scale)]
    tiles = [np.kron(t, np.ones((zoom, zoom, 1))) for t in tiles]
    th, tw = tiles[0].shape[:2]
    pad, head, foot = 6, 24, 40
    sheet = np.full((head + th + foot, 3 * tw + 4 * pad, 3), 0.1)
    for i, t in enumerate(tiles):
        x = pad + i * (tw + pad)
        sheet[head:head + th, x:x + tw] = t
    bar_x, bar_y = 2 * (tw + pad) + pad, head + th + 8
    ramp = heat(np.linspace(0, scale, tw)[None, :].repeat(10, 0), scale)
    sheet[bar_y:bar_y + 10, bar_x:bar_x + tw] = ramp
    buf = oiio.ImageBuf(oiio.ImageSpec(sheet.shape[1], sheet.shape[0], 3, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(), np.ascontiguousarray(sheet.astype(np.float32)))
    r = cmp.report
    label(buf, pad, 17, f"Cycles ({r['mode']}, {r['spp']} spp)")
    label(buf, pad + tw + pad, 17, "reference (numpy)")
    label(buf, bar_x, 17, "|difference|")
    label(buf, bar_x, bar_y + 26, f"0 .. {scale:.3g}")
    verdict = "PASS" if r["passes"] else "differs"
    label(buf, pad, bar_y + 26, f"max {r['max_abs_error']:.2g}  rmse {r['rmse']:.2g}  "
          f"{verdict}")
    save_png(path, buf.get_pixels(oiio.FLOAT))


# ------------------------------------------------------------------ command line


def add_arguments(p) -> None:
    p.add_argument("file", metavar="FILE.sl")
    p.add_argument("--scene", default="plane", help="plane, patch, sphere or a .blend file")
    p.add_argument("--mode", choices=("exact", "physical"), default="exact")
    p.add_argument("--spp", type=int, default=1, help="samples per pixel (default 1)")
    p.add_argument("--size", type=int, default=64, help="image size in pixels (default 64)")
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
