"""Command-line tools: ``rsl2osl`` (translation only, no Blender) and ``rsl-bridge``.

Contract (docs/design.md)::

    rsl2osl [-I DIR]... [-D NAME[=VAL]]... [-o OUT|-] [--mode exact|physical]
            [--lights RIG.toml] [--atmosphere VOLUME.sl] [--check] [--compile]
            [--diagnostics text|json] FILE.sl
    exit 0 success (warnings allowed) | 1 errors in the input | 2 usage or I/O error

No input gives a Python traceback or a partial output file: output is written to a
temporary file beside the target and renamed into place only when translation succeeded.
The translation path imports neither bpy nor OpenImageIO (``--compile`` runs Cycles' OSL
compiler in a child process).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from .diagnostics import Diagnostic, Reporter
from .diagnostics.render import render_all_text, render_json
from .kinds import DEFAULT_MODE, MODES
from .source import SourceMap

EXIT_OK, EXIT_INPUT, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


class _UsageError(Exception):
    pass


class _ArgParser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse exits 2 with its own text otherwise
        raise _UsageError(message)


def _rsl2osl_parser() -> argparse.ArgumentParser:
    p = _ArgParser(prog="rsl2osl", description="Translate a RenderMan shader (.sl) to OSL "
                   "for Blender's Cycles.")
    p.add_argument("file", metavar="FILE.sl", help="the RSL source file")
    p.add_argument("-I", dest="include", action="append", default=[], metavar="DIR",
                   help="add DIR to the #include search path")
    p.add_argument("-D", dest="define", action="append", default=[], metavar="NAME[=VAL]",
                   help="define a preprocessor macro")
    p.add_argument("-o", dest="output", metavar="OUT|-",
                   help="output file ('-' for stdout; default: <shader name>.osl)")
    p.add_argument("--mode", choices=MODES, default=DEFAULT_MODE,
                   help="lighting mode (default: exact)")
    p.add_argument("--lights", metavar="RIG.toml", help="the light rig (default: built-in)")
    p.add_argument("--atmosphere", metavar="VOLUME.sl",
                   help="apply this volume shader to the surface's colour (exact mode)")
    p.add_argument("--check", action="store_true",
                   help="preprocess, parse and check only; write nothing")
    p.add_argument("--compile", action="store_true",
                   help="also compile the OSL with Cycles' OSL compiler (needs bpy)")
    p.add_argument("--diagnostics", choices=("text", "json"), default="text",
                   help="diagnostic format on stderr (default: text)")
    return p


def _parse_defines(items: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        name, _, value = item.partition("=")
        if not name.isidentifier():
            raise _UsageError(f"-D {item}: '{name}' is not a macro name")
        out[name] = value if "=" in item else "1"
    return out


def emit_diagnostics(diags: list[Diagnostic], smap: SourceMap | None, fmt: str) -> None:
    if fmt == "json":
        print(render_json(diags, smap), file=sys.stderr)
    elif diags:
        print(render_all_text(diags, smap), file=sys.stderr)


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file, so a failure leaves no partial file."""
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run_rsl2osl(argv: list[str]) -> int:
    from . import api  # the translation pipeline (no bpy)

    parser = _rsl2osl_parser()
    try:
        args = parser.parse_args(argv)
        defines = _parse_defines(args.define)
    except _UsageError as exc:
        print(f"rsl2osl: error[E0003]: {exc}\n{parser.format_usage().rstrip()}",
              file=sys.stderr)
        return EXIT_USAGE
    options = api.Options(include_dirs=[Path(d) for d in args.include], defines=defines,
                          mode=args.mode, atmosphere=args.atmosphere)
    if args.check:
        fe = api.check_file(args.file, options)
        emit_diagnostics(fe.diagnostics, fe.smap, args.diagnostics)
        return _status(fe.diagnostics)
    result = api.translate_file(args.file, options, lights=args.lights)
    if result.osl is None or not result.ok:
        emit_diagnostics(result.diagnostics, result.smap, args.diagnostics)
        return _status(result.diagnostics)
    if args.compile:
        comp = api.compile_osl(result)
        if not comp.ok:
            emit_diagnostics(result.diagnostics + comp.diagnostics, result.smap,
                             args.diagnostics)
            return EXIT_INPUT if comp.diagnostics else EXIT_USAGE
    emit_diagnostics(result.diagnostics, result.smap, args.diagnostics)
    return _write_output(result, args.output)


def _status(diags: list[Diagnostic]) -> int:
    if any(d.code in ("E0001", "E0002", "E0005") for d in diags):
        return EXIT_USAGE
    return EXIT_INPUT if any(d.is_error for d in diags) else EXIT_OK


def _write_output(result, output: str | None) -> int:
    if output == "-":
        sys.stdout.write(result.osl)
        return EXIT_OK
    path = Path(output) if output else Path(f"{result.shader_name}.osl")
    try:
        write_atomically(path, result.osl)
    except OSError as exc:
        rep = Reporter()
        rep.report("E0002", path=str(path), reason=exc.strerror or str(exc))
        emit_diagnostics(rep.items, None, "text")
        return EXIT_USAGE
    return EXIT_OK


def guarded(fn, argv: list[str] | None, prog: str) -> int:
    try:
        return fn(sys.argv[1:] if argv is None else argv)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # a bug of ours: say so, without a traceback
        print(f"{prog}: internal error (a bug in rsl_bridge, please report it): "
              f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_INTERNAL


def rsl2osl_main(argv: list[str] | None = None) -> int:
    return guarded(run_rsl2osl, argv, "rsl2osl")


def console_rsl2osl() -> None:  # pragma: no cover - entry point
    sys.exit(rsl2osl_main())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(rsl2osl_main())


def add_arguments(p) -> None:
    """``rsl-bridge translate`` takes rsl2osl's arguments (see ``rsl2osl --help``)."""
    p.add_argument("args", nargs="*", help="rsl2osl's arguments")


def run(args) -> int:
    return run_rsl2osl(list(args.args))
