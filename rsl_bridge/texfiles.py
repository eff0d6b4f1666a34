"""Texture files named by a shader: found, checked and made absolute at translation time.

Contract
- :func:`resolve_textures` walks a checked program (the AST, before lowering) for the
  texture-map built-ins (``texture``, ``environment``) whose file
  name is a string literal (``"map.tx"`` or ``"map.tx"[1]``). Each name is looked up
  (:func:`find`): an absolute path as it is; a relative one in the folder of the .sl file,
  then in each texture search folder (``rsl2osl -T DIR``, ``Options.texture_dirs``), then
  in the folders of the ``RSL_TEXTURE_PATH`` environment variable. The literal is then
  replaced by the absolute path, so both back ends read the same file. A name that is
  not found, a folder, an empty file, a file that is not an image (by its first bytes)
  or a constant channel past the image's channels is error E4007 at the literal, with
  the paths tried and the search path; a cube-face environment map (its TIFF header
  says so) named by ``environment()`` is E4013: Cycles reads lat-long maps only, ``rsl-bridge maketx --envcube``
  converts one. A shader parameter passed straight as the name
  has its string default found the same way (made absolute when found; left as it is,
  without an error, when not: a socket may change it). Other names are left alone: the
  OSL back end checks them at render time (docs/design.md, "Textures"). A constant
  ``textureinfo()`` name, or the string default of a parameter passed straight as one,
  is made absolute when found and left as it is otherwise (the query answers 0 then, as
  in RenderMan).
- :func:`image_header` reads the channel count of PNG, JPEG, TIFF (``.tif``, ``.tx``,
  ``.tex``) and OpenEXR files from their headers; Radiance ``.hdr`` and BigTIFF by their
  signature, and other formats OpenImageIO reads (``.tga``, ``.bmp``, ...) by their
  suffix (:data:`OTHER_FORMATS`), with the channel count unknown. It imports
  neither bpy nor OpenImageIO (the translation path must not).
- It returns the texture files the program names (:class:`TextureUse`, once per name and
  parameter, in source order): the add-on lists them in its panel. ``remap`` (the
  add-on's Relink, ``Options.texture_map``) replaces a name as written by another before
  it is looked up.
- ``shadow()`` names a shadow map that Cycles has no use for (the OSL back end traces a
  ray instead); its name is not looked up.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path

from .diagnostics import Reporter
from .records import record
from .syntax import ast as A

TEXTURE_CALLS = ("texture", "environment")
#: other formats OpenImageIO reads, accepted by their suffix with the channels unknown
OTHER_FORMATS = frozenset((".tga", ".bmp", ".dds", ".psd", ".gif", ".webp", ".ptex", ".dpx",
                           ".cin", ".ico", ".sgi", ".rgb", ".pic", ".iff", ".pnm", ".ppm",
                           ".pgm", ".pbm", ".heic", ".avif", ".jp2", ".j2k", ".fits"))
ENV_VAR = "RSL_TEXTURE_PATH"
CUBE_FACE_FORMAT = b"CubeFace Environment"


class TextureFileError(Exception):
    """A texture file that cannot be used (the message says why)."""


@record(frozen=True)
class TextureUse:
    """A texture file a shader names: ``name`` as written (the key of ``remap``), ``path`` the
    usable file found (None: not found or not an image), ``param`` the shader parameter
    that passes it (None: a constant name in the code), ``call`` the built-in."""

    name: str
    path: str | None
    param: str | None
    call: str


@record(frozen=True)
class Header:
    format: str
    channels: int | None  # None: the format's header was not read
    cubeface: bool = False  # a TIFF saying it is a cube-face environment map


def search_path(base: Path | None, dirs: Sequence[Path]) -> list[Path]:
    """The folders a relative texture name is looked up in, in order."""
    env = [Path(p) for p in os.environ.get(ENV_VAR, "").split(os.pathsep) if p]
    return ([base] if base is not None else []) + list(dirs) + env


def find(name: str, folders: Sequence[Path]) -> tuple[Path | None, list[Path]]:
    """The file ``name`` refers to (None when none exists) and the paths tried."""
    p = Path(name).expanduser()
    tried = [p] if p.is_absolute() else [d / p for d in folders]
    for cand in tried:
        if cand.exists():
            return cand.resolve(), tried
    return None, tried


def image_header(path: Path) -> Header:
    """The format and channel count of an image file; TextureFileError when it is not
    one (a folder, an empty file, unknown first bytes, an unreadable file)."""
    if path.is_dir():
        raise TextureFileError("it is a folder, not an image file")
    try:
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except OSError as exc:
        raise TextureFileError(f"cannot read it: {exc.strerror or exc}") from None
    if not head:
        raise TextureFileError("the file is empty (0 bytes)")
    for magic, reader in _READERS:
        if head.startswith(magic):
            return reader(head)
    if path.suffix.lower() in OTHER_FORMATS:  # formats without a checked signature
        return Header(path.suffix.lower().lstrip("."), None)
    raise TextureFileError("it is not an image file OpenImageIO reads (unknown first bytes)")


def _png(head: bytes) -> Header:
    if len(head) < 26:
        raise TextureFileError("truncated PNG header")
    channels = {0: 1, 2: 3, 3: 3, 4: 2, 6: 4}.get(head[25])
    return Header("png", channels)


def _jpeg(head: bytes) -> Header:
    i = 2
    while i + 9 < len(head):
        if head[i] != 0xFF:
            break
        marker, size = head[i + 1], struct.unpack(">H", head[i + 2:i + 4])[0]
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            return Header("jpeg", head[i + 9])
        i += 2 + size
    return Header("jpeg", None)


def _tiff(head: bytes) -> Header:
    end = "<" if head[:2] == b"II" else ">"
    try:
        (ifd,) = struct.unpack(end + "I", head[4:8])
        (count,) = struct.unpack(end + "H", head[ifd:ifd + 2])
        for k in range(count):
            tag, typ, _, value = struct.unpack(end + "HHI4s", head[ifd + 2 + 12 * k:
                                                                    ifd + 14 + 12 * k])
            if tag == 277:  # SamplesPerPixel
                return Header("tiff", struct.unpack(end + "H", value[:2])[0], _cube(head))
    except struct.error:
        raise TextureFileError("truncated TIFF header") from None
    return Header("tiff", 1, _cube(head))  # the TIFF default


def _cube(head: bytes) -> bool:
    """The texture-format tag's value of OpenImageIO's maketx and PRMan's txmake (in the
    header, read with the first bytes)."""
    return CUBE_FACE_FORMAT in head


def _exr(head: bytes) -> Header:
    at = head.find(b"channels\0chlist\0")
    if at < 0:
        return Header("exr", None)
    i = at + len(b"channels\0chlist\0") + 4
    n = 0
    while i < len(head) and head[i] != 0:
        i = head.index(b"\0", i) + 1 + 16  # name, then type, pLinear, reserved, sampling
        n += 1
    return Header("exr", n)


_READERS = (
    (b"\x89PNG\r\n\x1a\n", _png),
    (b"\xff\xd8\xff", _jpeg),
    (b"II*\0", _tiff),
    (b"MM\0*", _tiff),
    (b"II+\0", lambda h: Header("tiff", None)),  # BigTIFF: the header is not read
    (b"MM\0+", lambda h: Header("tiff", None)),
    (b"v/1\x01", _exr),
    (b"#?RADIANCE", lambda h: Header("hdr", 3)),
    (b"#?RGBE", lambda h: Header("hdr", 3)),
)


def resolve_textures(program: A.Program, source_name: str | None,
                     texture_dirs: Sequence[Path], reporter: Reporter,
                     remap: Mapping[str, str] | None = None,
                     text: str | None = None) -> list[TextureUse]:
    """Find the constant texture names of ``program``; see the module doc. ``text``, the
    preprocessed source the program was parsed from, lets a program that names no
    texture call (most) skip the walk over its tree."""
    if text is not None and not any(name in text for name in (*TEXTURE_CALLS, "textureinfo")):
        return []
    base = Path(source_name).resolve().parent if source_name and source_name != "<string>" \
        else Path.cwd()
    folders = search_path(base, [Path(d) for d in texture_dirs])
    remap = remap or {}
    defaults = _param_defaults(program)
    uses: dict[tuple[str, str | None], TextureUse] = {}
    for node in A.walk(program):
        if isinstance(node, A.Call) and node.name == "textureinfo" and node.args:
            name_arg = node.args[0]
            if isinstance(name_arg, A.Name) and id(name_arg.sym) in defaults:
                name_arg = defaults[id(name_arg.sym)][1]  # a parameter's default
            if isinstance(name_arg, A.StringLit):
                _resolve_default(name_arg, folders, remap)  # not found: its answer is 0
            continue
        if not isinstance(node, A.Call) or node.name not in TEXTURE_CALLS or not node.args:
            continue
        arg, channel = node.args[0], None
        if isinstance(arg, A.Index):
            arg, channel = arg.base, arg.index
        if isinstance(arg, A.StringLit):
            name = arg.value
            found = _resolve(arg, channel, folders, reporter, remap,
                             node.name == "environment")
            uses.setdefault((name, None), TextureUse(name, found, None, node.name))
        elif isinstance(arg, A.Name) and id(arg.sym) in defaults:
            param, lit = defaults[id(arg.sym)]
            if not lit.value:
                continue
            name = lit.value
            found = _resolve_default(lit, folders, remap)
            uses.setdefault((name, param), TextureUse(name, found, param, node.name))
    return list(uses.values())


def _param_defaults(program: A.Program) -> dict[int, tuple[str, A.StringLit]]:
    """(name, string-literal default) of the shaders' parameters, by their symbol."""
    out: dict[int, tuple[str, A.StringLit]] = {}
    for item in program.items:
        if isinstance(item, A.ShaderDef):
            for vd in item.params:
                for d in vd.declarators:
                    if isinstance(d.init, A.StringLit) and d.sym is not None:
                        out[id(d.sym)] = (d.name, d.init)
    return out


def _resolve_default(lit: A.StringLit, folders: list[Path],
                     remap: Mapping[str, str]) -> str | None:
    """A shader parameter's default file name, found as a constant name is; one that is
    not found (or empty) stays as it is: a socket may change it, so the render checks.
    Returns the file found, or None."""
    if not lit.value:
        return None
    path, _ = find(remap.get(lit.value, lit.value), folders)
    if path is None:
        return None
    try:
        image_header(path)
    except TextureFileError:
        return None
    lit.value = str(path)
    return lit.value


def _resolve(lit: A.StringLit, channel: A.Expr | None, folders: list[Path],
             reporter: Reporter, remap: Mapping[str, str], env: bool = False) -> str | None:
    name = lit.value
    path, tried = find(remap.get(name, name), folders)
    search = os.pathsep.join(str(f) for f in folders) or "(none)"
    where = ", ".join(str(t) for t in tried) or name
    if path is None:
        reporter.report("E4007", lit.span, name=name, reason="no such file",
                        tried=where, search=search)
        return None
    try:
        header = image_header(path)
    except TextureFileError as exc:
        reporter.report("E4007", lit.span, name=name, reason=str(exc), tried=str(path),
                        search=search)
        return None
    if header.cubeface and env:
        reporter.report("E4013", lit.span, name=name, path=str(path))
        return None
    k = _constant(channel)
    if k is not None and header.channels is not None and k >= header.channels:
        reporter.report("E4007", lit.span, name=name,
                        reason=f"channel {k} is past its {header.channels} channel(s)",
                        tried=str(path), search=search)
        return None
    lit.value = str(path)
    return lit.value


def _constant(e: A.Expr | None) -> int | None:
    if isinstance(e, A.FloatLit):
        return int(e.value)
    return None
