"""``rsl-bridge maketx``: build a tiled, MIP-mapped texture (``.tx``) with OpenImageIO's
``maketx``, the files Cycles' OSL texture system filters best (RenderMan's ``txmake``).

    rsl-bridge maketx IMAGE [-o OUT.tx] [--envlatl] [--wrap black|clamp|periodic|mirror]
    rsl-bridge maketx --envcube PX NX PY NY PZ NZ -o OUT.tx [--fov 90]

- ``maketx`` is looked for beside the running Python (the ``[images]`` extra installs it
  with the OpenImageIO wheel), then on ``PATH``.
- The output (default: IMAGE with the suffix ``.tx``) is written to a temporary file in
  its folder and renamed when ``maketx`` succeeds: never a partial file.
- ``--envcube``: RenderMan's cube-face environment (RISpec's MakeCubeFaceEnvironment:
  the six views along +x, -x, +y, -y, +z, -z, each ``--fov`` degrees wide) resampled into
  a lat-long map (``cubemap.py``: the axes, and why: Cycles reads lat-long maps only),
  then made a MIP-mapped lat-long ``.tx`` as ``--envlatl`` does. The faces are read with
  OpenImageIO (the ``[images]`` extra) and must be square, of one size and channel count.
- Exit codes: 0 done; 1 an input is not an image ``maketx`` (or OpenImageIO) can read
  (its message is shown), or cube faces that do not fit together; 2 a file that cannot be
  read or written, a usage error, or ``maketx`` not installed.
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
    p.add_argument("image", metavar="IMAGE", nargs="?",
                   help="the source image (.png, .tif, .exr, .jpg)")
    p.add_argument("-o", dest="output", metavar="OUT.tx", help="default: IMAGE.tx")
    p.add_argument("--envlatl", action="store_true", help="a lat-long environment map")
    p.add_argument("--envcube", nargs=6, metavar=("PX", "NX", "PY", "NY", "PZ", "NZ"),
                   help="a cube-face environment from six faces, made a lat-long map")
    p.add_argument("--fov", type=float, default=90.0,
                   help="the cube faces' field of view in degrees (default 90)")
    p.add_argument("--wrap", choices=WRAPS, default="black", help="wrap mode (default black)")


def find_maketx() -> str | None:
    beside = Path(sys.executable).parent / "maketx"
    return str(beside) if beside.exists() else shutil.which("maketx")


def _usage(args) -> str | None:
    if args.envcube and args.image:
        return "give either IMAGE or --envcube PX NX PY NY PZ NZ, not both"
    if not args.envcube and not args.image:
        return "give IMAGE (or --envcube PX NX PY NY PZ NZ)"
    if args.envcube and not args.output:
        return "--envcube needs -o OUT.tx"
    if args.envcube and not 0 < args.fov < 180:
        return f"--fov {args.fov:g}: the field of view must be between 0 and 180 degrees"
    return None


def run(args) -> int:
    from .cli import EXIT_OK, EXIT_USAGE, emit_diagnostics

    rep = Reporter()
    usage = _usage(args)
    sources = [Path(f) for f in args.envcube] if args.envcube else [Path(args.image or "")]
    out = Path(args.output) if args.output else sources[0].with_suffix(".tx")
    exe = find_maketx()
    if usage:
        rep.report("E0003", message=usage)
    for src in sources if not usage else ():
        if not src.is_file():
            rep.report("E0001", path=str(src), reason="no such file" if not src.exists()
                       else "not a file")
    if not rep.items and exe is None:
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
    try:
        code = _make(args, exe, sources, tmp, rep)
    finally:
        if os.path.exists(tmp) and (rep.items or not os.path.getsize(tmp)):
            os.unlink(tmp)
    if code != EXIT_OK:
        emit_diagnostics(rep.items, None, "text")
        return code
    os.replace(tmp, out)
    print(out)
    return EXIT_OK


def _maketx(exe: str, src: str, tmp: str, wrap: str, envlatl: bool,
            rep: Reporter, shown: str) -> bool:
    cmd = [exe, "--wrap", wrap, *(["--envlatl"] if envlatl else []), "-o", tmp, src]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode == 0:
        return True
    reason = (proc.stderr or proc.stdout).strip().splitlines()
    rep.report("E0001", path=shown, reason=reason[-1] if reason else "maketx failed")
    return False


def _make(args, exe: str, sources: list[Path], tmp: str, rep: Reporter) -> int:
    from .cli import EXIT_INPUT, EXIT_OK

    if not args.envcube:
        ok = _maketx(exe, str(sources[0]), tmp, args.wrap, args.envlatl, rep, str(sources[0]))
        return EXIT_OK if ok else EXIT_INPUT
    latl = _cube_latlong(sources, args.fov, rep)
    if latl is None:
        return EXIT_INPUT
    fd, exr = tempfile.mkstemp(suffix=".exr", dir=Path(tmp).parent)
    os.close(fd)
    try:
        _write_exr(exr, latl)
        ok = _maketx(exe, exr, tmp, "periodic,clamp", True, rep, str(sources[0]))
    finally:
        os.unlink(exr)
    return EXIT_OK if ok else EXIT_INPUT


def _cube_latlong(sources: list[Path], fov: float, rep: Reporter):
    """The lat-long map of the six faces (cubemap.to_latlong), or None after reporting."""
    from . import cubemap

    try:
        import OpenImageIO as oiio
    except ImportError as exc:  # pragma: no cover - the [images] extra is missing
        rep.report("E0003", message=f"--envcube needs OpenImageIO ({exc})")
        return None
    faces = {}
    for name, src in zip(cubemap.FACES, sources, strict=True):
        buf = oiio.ImageBuf(str(src))
        pixels = buf.get_pixels(oiio.FLOAT) if not buf.has_error else None
        if pixels is None or buf.has_error:
            rep.report("E0001", path=str(src), reason=buf.geterror() or "not an image")
            return None
        faces[name] = pixels.reshape(buf.spec().height, buf.spec().width, -1)
    problem = cubemap.check_faces(faces)
    if problem:
        rep.report("E0001", path=str(sources[0]), reason=problem)
        return None
    return cubemap.to_latlong(faces, fov)


def _write_exr(path: str, pixels) -> None:
    import numpy as np
    import OpenImageIO as oiio

    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, oiio.FLOAT)
    spec.attribute("oiio:updirection", "y")
    out = oiio.ImageOutput.create(path)
    if out is None or not out.open(path, spec):
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    out.write_image(np.ascontiguousarray(pixels, np.float32))
    out.close()
