"""``rsl-bridge reference``: evaluate a shader with the numpy reference evaluator.

    rsl-bridge reference FILE.sl --scene plane|patch|sphere|lights|displace [--size 64]
        [--lights RIG.toml] [-I DIR]... [-D NAME[=VAL]]... [--shader NAME]
        [--param NAME=VALUE]... [--float32] -o out.exr|out.png

Output: the shader's ``Ci`` on the scene, ``size`` x ``size`` pixels, 0 where nothing is
hit. ``.exr``: 32-bit float, linear. ``.png``: 8-bit sRGB of the values clamped to
[0, 1], as Cycles' Standard view transform writes its PNGs. Lights: ``--lights``,
else the scene's own rig. Exit 0 on success (warnings are printed), 1 for errors in the
shader (diagnostics as rsl2osl prints them), 2 for usage and I/O errors. The image file
appears only when it is complete. This process never imports bpy (it uses PyPI
OpenImageIO).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

EXIT_OK, EXIT_INPUT, EXIT_USAGE = 0, 1, 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..scenes import SCENE_NAMES

    parser.add_argument("file", metavar="FILE.sl", help="the RSL source file")
    parser.add_argument("--scene", choices=SCENE_NAMES, default="plane",
                        help="built-in scene (default: plane)")
    parser.add_argument("--size", type=int, default=64, metavar="N",
                        help="image width and height in pixels (default: 64)")
    parser.add_argument("--lights", metavar="RIG.toml",
                        help="light rig (default: the scene's own rig)")
    parser.add_argument("-I", dest="include", action="append", default=[], metavar="DIR",
                        help="add DIR to the #include search path")
    parser.add_argument("-D", dest="define", action="append", default=[],
                        metavar="NAME[=VAL]", help="define a preprocessor macro")
    parser.add_argument("--shader", metavar="NAME",
                        help="which shader of the file (default: the first surface)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="set a shader parameter (a number, a string, or a JSON list "
                             "of 3 numbers)")
    parser.add_argument("--float32", action="store_true",
                        help="compute in float32 (default: float64)")
    parser.add_argument("-o", dest="output", required=True, metavar="OUT.exr|OUT.png",
                        help="the image to write")


def _params(items: list[str]) -> dict[str, object]:
    out: dict[str, object] = {}
    for item in items:
        name, eq, text = item.partition("=")
        if not eq or not name.isidentifier():
            raise ValueError(f"--param {item}: expected NAME=VALUE")
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        out[name] = value
    return out


def _usage(message: str) -> int:
    print(f"rsl-bridge reference: error[E0003]: {message}", file=sys.stderr)
    return EXIT_USAGE


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..cli import _parse_defines, _UsageError, emit_diagnostics
    from ..diagnostics import Reporter
    from ..pipeline import Options, choose_shader, front_end, lower_front, read_source
    from .images import evaluate_scene, write_image
    from .machine import EvalError

    try:
        defines = _parse_defines(args.define)
        params = _params(args.param)
    except (_UsageError, ValueError) as exc:
        return _usage(str(exc))
    if not 1 <= args.size <= 8192:
        return _usage(f"--size {args.size}: expected 1..8192")
    out = Path(args.output)
    if out.suffix.lower() not in (".exr", ".png"):
        return _usage(f"-o {args.output}: the image must be .exr or .png")
    options = Options(include_dirs=[Path(d) for d in args.include], defines=defines)
    rep = Reporter()
    src = read_source(args.file, rep)
    if src is None:
        emit_diagnostics(rep.items, None, "text")
        return EXIT_USAGE
    fe = front_end(src, options, rep)
    if fe.ok and fe.program is not None:
        from ..texfiles import resolve_textures

        resolve_textures(fe.program, src.name, (), rep)
    shaders = lower_front(fe, rep) if fe.ok and fe.checked is not None and \
        not rep.has_errors else []
    if not rep.has_errors and not shaders:
        rep.report("E0004")
    if rep.has_errors:
        emit_diagnostics(rep.items, fe.smap, "text")
        return EXIT_INPUT
    try:
        images = evaluate_scene(choose_shader(shaders, args.shader), args.scene, args.size,
                                lights=args.lights, params=params, reporter=rep,
                                dtype=np.float32 if args.float32 else np.float64)
    except EvalError:
        emit_diagnostics(rep.items, fe.smap, "text")
        io = any(d.code in ("E0001", "E0002", "E0005") for d in rep.errors)
        return EXIT_USAGE if io else EXIT_INPUT
    except ValueError as exc:  # a --param that does not fit the shader
        return _usage(str(exc))
    if rep.items:
        emit_diagnostics(rep.items, fe.smap, "text")
    try:
        write_image(out, images["Ci"])
    except (OSError, ValueError) as exc:
        rep2 = Reporter()
        rep2.report("E0002", path=str(out), reason=str(exc))
        emit_diagnostics(rep2.items, None, "text")
        return EXIT_USAGE
    return EXIT_OK
