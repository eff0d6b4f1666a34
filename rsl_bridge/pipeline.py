"""The front of the pipeline as a list of stages (docs/design.md): each stage reads the
previous stage's result; the driver stops before the next stage once one has reported
an error.

    read -> preprocess -> lex -> parse -> check -> lower      (-> a back end)

Also what both back ends take from here, so neither depends on the other: the checked
RSL definitions of built-ins (``ir/stdlib.sl``, given to lowering), the standard light
shaders (``ir/stdlights.sl``), light shaders from files, a rig bound to its light
shaders, the choice of a file's main shader and the loading of rig files.

This module imports neither bpy nor OpenImageIO, nor any back end.
"""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable, Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any, TypeVar

from .diagnostics import Diagnostic, Reporter
from .ir import lights as IL
from .ir import nodes as N
from .ir.lower import Definitions, lower
from .ir.passing import answer_messages
from .kinds import DEFAULT_MODE, KIND_PRIORITY
from .preprocess import PreprocessResult, preprocess
from .profiles import DEFAULT_PROFILE
from .records import field, record, replace
from .rig import Light, Rig, RigError, default_rig
from .sema.coshaders import CoShader, light_entry
from .sema.typecheck import BUILTIN_UIDS, Checked, builtin_uids, check, last_symbol_uid
from .source import SourceFile, SourceMap
from .syntax import ast as A
from .syntax.lexer import tokenize
from .syntax.parser import parse


@record
class Options:
    include_dirs: Sequence[Path] = ()
    defines: Mapping[str, str] = field(default_factory=dict)
    mode: str = DEFAULT_MODE  # kinds.MODES
    # parameter values that replace the RSL defaults (socket defaults in the OSL)
    params: Mapping[str, object] = field(default_factory=dict)
    profile: str = DEFAULT_PROFILE  # profiles.PROFILES: the renderer a shader was tuned on
    # folders a relative texture name is looked up in after the .sl file's (texfiles.py)
    texture_dirs: Sequence[Path] = ()
    # a texture name as written -> the file to use instead (the add-on's Relink; texfiles.py)
    texture_map: Mapping[str, str] = field(default_factory=dict)
    # a volume shader file applied as the surface's atmosphere (ir/atmosphere.py)
    atmosphere: str | Path | None = None
    # a volume shader file: the interior of the shaded (closed) object; physical mode
    # renders it as the material's Volume (ir/fogmap.py), opposite() reads it
    interior: str | Path | None = None
    # a displacement shader file run before the surface (ir/passing.py: displacement())
    displacement: str | Path | None = None
    # the co-shaders present: handle -> class .sl file (sema/coshaders.py)
    coshaders: Mapping[str, str | Path] = field(default_factory=dict)
    # the rig whose lights getlights() returns (sema/coshaders.py); None: no lights
    rig: Rig | None = None


@record
class FrontEnd:
    """Everything the front end produced; ``ok`` is False when it reported errors."""

    source: SourceFile | None
    reporter: Reporter
    pre: PreprocessResult | None = None
    program: A.Program | None = None
    checked: Checked | None = None
    options: Options = field(default_factory=lambda: Options())

    @property
    def ok(self) -> bool:
        return not self.reporter.has_errors and self.checked is not None

    @property
    def smap(self) -> SourceMap | None:
        return self.pre.smap if self.pre is not None else None

    @property
    def diagnostics(self) -> list[Diagnostic]:
        return self.reporter.items


def read_source(path: Path | str, reporter: Reporter) -> SourceFile | None:
    """Read a shader file; an unreadable file is diagnostic E0001, not an exception."""
    try:
        return SourceFile.read(Path(path), str(path))
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        reporter.report("E0001", path=str(path), reason=reason)
        return None


T = TypeVar("T")


def gc_paused(fn: Callable[..., T]) -> Callable[..., T]:
    """``fn`` with Python's cyclic garbage collector paused while it runs (and resumed
    as it was): a translation's tokens, trees and IR live until it ends, so the
    collections their allocation would trigger free nothing."""
    @functools.wraps(fn)
    def paused(*args: Any, **kwargs: Any) -> T:
        was = gc.isenabled()
        gc.disable()
        try:
            return fn(*args, **kwargs)
        finally:
            if was:
                gc.enable()
    return paused


@gc_paused
def front_end(source: SourceFile, options: Options | None = None,
              reporter: Reporter | None = None,
              catalogue: list[CoShader] | None = None) -> FrontEnd:
    """Preprocess, parse and check one source file; ``catalogue``: the co-shaders (and
    light handles) it sees, else those ``options`` names (``load_coshaders``).

    Python's cyclic garbage collector is paused meanwhile (and resumed as it was, as
    ``rsl2osl`` pauses it for a whole run): the tokens, tree and symbols made here live
    until the front end ends, so the collections their allocation would trigger free
    nothing (they were a fifth of the front end's time; the collector runs again, once,
    after it)."""
    return _front_end(source, options, reporter, catalogue)



def _front_end(source: SourceFile, options: Options | None, reporter: Reporter | None,
               catalogue: list[CoShader] | None) -> FrontEnd:
    options = options or Options()
    rep = reporter or Reporter()
    fe = parse_front(source, options, rep)
    if rep.has_errors or fe.program is None:
        return fe
    if catalogue is None:
        catalogue = load_coshaders(options, rep, "getlights" in (fe.pre.text if fe.pre
                                                                  else ""))
    if rep.has_errors:
        return fe
    fe.checked = check(fe.program, rep, catalogue)
    return fe


def parse_front(source: SourceFile, options: Options, rep: Reporter) -> FrontEnd:
    """Preprocess and parse (the front end up to its check)."""
    fe = FrontEnd(source, rep, None, None, None, options)  # (positional: no kwargs dict)
    fe.pre = preprocess(source, rep, options.include_dirs, options.defines)
    if rep.has_errors:
        return fe
    tokens = tokenize(fe.pre.text, rep)
    fe.program = parse(tokens, fe.pre.text, rep)
    return fe


def with_rig_coshaders(options: Options, lights: object) -> Options:
    """``options`` with the rig ``lights`` (a Rig, a rig file, None: the default rig):
    its co-shaders (its ``[coshaders]``) added, those of ``options`` winning, and the rig
    itself as ``Options.rig`` (getlights()). A rig file that does not read adds neither
    (``load_rig`` reports it when the rig is loaded)."""
    rig = lights if isinstance(lights, Rig) else default_rig() if lights is None else None
    if isinstance(lights, str | Path):
        try:
            rig = Rig.from_toml(lights)
        except (OSError, RigError):
            rig = None
    if rig is None:
        return options
    return replace(options, rig=rig, coshaders={**rig.coshaders, **dict(options.coshaders)})


def load_coshaders(options: Options, reporter: Reporter, lights: bool = False
                   ) -> list[CoShader]:
    """The co-shaders ``options.coshaders`` names, each checked in its own file (its
    diagnostics located there), after those its ``getshader()`` calls name (which it
    sees; E3035 when they lead back to it); E0001 unreadable, E3031 without a class.
    With ``lights`` (the material calls getlights()) or when a co-shader's file calls
    it, the light handles of ``options.rig`` follow (``light_handles``)."""
    if not lights:  # a co-shader's own getlights() needs them too
        lights = any("getlights" in _text(path) for path in options.coshaders.values())
    handles = light_handles(options, len(options.coshaders) + 1) if lights else []
    if not options.coshaders:  # the usual case: no co-shader files to load
        return handles
    from .coshader_files import CoshaderLoader

    loader = CoshaderLoader(options, reporter, handles)
    for handle in options.coshaders:
        loader.load(handle, ())
    return [*(loader.done[h] for h in options.coshaders if h in loader.done), *handles]


def _text(path: str | Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""  # reported when the co-shader is loaded


def light_handles(options: Options, first: int) -> list[CoShader]:
    """The handles of ``options.rig``'s lights (``sema.coshaders.light_entry``), numbered
    from ``first`` in rig order; a light that does not bind is left out (the
    translation reports it when it binds the rig)."""
    if options.rig is None:
        return []
    bound = light_shaders(options.rig, Reporter())
    return [light_entry(u, first + k) for k, u in enumerate(bound)]


def front_end_path(path: Path | str, options: Options | None = None) -> FrontEnd:
    rep = Reporter()
    src = read_source(path, rep)
    if src is None:
        return FrontEnd(None, rep)
    return front_end(src, options, rep)


def front_end_text(text: str, name: str = "<string>", options: Options | None = None) -> FrontEnd:
    return front_end(SourceFile(name, text.replace("\r\n", "\n")), options)


# ------------------------------------------------------------------ lowering

DATA_DIR = Path(__file__).parent / "ir"  # stdlib.sl and stdlights.sl (package data)


def _check_data_file(name: str) -> FrontEnd:
    rep = Reporter()
    fe = front_end(SourceFile.read(DATA_DIR / name, name), reporter=rep)
    if not fe.ok or fe.checked is None or fe.smap is None:  # pragma: no cover - tested
        raise RuntimeError(f"{name} does not check: " + "; ".join(d.message for d in rep.items))
    return fe


@record
class BuiltinIR:
    """The checked ``ir/stdlib.sl`` (lowering's definitions), the standard light shaders
    lowered, and the largest symbol uid they hold (their uids are typecheck.BUILTIN_UIDS
    and up, apart from the user's, whichever process made them)."""

    definitions: Definitions
    lights: dict[str, N.Shader]
    last_uid: int


def _build_builtin_ir() -> BuiltinIR:
    with builtin_uids():  # a uid range of their own (typecheck.BUILTIN_UIDS)
        fe = _check_data_file("stdlib.sl")
        assert fe.checked is not None
        defs = Definitions({f.name: f for f in fe.checked.functions}, fe.smap)
        fe = _check_data_file("stdlights.sl")
        assert fe.checked is not None
        shaders = lower(fe.checked, fe.reporter, fe.smap, defs, fe.options.profile)
        last = last_symbol_uid()
    return BuiltinIR(defs, {sh.name: sh for sh in shaders if sh.kind == "light"}, last)


@lru_cache(maxsize=1)
def builtin_ir() -> BuiltinIR:
    """The built-in definitions, made once per process: read from the user's cache
    folder when written there for the same files, package and Python (``defcache.py``),
    else checked now (and written there)."""
    from . import defcache

    ir = defcache.load_or_build(_build_builtin_ir,
                                [DATA_DIR / "stdlib.sl", DATA_DIR / "stdlights.sl"])
    if not isinstance(ir, BuiltinIR) or ir.last_uid < BUILTIN_UIDS:  # a foreign payload
        ir = _build_builtin_ir()
    return ir


def definitions() -> Definitions:
    """The RSL definitions of the ``lowered`` built-ins (``ir/stdlib.sl``), checked once."""
    return builtin_ir().definitions


def lower_front(fe: FrontEnd, reporter: Reporter | None = None) -> list[N.Shader]:
    """Lower a front end's checked program (reporting to its reporter by default)."""
    assert fe.checked is not None
    return lower(fe.checked, reporter or fe.reporter, fe.smap, definitions(),
                 fe.options.profile)


def choose_shader(shaders: list[N.Shader], name: str | None = None) -> N.Shader:
    """The shader called ``name``, else the first one by ``kinds.KIND_PRIORITY``."""
    if name is not None:
        for sh in shaders:
            if sh.name == name:
                return sh
    for kind in KIND_PRIORITY:
        for sh in shaders:
            if sh.kind == kind:
                return sh
    return shaders[0]


def with_atmosphere(shader: N.Shader, options: Options, reporter: Reporter,
                    peers: dict[str, N.Shader] | None = None) -> N.Shader | None:
    """``shader`` with the material's other shaders attached: ``options.displacement`` (a
    displacement .sl file) run before it, ``options.atmosphere`` (a volume .sl file)
    applied to its colour after it (``ir/atmosphere.py``), and the message passing
    between them answered (``ir/passing.py``); None after reporting (a peer file's own
    diagnostics carry their file positions). ``peers`` receives the shaders attached
    (``"displacement"``, ``"volume"``, ``"interior"``): physical mode maps the volume to
    a Cycles volume (``ir/fogmap.py``) while the reference evaluates the attached shader;
    the interior's parameters join the surface's (``<interior>_<name>``: sockets that
    ``opposite()`` reads), its body is not run (``api.interior_volume``)."""
    if options.displacement is None and options.atmosphere is None and \
            options.interior is None:  # the usual case: no shader answers a message
        if reporter.has_errors:
            return None
        answer_messages(shader, {}, reporter)
        return shader
    from .ir.atmosphere import attach_atmosphere
    from .ir.passing import attach_displacement, params_by_name

    files = [(options.displacement, "displacement"), (options.atmosphere, "volume"),
             (options.interior, "volume")]
    if options.displacement is not None and options.mode != DEFAULT_MODE:
        reporter.report("E4001", construct="a displacement shader", mode=options.mode,
                        hint="the displacement shader runs in exact mode; use --mode exact")
        return None
    disp, volume, inside = (_peer(path, kind, shader, options, reporter) if path is not None
                            else None for path, kind in files)
    if peers is not None:
        peers.update({k: v for k, v in (("displacement", disp), ("volume", volume),
                                        ("interior", inside)) if v})
    if reporter.has_errors:
        return None
    d_params, v_params = params_by_name(disp), params_by_name(volume)
    answers = {"displacement": (disp.name, d_params) if disp else None,
               "atmosphere": (volume.name, v_params) if volume else None,
               "incident": (volume.name, v_params) if volume else None,
               "opposite": (inside.name, params_by_name(inside)) if inside else None}
    if inside is not None:
        shader = with_interior(shader, inside, volume, reporter)
        if shader is None:
            return None
    answer_messages(shader, answers if shader.kind == "surface" else
                    {"displacement": answers["displacement"]}, reporter)
    if volume is not None:
        answer_messages(volume, {"displacement": answers["displacement"]}, reporter)
    if disp is not None:
        answer_messages(disp, {}, reporter)
        shader = attach_displacement(shader, disp, reporter)
        if shader is None:
            return None
    if volume is None:
        return shader
    return attach_atmosphere(shader, volume, reporter)


def with_interior(shader: N.Shader, inside: N.Shader, volume: N.Shader | None,
                  reporter: Reporter) -> N.Shader | None:
    """``shader`` (freshly lowered, changed in place) with the interior volume's
    parameters added, renamed ``<interior>_<name>``; None after E4020 when the atmosphere has the same name (their
    sockets would clash)."""
    if volume is not None and volume.name == inside.name:
        reporter.report("E4020", shader=inside.name)
        return None
    if shader.kind != "surface":
        return shader  # (answer_messages answers opposite() in surfaces only)
    for p in inside.params:
        p.var.name = f"{inside.name}_{p.var.name}"
    shader.params = shader.params + inside.params  # (in place: api writes this surface)
    return shader


def _peer(path: str | Path, kind: str, shader: N.Shader, options: Options,
          reporter: Reporter) -> N.Shader | None:
    """The first ``kind`` shader of the file ``path``, freshly lowered; E4008/E4017 when
    the file has none."""
    rep = Reporter()
    fe = front_end_path(path, Options(options.include_dirs, options.defines))
    shaders = lower_front(fe, rep) if fe.ok and fe.checked is not None else []
    reporter.extend([_in_own_file(d, fe.smap) for d in fe.diagnostics + rep.items])
    found = next((s for s in shaders if s.kind == kind), None)
    if fe.ok and not rep.has_errors and found is None:
        code = "E4008" if kind == "volume" else "E4017"
        reporter.report(code, shader=shader.name, reason=f"'{path}' has no {kind} shader")
    return found


# ------------------------------------------------------------------ lights


def standard_lights() -> dict[str, N.Shader]:
    """The standard light shaders of RISpec 3.2 appendix A (``ir/stdlights.sl``)."""
    return builtin_ir().lights


def light_file_shaders(path: Path, reporter: Reporter) -> dict[str, N.Shader]:
    """The light shaders of an .sl file; its diagnostics (errors and warnings) go to
    ``reporter``, located in the light's own file (they would otherwise be rendered
    against the source map of the surface being translated)."""
    fe = front_end_path(path)
    if fe.ok and fe.program is not None:  # its texture names, relative to its own folder
        from .texfiles import resolve_textures

        resolve_textures(fe.program, str(path), (), fe.reporter)
    shaders = lower_front(fe) if fe.ok and fe.checked is not None else []
    reporter.extend([_in_own_file(d, fe.smap) for d in fe.diagnostics])
    return {sh.name: sh for sh in shaders if sh.kind == "light"}


def _in_own_file(d: Diagnostic, smap: SourceMap | None) -> Diagnostic:
    """``d`` with its span resolved to a position in its original file (``origin``)."""
    if d.span is None or smap is None or d.origin is not None or d.where is not None:
        return d
    start, width = smap.locate_span(d.span)
    if start is not None:
        d.origin, d.span = (start.file, start.offset, width), None
    return d


def light_shaders(rig: Rig, reporter: Reporter,
                  base_dir: Path | None = None) -> list[IL.LightShader]:
    """The rig's lights bound to their shaders: a standard light by name, or an .sl file
    (relative to ``base_dir``, the rig file's folder); E4004/E4002 when not found."""
    std = standard_lights()

    def resolve(light: Light) -> N.Shader | None:
        shader = std.get(light.shader)
        if shader is not None:
            return shader
        if not light.shader.endswith(".sl"):
            reporter.report("E4004", name=light.shader, searched="the standard lights")
            return None
        path = Path(light.shader)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        if not path.exists():
            reporter.report("E4004", name=light.shader, searched=str(path))
            return None
        found = light_file_shaders(path, reporter)
        if not found:
            reporter.report("E4002", shader=light.shader, reason="the file has no light "
                            "shader that checks")
            return None
        return next(iter(found.values()))

    return IL.bind(rig, reporter, resolve)


def load_rig(lights: str | Path | Rig | None, reporter: Reporter) -> Rig | None:
    """A rig from a TOML file (E0005 unreadable, E4005 invalid), the given Rig, or the
    default rig for None."""
    if lights is None:
        return default_rig()
    if isinstance(lights, Rig):
        return lights
    try:
        return Rig.from_toml(lights)
    except OSError as exc:
        reporter.report("E0005", path=str(lights), reason=exc.strerror or str(exc))
    except RigError as exc:
        reporter.report("E4005", where=(str(lights), exc.line or 1, 1), reason=exc.message)
    return None
