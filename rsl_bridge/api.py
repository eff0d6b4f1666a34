"""The Python API that the CLI, the Blender add-on and the tests use.

    result = translate_file("plastic.sl", Options(mode="exact"), lights="rig.toml")
    result.ok, result.osl, result.diagnostics, result.shader_name

Translation imports neither bpy nor OpenImageIO; ``compile_osl`` runs Cycles' OSL compiler
in a child process (it needs the ``bpy`` module installed).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from .diagnostics import Diagnostic, Reporter
from .ir import nodes as N
from .ir.affine import AffineFold, affine_reason, fold_atmosphere
from .ir.coordsys import named_spaces
from .kinds import DEFAULT_MODE
from .osl.assemble import write_osl
from .pipeline import (
    FrontEnd,
    Options,
    choose_shader,
    front_end,
    front_end_path,
    gc_paused,
    light_shaders,
    load_rig,
    lower_front,
    read_source,
    with_atmosphere,
    with_rig_coshaders,
)
from .records import field, node
from .rig import Rig
from .source import SourceFile, SourceMap
from .texfiles import TextureUse, resolve_textures

if TYPE_CHECKING:  # physical mode's volumes: imported where they are made
    from .ir.fogmap import VolumeMap

__all__ = ["Options", "Translation", "check_file", "translate_file", "translate_text",
           "compile_osl", "load_rig"]


@node
class Translation:
    front: FrontEnd
    osl: str | None = None
    shader: N.Shader | None = None
    shaders: list[N.Shader] = field(default_factory=list)
    rig: Rig | None = None
    # physical mode's Cycles volume for the atmosphere (ir/fogmap.py), else None
    volume: VolumeMap | None = None
    # physical mode's Cycles volume inside the shaded object (--interior), else None
    interior: VolumeMap | None = None
    #: the texture files the shader names (texfiles.TextureUse)
    textures: list[TextureUse] = field(default_factory=list)

    @property
    def diagnostics(self) -> list[Diagnostic]:
        return self.front.diagnostics

    @property
    def smap(self) -> SourceMap | None:
        return self.front.smap

    @property
    def ok(self) -> bool:
        return self.osl is not None and not any(d.is_error for d in self.diagnostics)

    @property
    def coordsys(self) -> list[str]:
        """The named coordinate systems the shader needs (rsl_bridge.ir.coordsys)."""
        return named_spaces(self.shader) if self.shader is not None else []

    @property
    def shader_name(self) -> str:
        return self.shader.name if self.shader is not None else "shader"


def check_file(path: str | Path, options: Options | None = None) -> FrontEnd:
    return front_end_path(path, options)


def translate_front(fe: FrontEnd, options: Options, lights=None,
                    shader: str | None = None, generic: bool = False) -> Translation:
    tr = Translation(fe)
    if not fe.ok or fe.checked is None:
        return tr
    rep = fe.reporter
    if fe.program is not None:
        tr.textures = resolve_textures(fe.program, fe.source.name if fe.source else None,
                                       options.texture_dirs, rep, options.texture_map,
                                       fe.pre.text if fe.pre else None)
    shaders = lower_front(fe, rep)
    if rep.has_errors:
        return tr
    tr.shaders = shaders
    if not shaders:
        rep.report("E0004")
        return tr
    peers: dict[str, N.Shader] = {}
    surface = choose_shader(shaders, shader)
    chosen = with_atmosphere(surface, options, rep, peers)
    if chosen is None:
        return tr
    written, folded = chosen, None
    if "volume" in peers and options.mode != DEFAULT_MODE:  # a Cycles volume instead
        from .ir.fogmap import VolumeMap  # (physical mode's volumes load when used)

        mapped = physical_volume(surface, peers["volume"], dict(options.params), rep)
        if mapped is None:
            return tr
        if isinstance(mapped, VolumeMap):
            tr.volume, written = mapped, surface
        else:  # folded into the surface's closure for camera rays (ir/affine.py)
            written, folded = mapped
    if "interior" in peers:
        if options.mode == DEFAULT_MODE:
            rep.report("W4018", shader=peers["interior"].name)
        else:
            tr.interior = interior_volume(peers["interior"], dict(options.params), rep)
            if tr.interior is None:
                return tr
    tr.shader = chosen
    rig = load_rig(lights, rep)
    if rig is None:
        return tr
    tr.rig = rig
    needs = chosen.uses_lights or "ambient" in chosen.builtins or generic
    used = light_shaders(rig, rep) if needs else []  # rig files hold absolute paths
    if rep.has_errors:
        return tr
    source_name = fe.source.name if fe.source is not None else "<string>"
    unknown = sorted(set(options.params) - {p.var.name for p in chosen.params})
    if unknown:
        rep.report("E0003", message=f"shader '{chosen.name}' has no parameter "
                   f"{', '.join(repr(u) for u in unknown)}")
        return tr
    spaces = named_spaces(chosen)  # ir/coordsys.py: resolved when rendering
    for name in spaces:
        if name not in rig.coordsys:
            rep.report("W3015", fe.checked.named_spaces.get(name), space=name)
    osl = write_osl(written, used, options.mode, rep, os.path.basename(source_name), generic,
                    dict(options.params), rig.coordsys, folded=folded,
                    named=spaces if written is chosen else None)
    if not rep.has_errors:
        tr.osl = osl
    return tr


def physical_volume(surface: N.Shader, volume: N.Shader, values: dict[str, object],
                    rep: Reporter) -> VolumeMap | tuple[N.Shader, AffineFold] | None:
    """An atmosphere in physical mode: the exponential fog's homogeneous medium, else a
    marched noise volume's OSL medium (ir/fogmap.py, osl/medium.py), else, for a volume
    affine in Ci (depthcue), the surface with the volume folded into its closure for
    camera rays (ir/affine.py); None after E4018 naming why none fits."""
    medium = cycles_medium(volume, values, rep)
    if not isinstance(medium, str):
        return medium
    affine = affine_reason(volume)
    if affine is None:
        return fold_atmosphere(surface, volume)
    rep.report("E4018", shader=volume.name, reason=f"{medium}; as a blend affine in Ci, "
               f"{affine}")
    return None


def interior_volume(volume: N.Shader, values: dict[str, object],
                    rep: Reporter) -> VolumeMap | None:
    """The Cycles volume inside the shaded object in physical mode (the material's Volume
    output): an exponential fog's homogeneous medium or a marched noise volume's OSL
    medium (ir/fogmap.py, osl/medium.py); None after E4019 naming why neither fits."""
    medium = cycles_medium(volume, values, rep)
    if isinstance(medium, str):
        rep.report("E4019", shader=volume.name, reason=medium)
        return None
    return medium


def cycles_medium(volume: N.Shader, values: dict[str, object],
                  rep: Reporter) -> VolumeMap | str | None:
    """The exponential fog's homogeneous medium, else a marched noise volume's OSL medium;
    the reasons neither fits; None when the medium's OSL could not be written."""
    from .ir.fogmap import VolumeMap, homogeneous_fog, marched_medium
    from .osl.medium import write_medium_osl

    fog = homogeneous_fog(volume, values)
    if not isinstance(fog, str):
        return fog
    marched = marched_medium(volume, values)
    if isinstance(marched, str):
        return f"as a fog, {fog}; as a marched noise volume, {marched}"
    osl = write_medium_osl(volume, marched, rep, values)
    if osl is None:
        return None
    return VolumeMap(volume.name, 0.0, marched.background, osl)


@gc_paused
def translate_file(path: str | Path, options: Options | None = None, lights=None,
                   shader: str | None = None, generic: bool = False) -> Translation:
    options = with_rig_coshaders(options or Options(), lights)
    rep = Reporter()
    src = read_source(path, rep)
    if src is None:
        return Translation(FrontEnd(None, rep))
    return translate_front(front_end(src, options, rep), options, lights, shader, generic)


@gc_paused
def translate_text(text: str, name: str = "<string>", options: Options | None = None,
                   lights=None, shader: str | None = None) -> Translation:
    options = with_rig_coshaders(options or Options(), lights)
    fe = front_end(SourceFile(name, text.replace("\r\n", "\n")), options)
    return translate_front(fe, options, lights, shader)


@node
class CompileResult:
    ok: bool
    messages: str
    diagnostics: list[Diagnostic] = field(default_factory=list)
    oso: str | None = None


# run in a child process: this module itself never imports bpy
_COMPILE_SCRIPT = ("import json, sys; import bpy, _cycles; "
                   "ok = _cycles.osl_compile(sys.argv[1], sys.argv[2]); "
                   "print(json.dumps({'ok': bool(ok)}))")


def compile_osl(tr: Translation | str, python: str | None = None) -> CompileResult:
    """Compile OSL text with Cycles' own compiler (``_cycles.osl_compile``) in a child
    process that imports bpy. A failure is our bug (E4003), reported with oslc's text."""
    import json
    import subprocess
    import tempfile

    text = tr.osl if isinstance(tr, Translation) else tr
    assert text is not None
    with tempfile.TemporaryDirectory(prefix="rsl_bridge_osl_") as tmp:
        src = Path(tmp) / "shader.osl"
        oso = Path(tmp) / "shader.oso"
        src.write_text(text, encoding="utf-8")
        try:
            proc = subprocess.run([python or sys.executable, "-c", _COMPILE_SCRIPT, str(src),
                                   str(oso)], capture_output=True, text=True, timeout=120)
        except (OSError, subprocess.TimeoutExpired) as exc:
            return CompileResult(False, f"cannot run the OSL compiler: {exc}")
        messages = (proc.stdout + proc.stderr).strip()
        ok = False
        for line in proc.stdout.splitlines():
            if line.startswith("{"):
                ok = bool(json.loads(line).get("ok"))
        if proc.returncode != 0 and "No module named 'bpy'" in messages:
            return CompileResult(False, "the bpy module is not installed: --compile needs it")
        oso_text = oso.read_text(encoding="utf-8") if ok and oso.exists() else None
    result = CompileResult(ok, messages, oso=oso_text)
    if not ok:
        rep = Reporter()
        rep.report("E4003", message=compiler_messages(messages, text))
        result.diagnostics = rep.items
    return result


_OSL_ERROR = re.compile(r"(?P<file>[^\s:]+\.osl|<osl>):(?P<line>\d+): (?P<msg>.*)")
_RSL_COMMENT = re.compile(r"^\s*// (?P<file>\S+?):(?P<line>\d+)\s*$")


def compiler_messages(messages: str, osl: str) -> str:
    """oslc's messages, errors first (then warnings), each mapped to the RSL line whose
    code it is (the writer puts a ``// file.sl:LINE`` comment before the OSL of each RSL
    statement); no temporary file paths."""
    osl_lines = osl.splitlines()
    out: list[str] = []
    errors_first = sorted(messages.splitlines(), key=lambda ln: "error" not in ln.lower())
    messages = "\n".join(errors_first)
    for raw in messages.splitlines():
        m = _OSL_ERROR.search(raw)
        if m is None:
            continue
        n = int(m.group("line"))
        where = ""
        for k in range(min(n, len(osl_lines)) - 1, -1, -1):
            c = _RSL_COMMENT.match(osl_lines[k])
            if c is not None:
                where = f" (from RSL {c.group('file')}:{c.group('line')})"
                break
        out.append(f"OSL line {n}{where}: {m.group('msg').strip()}")
    return "\n".join(out[:20]) or messages[-2000:]
