"""Command-line tools: ``rsl2osl`` (translation only, no Blender) and ``rsl-bridge``.

Contract (docs/design.md)::

    rsl2osl [-I DIR]... [-T DIR]... [-D NAME[=VAL]]... [-o OUT|-] [--mode exact|physical]
            [--lights RIG.toml] [--atmosphere VOLUME.sl] [--interior VOLUME.sl]
            [--displacement DISP.sl]
            [--coshader NAME=FILE.sl]... [--profile NAME] [--check]
            [--compile] [--diagnostics text|json] [--max-errors N]
            [--max-input-size BYTES] FILE.sl
    exit 0 success (warnings allowed) | 1 errors in the input | 2 usage or I/O error
         3 a bug in rsl_bridge (an internal error)

No input gives a Python traceback or a partial output file: a regular output file is
written to a temporary file beside the target and renamed into place only when
translation succeeded (a symbolic link keeps pointing at its target, which is written;
a device such as /dev/null is written directly, never replaced). Inputs that are not
regular files or are over the size limit are refused (E0001, E0005); at most
``--max-errors`` errors (and as many warnings) are printed, then E0007 (W0001).
The translation path imports neither bpy nor OpenImageIO (``--compile`` runs Cycles' OSL
compiler in a child process). A run pauses Python's cyclic garbage collector (start-up
time; it is resumed after the run, for callers in the same process), and the process's
exit skips the final collections (``gc.freeze`` at exit).
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import contextvars
import gc
import os
import stat
import sys
import threading
from pathlib import Path

from .diagnostics import Diagnostic, Reporter
from .kinds import DEFAULT_MODE, MODES
from .profiles import DEFAULT_PROFILE, PROFILES
from .source import (
    DEFAULT_MAX_INPUT_SIZE,
    MAX_INPUT_SIZE_ENV,
    SourceMap,
    input_size_limit,
)

EXIT_OK, EXIT_INPUT, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3
DEFAULT_MAX_ERRORS = 20  # as clang's -ferror-limit
# Translation runs on a thread with this much stack and this recursion limit: the parser
# bounds the tree depth (syntax.parser.MAX_TREE_DEPTH), these leave a wide margin above it.
_DEEP_STACK_BYTES = 256 * 1024 * 1024
_DEEP_RECURSION_LIMIT = 20000


class _UsageError(Exception):
    pass


def _terminal_columns() -> int:
    """What ``shutil.get_terminal_size`` says, without importing shutil (and with it the
    compression modules) at every start."""
    try:
        columns = int(os.environ.get("COLUMNS", "0"))
    except ValueError:
        columns = 0
    if columns <= 0:
        try:
            columns = os.get_terminal_size(sys.__stdout__.fileno()).columns
        except (AttributeError, ValueError, OSError):
            columns = 0
    return columns or 80


class _HelpFormatter(argparse.HelpFormatter):
    def __init__(self, prog: str, indent_increment: int = 2, max_help_position: int = 24,
                 width: int | None = None) -> None:
        super().__init__(prog, indent_increment, max_help_position,
                         _terminal_columns() - 2 if width is None else width)


class _ArgParser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # argparse exits 2 with its own text otherwise
        raise _UsageError(message)


def _rsl2osl_parser() -> argparse.ArgumentParser:
    p = _ArgParser(prog="rsl2osl", description="Translate a RenderMan shader (.sl) to OSL "
                   "for Blender's Cycles.")
    p.add_argument("file", metavar="FILE.sl", help="the RSL source file")
    p.add_argument("-I", dest="include", action="append", default=[], metavar="DIR",
                   help="add DIR to the #include search path")
    p.add_argument("-T", dest="texture_dirs", action="append", default=[], metavar="DIR",
                   help="look for relative texture names here too (after the .sl's folder)")
    p.add_argument("-D", dest="define", action="append", default=[], metavar="NAME[=VAL]",
                   help="define a preprocessor macro")
    p.add_argument("-o", dest="output", metavar="OUT|-",
                   help="output file ('-' for stdout; default: <shader name>.osl)")
    p.add_argument("--mode", choices=MODES, default=DEFAULT_MODE,
                   help="lighting mode (default: exact)")
    p.add_argument("--lights", metavar="RIG.toml", help="the light rig (default: built-in)")
    p.add_argument("--profile", choices=sorted(PROFILES), default=DEFAULT_PROFILE,
                   help="the renderer the shader was tuned on (default: rispec; see "
                        "docs/compat.md)")
    p.add_argument("--atmosphere", metavar="VOLUME.sl",
                   help="apply this volume shader to the surface's colour along the eye ray "
                        "(physical mode: fog and marched volumes become Cycles media, "
                        "volumes affine in Ci a camera-ray blend in the closure)")
    p.add_argument("--interior", metavar="VOLUME.sl",
                   help="the volume inside the shaded closed object: opposite() reads its "
                        "parameters; physical mode renders a fog or marched volume as the "
                        "material's Volume (rsl-bridge render; rsl2osl writes the surface)")
    p.add_argument("--displacement", metavar="DISPLACEMENT.sl",
                   help="the material's displacement shader: run before the surface "
                        "(exact mode); the surface's displacement() reads it")
    p.add_argument("--coshader", action="append", default=[], metavar="NAME=FILE.sl",
                   help="a co-shader present under handle NAME (getshader(\"NAME\")); "
                        "repeatable")
    p.add_argument("--check", action="store_true",
                   help="preprocess, parse and check only; write nothing")
    p.add_argument("--compile", action="store_true",
                   help="also compile the OSL with Cycles' OSL compiler (needs bpy)")
    p.add_argument("--diagnostics", choices=("text", "json"), default="text",
                   help="diagnostic format on stderr (default: text)")
    p.add_argument("--max-errors", type=_count, default=DEFAULT_MAX_ERRORS, metavar="N",
                   help=f"stop after N errors, show N warnings (default: {DEFAULT_MAX_ERRORS}; "
                   "0: no limit)")
    p.add_argument("--max-input-size", type=_count, default=None, metavar="BYTES",
                   help="refuse input files larger than BYTES (default: "
                   f"${MAX_INPUT_SIZE_ENV}, else {DEFAULT_MAX_INPUT_SIZE})")
    return p


def _count(text: str) -> int:
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got '{text}'")
    return int(text)


def _parse_defines(items: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        name, _, value = item.partition("=")
        if not name.isidentifier():
            raise _UsageError(f"-D {item}: '{name}' is not a macro name")
        out[name] = value if "=" in item else "1"
    return out


def parse_coshaders(items: list[str]) -> dict[str, str]:
    """``--coshader NAME=FILE.sl`` items as handle -> file (a _UsageError when malformed)."""
    out: dict[str, str] = {}
    for item in items:
        name, eq, path = item.partition("=")
        if not eq or not name or not path:
            raise _UsageError(f"--coshader {item}: expected NAME=FILE.sl")
        if name in out:
            raise _UsageError(f"--coshader {item}: handle '{name}' is named twice")
        out[name] = path
    return out


def cap_errors(diags: list[Diagnostic], max_errors: int) -> list[Diagnostic]:
    """The diagnostics up to the ``max_errors``-th error, then E0007 saying how many more
    errors there were; warnings past the first ``max_errors`` are counted in a final
    W0001 instead of shown (0: no limit)."""
    if max_errors <= 0:
        return diags
    out: list[Diagnostic] = []
    errors = warnings = hidden = 0
    for i, diag in enumerate(diags):
        if diag.is_error:
            if errors == max_errors:
                rest = sum(1 for d in diags[i:] if d.is_error)
                out.append(Diagnostic("E0007", {"count": rest}))
                break
            errors += 1
        elif warnings == max_errors:
            hidden += 1
            continue
        else:
            warnings += 1
        out.append(diag)
    if hidden:
        out.append(Diagnostic("W0001", {"count": hidden}))
    return out


def emit_diagnostics(diags: list[Diagnostic], smap: SourceMap | None, fmt: str,
                     max_errors: int = DEFAULT_MAX_ERRORS) -> None:
    diags = cap_errors(diags, max_errors)
    if not diags and fmt != "json":
        return
    from .diagnostics.render import render_all_text, render_json

    if fmt == "json":
        print(render_json(diags, smap), file=sys.stderr)
    elif diags:
        print(render_all_text(diags, smap), file=sys.stderr)


def write_output(path: Path, text: str) -> None:
    """Write ``text`` to ``path``. A regular file (or a new one) is written atomically; a
    symbolic link stays a link and its target is written (atomically when it is, or will
    be, a regular file); anything else (a device such as /dev/null, a FIFO) is written
    directly, never replaced. Raises OSError."""
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(21, "Is a directory", str(path))
    if st is not None and not stat.S_ISREG(st.st_mode):
        with open(target, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        return
    write_atomically(target, text, None if st is None else stat.S_IMODE(st.st_mode))


def write_atomically(path: Path, text: str, mode: int | None = None) -> None:
    """Write ``text`` to the regular file ``path`` via a temporary file renamed into place,
    so a failure leaves no partial file. The file gets ``mode`` (an existing file's), or
    for a new file the permissions ``open()`` would give it (0666 less the umask)."""
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp = _new_temp_file(folder, path.name)
    try:
        os.fchmod(fd, _new_file_mode() if mode is None else mode)
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _new_temp_file(folder: Path, name: str) -> tuple[int, str]:
    """(fd, path) of a new file ``.NAME.RANDOM`` in ``folder``, made as ``tempfile.mkstemp``
    makes one (mode 0600, never an existing file); tempfile itself costs start-up time."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for _ in range(100):
        tmp = os.path.join(folder, f".{name}.{os.urandom(6).hex()}")
        try:
            return os.open(tmp, flags, 0o600), tmp
        except FileExistsError:
            continue
    raise FileExistsError(17, "No usable temporary file name", str(folder))


def _new_file_mode() -> int:
    umask = os.umask(0o022)  # the only way to read it; set back at once
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def _no_cyclic_gc():
    """The cyclic garbage collector paused for one run (and resumed as it was): a
    translation's objects live until it ends, so the collections that importing the
    pipeline and translating would trigger free nothing and cost start-up time
    (bench/translate_speed.py, cold start)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def run_rsl2osl(argv: list[str]) -> int:
    with _no_cyclic_gc():
        return _run_rsl2osl(argv)


def _run_rsl2osl(argv: list[str]) -> int:
    from . import api  # the translation pipeline (no bpy)

    parser = _rsl2osl_parser()
    try:
        args = parser.parse_args(argv)
        defines = _parse_defines(args.define)
        coshaders = parse_coshaders(args.coshader)
    except _UsageError as exc:
        print(f"rsl2osl: error[E0003]: {exc}\n{parser.format_usage().rstrip()}",
              file=sys.stderr)
        return EXIT_USAGE
    options = api.Options(include_dirs=[Path(d) for d in args.include], defines=defines,
                          mode=args.mode, profile=args.profile,
                          texture_dirs=[Path(d) for d in args.texture_dirs],
                          atmosphere=args.atmosphere, displacement=args.displacement,
                          interior=args.interior,
                          coshaders=coshaders)

    def emit(diags: list[Diagnostic], smap: SourceMap | None) -> None:
        emit_diagnostics(diags, smap, args.diagnostics, args.max_errors)

    try:
        with input_size_limit(args.max_input_size):
            if args.check:
                fe = run_deep(api.check_file, args.file, options)
                emit(fe.diagnostics, fe.smap)
                return _status(fe.diagnostics)
            result = run_deep(api.translate_file, args.file, options, lights=args.lights)
    except RecursionError:  # the parser's depth bound should make this unreachable
        rep = Reporter()
        rep.report("E0006", path=args.file)
        emit(rep.items, None)
        return EXIT_INPUT
    if result.osl is None or not result.ok:
        emit(result.diagnostics, result.smap)
        return _status(result.diagnostics)
    if args.compile:
        comp = api.compile_osl(result)
        if not comp.ok:
            emit(result.diagnostics + comp.diagnostics, result.smap)
            return EXIT_INPUT if comp.diagnostics else EXIT_USAGE
    emit(result.diagnostics, result.smap)
    return _write_output(result, args.output)


def run_deep(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` on a thread with a large stack and a raised recursion limit
    (the translation stages recurse over the syntax tree); its exception is re-raised."""
    box: dict[str, object] = {}
    context = contextvars.copy_context()  # (input_size_limit is a context variable)

    def target() -> None:
        try:
            box["value"] = context.run(fn, *args, **kwargs)
        except BaseException as exc:  # handed to the caller's thread
            box["error"] = exc

    old_limit = sys.getrecursionlimit()
    old_stack = threading.stack_size()
    worker = threading.Thread(target=target, name="rsl_bridge-translate", daemon=True)
    try:
        threading.stack_size(_DEEP_STACK_BYTES)
        sys.setrecursionlimit(max(old_limit, _DEEP_RECURSION_LIMIT))
        try:
            worker.start()
        except RuntimeError:  # no memory for the thread's stack
            started = False
        else:
            started = True
            worker.join()
    finally:
        threading.stack_size(old_stack)
        sys.setrecursionlimit(old_limit)
    if not started:  # run here instead: the parser's depth bound keeps this safe
        return fn(*args, **kwargs)
    if "error" in box:
        raise box["error"]  # type: ignore[misc]
    return box["value"]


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
        write_output(path, result.osl)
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
    except MemoryError:  # a resource limit (ulimit -v, a container), not a bug
        rep = Reporter()
        rep.report("E0008")
        emit_diagnostics(rep.items, None, "text")
        return EXIT_USAGE
    except Exception as exc:  # a bug of ours: say so, without a traceback
        print(f"{prog}: internal error (a bug in rsl_bridge, please report it): "
              f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_INTERNAL


def _no_collection_at_exit() -> None:
    """Let the interpreter's exit skip its garbage collections (``gc.freeze`` at exit,
    registered once per process): the objects left are freed with the process either
    way, and the collections over the pipeline's modules and tables cost an ``rsl2osl``
    run ~7 ms CPU (bench/translate_speed.py, cold start). It only acts at exit, so a
    long-lived caller collects as usual until then."""
    global _EXIT_FREEZE_REGISTERED
    if not _EXIT_FREEZE_REGISTERED:
        atexit.register(gc.freeze)
        _EXIT_FREEZE_REGISTERED = True


_EXIT_FREEZE_REGISTERED = False


def rsl2osl_main(argv: list[str] | None = None) -> int:
    _no_collection_at_exit()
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
