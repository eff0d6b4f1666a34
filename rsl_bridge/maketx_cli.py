"""``rsl-bridge maketx``: build a tiled, MIP-mapped texture (``.tx``) with OpenImageIO's
``maketx``, the files Cycles' OSL texture system filters best (RenderMan's ``txmake``).

    rsl-bridge maketx IMAGE [-o OUT.tx] [--envlatl] [--wrap black|clamp|periodic|mirror]

- ``maketx`` is looked for beside the running Python (the ``[images]`` extra installs it
  with the OpenImageIO wheel), then on ``PATH``.
- The output (default: IMAGE with the suffix ``.tx``) is written to a temporary file in
  its folder and renamed when ``maketx`` succeeds: never a partial file.
- Exit codes: 0 done; 1 the input is not an image ``maketx`` can read (its message is
  shown); 2 a file that cannot be read or written, or ``maketx`` not installed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from .diagnostics import Reporter

WRAPS = ("black", "clamp", "periodic", "mirror")


def add_arguments(p) -> None:
    p.add_argument("image", metavar="IMAGE", help="the source image (.png, .tif, .exr, .jpg)")
    p.add_argument("-o", dest="output", metavar="OUT.tx", help="default: IMAGE.tx")
    p.add_argument("--envlatl", action="store_true", help="a lat-long environment map")
    p.add_argument("--wrap", choices=WRAPS, default="black", help="wrap mode (default black)")


def find_maketx() -> str | None:
    beside = Path(sys.executable).parent / "maketx"
    return str(beside) if beside.exists() else shutil.which("maketx")


def run(args) -> int:
    from .cli import EXIT_INPUT, EXIT_OK, EXIT_USAGE, emit_diagnostics

    rep = Reporter()
    src = Path(args.image)
    out = Path(args.output) if args.output else src.with_suffix(".tx")
    exe = find_maketx()
    if not src.is_file():
        rep.report("E0001", path=str(src), reason="no such file" if not src.exists()
                   else "not a file")
    elif exe is None:
        rep.report("E0003", message="maketx not found: install OpenImageIO "
                   "(pip install 'rsl_bridge[images]')")
    if rep.items:
        emit_diagnostics(rep.items, None, "text")
        return EXIT_USAGE
    try:
        fd, tmp = tempfile.mkstemp(suffix=out.suffix or ".tx", dir=out.parent or ".")
        os.close(fd)
    except OSError as exc:
        rep.report("E0002", path=str(out), reason=exc.strerror or str(exc))
        emit_diagnostics(rep.items, None, "text")
        return EXIT_USAGE
    cmd = [exe, "--wrap", args.wrap, *(["--envlatl"] if args.envlatl else []), "-o", tmp,
           str(src)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        os.unlink(tmp)
        reason = (proc.stderr or proc.stdout).strip().splitlines()
        rep.report("E0001", path=str(src), reason=reason[-1] if reason else "maketx failed")
        emit_diagnostics(rep.items, None, "text")
        return EXIT_INPUT
    os.replace(tmp, out)
    print(out)
    return EXIT_OK
