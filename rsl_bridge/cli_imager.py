"""``rsl-bridge imager``: run an RSL imager shader over a rendered image.

    rsl-bridge imager SHADER.sl IN.exr -o OUT.exr|OUT.png [--shader NAME]
        [--param NAME=VALUE]... [-I DIR]... [-D NAME[=VAL]]... [--float32]

The reference evaluator runs the imager on every pixel of ``IN`` (a Cycles render's EXR:
its ``Combined`` pass, or any RGB/RGBA image OpenImageIO reads), with the globals of
``reference/imager.py`` (``P`` in raster space, ``Ci``, ``Oi``, ``alpha``), and writes
the new RGBA (``.exr`` float32 linear, ``.png`` 8-bit sRGB). Exit 0 on success (warnings
are printed), 1 for errors in the shader (diagnostics as rsl2osl prints them; E0009 when
the chosen shader is not an imager), 2 for usage and I/O errors (E0001 an unreadable
image, E0002 an unwritable output). The output file appears only when it is complete.
This process never imports bpy (it uses the PyPI OpenImageIO).
"""

from __future__ import annotations

import argparse
from pathlib import Path

EXIT_OK, EXIT_INPUT, EXIT_USAGE = 0, 1, 2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="SHADER.sl", help="the RSL source file")
    parser.add_argument("image", metavar="IN.exr", help="the image to process")
    parser.add_argument("-o", dest="output", required=True, metavar="OUT.exr|OUT.png",
                        help="the image to write")
    parser.add_argument("--shader", metavar="NAME",
                        help="which shader of the file (default: its first imager)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="set a shader parameter (a number, a string, or a JSON list "
                             "of 3 numbers)")
    parser.add_argument("-I", dest="include", action="append", default=[], metavar="DIR",
                        help="add DIR to the #include search path")
    parser.add_argument("-D", dest="define", action="append", default=[],
                        metavar="NAME[=VAL]", help="define a preprocessor macro")
    parser.add_argument("--float32", action="store_true",
                        help="compute in float32 (default: float64)")


def run(args: argparse.Namespace) -> int:
    from .cli import _parse_defines, _UsageError, emit_diagnostics
    from .diagnostics import Reporter
    from .pipeline import Options
    from .reference.cli import _params

    try:
        defines = _parse_defines(args.define)
        params = _params(args.param)
    except (_UsageError, ValueError) as exc:
        return _usage(str(exc))
    out = Path(args.output)
    if out.suffix.lower() not in (".exr", ".png"):
        return _usage(f"-o {args.output}: the image must be .exr or .png")
    options = Options(include_dirs=[Path(d) for d in args.include], defines=defines)
    rep = Reporter()
    shader, smap = _load_imager(args.file, options, args.shader, rep)
    if shader is None:
        emit_diagnostics(rep.items, smap, "text")
        return EXIT_USAGE if any(d.code == "E0001" for d in rep.errors) else EXIT_INPUT
    return _process(shader, smap, args, params, rep)


def _load_imager(path: str, options, name: str | None, rep):
    """(the imager shader, the source map), or (None, map) after reporting why not."""
    from .pipeline import choose_shader, front_end, lower_front, read_source

    src = read_source(path, rep)
    if src is None:
        return None, None
    fe = front_end(src, options, rep)
    shaders = lower_front(fe, rep) if fe.ok and fe.checked is not None else []
    if not rep.has_errors and not shaders:
        rep.report("E0004")
    if rep.has_errors:
        return None, fe.smap
    if name is None:
        shader = next((s for s in shaders if s.kind == "imager"), shaders[0])
    else:
        shader = choose_shader(shaders, name)
    if shader.kind != "imager":
        rep.report("E0009", shader=shader.name, kind=shader.kind, command="rsl-bridge imager",
                   expected="an imager shader")
        return None, fe.smap
    return shader, fe.smap


def _process(shader, smap, args: argparse.Namespace, params: dict, rep) -> int:
    import numpy as np

    from .cli import emit_diagnostics
    from .diagnostics import Reporter
    from .reference.imager import apply_imager, read_rgba, write_rgba
    from .reference.machine import EvalError

    try:
        rgba = read_rgba(args.image)
    except (OSError, ValueError) as exc:
        rep.report("E0001", path=str(args.image), reason=str(exc))
        emit_diagnostics(rep.items, None, "text")
        return EXIT_USAGE
    try:
        result = apply_imager(shader, rgba, params=params, reporter=rep,
                              dtype=np.float32 if args.float32 else np.float64)
    except EvalError:
        emit_diagnostics(rep.items, smap, "text")
        return EXIT_INPUT
    except ValueError as exc:  # a --param that does not fit the shader
        return _usage(str(exc))
    if rep.items:
        emit_diagnostics(rep.items, smap, "text")
    try:
        write_rgba(args.output, result)
    except (OSError, ValueError) as exc:
        rep2 = Reporter()
        rep2.report("E0002", path=str(args.output), reason=str(exc))
        emit_diagnostics(rep2.items, None, "text")
        return EXIT_USAGE
    return EXIT_OK


def _usage(message: str) -> int:
    import sys

    print(f"rsl-bridge imager: error[E0003]: {message}", file=sys.stderr)
    return EXIT_USAGE
