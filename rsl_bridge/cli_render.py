"""``rsl-bridge render`` and ``rsl-bridge batch``: headless Cycles renders of shaders.

    rsl-bridge render FILE.sl [--scene NAME|FILE.blend] [--mode exact|physical] [--spp N]
                      [--size N] [--lights RIG.toml] [--atmosphere VOLUME.sl]
                      [--imager IMAGER.sl] [-I DIR] [-D NAME[=VAL]] -o OUT.png|OUT.exr
    rsl-bridge batch FILE.sl... [--scene ...] [--mode ...] [--spp N] [--size N] -o DIR

The shader is translated here (no bpy in this process) and rendered by a child bpy
process (``rsl_bridge.blender.client``). ``batch`` renders each file to DIR/<name>.png,
shows its progress, carries on past a shader that fails, and exits 1 if any failed.
``--imager`` runs an imager shader over each render's Combined pass with the reference
evaluator (``reference/imager.py``) before the image is written.
Exit codes: 0 success, 1 errors in a shader or a failed render, 2 usage or I/O errors.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from pathlib import Path

from .diagnostics import Diagnostic


def add_arguments(p) -> None:
    p.add_argument("files", nargs="+", metavar="FILE.sl")
    p.add_argument("--scene", default="sphere", help="plane, patch, sphere, lights, displace "
                   "or a .blend file (default sphere)")
    p.add_argument("--mode", choices=("exact", "physical"), default="exact")
    p.add_argument("--spp", type=int, default=None,
                   help="samples per pixel (default: 1 exact, 32 physical)")
    p.add_argument("--size", type=int, default=256, help="image size in pixels (256)")
    p.add_argument("--lights", metavar="RIG.toml", help="the light rig (default: built-in)")
    p.add_argument("--atmosphere", metavar="VOLUME.sl",
                   help="a volume shader applied to the surface's colour (exact mode)")
    p.add_argument("--imager", metavar="IMAGER.sl",
                   help="an imager shader run on the rendered image (the reference "
                        "evaluator, pixel by pixel)")
    p.add_argument("-I", dest="include", action="append", default=[], metavar="DIR")
    p.add_argument("-D", dest="define", action="append", default=[], metavar="NAME[=VAL]")
    p.add_argument("-o", dest="out", required=True,
                   help="render: the image (.png or .exr); batch: a folder")


def _err(message: str) -> None:
    print(f"rsl-bridge: error: {message}", file=sys.stderr)


def _status(diags: list[Diagnostic]) -> int:
    return 2 if any(d.code in ("E0001", "E0002", "E0005") for d in diags) else 1


def render_one(path: str, args, target: Path) -> int:
    """Translate and render ``path`` to ``target``; returns the exit code."""
    from .api import Options, translate_file
    from .blender.client import RenderError, render_subprocess
    from .demo import save_png
    from .diagnostics.render import render_all_text

    defines = dict((d.split("=", 1) + ["1"])[:2] for d in args.define)
    opts = Options(include_dirs=[Path(d) for d in args.include], defines=defines,
                   mode=args.mode, atmosphere=args.atmosphere)
    imager = None
    if args.imager:
        imager = _imager(args.imager, opts)
        if isinstance(imager, int):
            return imager
    tr = translate_file(path, opts, lights=args.lights)
    if tr.diagnostics:
        print(render_all_text(tr.diagnostics, tr.smap), file=sys.stderr)
    if not tr.ok or tr.osl is None:
        return _status(tr.diagnostics)
    spp = args.spp or (1 if args.mode == "exact" else 32)
    with tempfile.TemporaryDirectory(prefix="rsl_bridge_render_") as tmp:
        try:
            result = render_subprocess(tr.osl, args.scene, tr.rig, resolution=args.size,
                                       samples=spp, out_dir=tmp, passes=False)
        except RenderError as exc:
            _err(f"the render of {path} failed: {exc}")
            return 1
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            if imager is not None:
                code = _apply_imager(imager, result["combined"], target)
                if code:
                    return code
            elif target.suffix.lower() == ".exr":
                shutil.copyfile(result["exr"], target)
            else:
                save_png(target, result["combined"][..., :3])
        except OSError as exc:
            _err(f"cannot write '{target}': {exc}")
            return 2
    print(f"{target}  ({result['seconds']:.2f} s render, {spp} spp)")
    return 0


def _imager(path: str, opts):
    """(the imager IR shader, its source map), or the exit code after its diagnostics."""
    from .cli import emit_diagnostics
    from .cli_imager import _load_imager
    from .diagnostics import Reporter
    from .pipeline import Options

    rep = Reporter()
    shader, smap = _load_imager(path, Options(opts.include_dirs, opts.defines), None, rep)
    if shader is None:
        emit_diagnostics(rep.items, smap, "text")
        return _status(rep.errors)
    return shader, smap


def _apply_imager(imager, combined, target: Path) -> int:
    """Run the imager over the render's Combined pass and write ``target`` (RGBA EXR, or
    the RGB of a PNG as the renders' PNGs are)."""
    from .cli import emit_diagnostics
    from .diagnostics import Reporter
    from .reference.imager import apply_imager, as_rgba, write_rgba
    from .reference.machine import EvalError

    shader, smap = imager
    rep = Reporter()
    try:
        rgba = apply_imager(shader, as_rgba(combined), reporter=rep)
    except EvalError:
        emit_diagnostics(rep.items, smap, "text")
        return 1
    if rep.items:
        emit_diagnostics(rep.items, smap, "text")
    try:
        write_rgba(target, rgba if target.suffix.lower() == ".exr" else rgba[..., :3])
    except ValueError as exc:
        raise OSError(str(exc)) from None
    return 0


def _check_scene(scene: str) -> bool:
    from .scenes import SCENE_NAMES

    if scene.endswith(".blend"):
        if not Path(scene).is_file():
            _err(f"cannot read '{scene}': no such file")
            return False
        return True
    if scene not in SCENE_NAMES:
        _err(f"unknown scene '{scene}' (choose {', '.join(SCENE_NAMES)} or a .blend file)")
        return False
    return True


def run(args) -> int:
    if not _check_scene(args.scene):
        return 2
    if args.command == "render":
        if len(args.files) != 1:
            _err("render takes one shader; use 'rsl-bridge batch' for several")
            return 2
        out = Path(args.out)
        if out.suffix.lower() not in (".png", ".exr"):
            _err(f"'{out}': the output must end in .png or .exr")
            return 2
        return render_one(args.files[0], args, out)
    folder = Path(args.out)
    worst = 0
    start = time.perf_counter()
    for n, path in enumerate(args.files, 1):
        print(f"[{n}/{len(args.files)}] {path}", file=sys.stderr, flush=True)
        code = render_one(path, args, folder / (Path(path).stem + ".png"))
        worst = max(worst, code)
    failed = "" if worst == 0 else " (some failed: see above)"
    print(f"{len(args.files)} shader(s) in {time.perf_counter() - start:.0f} s{failed}",
          file=sys.stderr)
    return worst
