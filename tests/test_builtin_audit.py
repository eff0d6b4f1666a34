"""Issue 10, case 6: the built-in audit. Every function name of RISpec 3.2 chapter 15 and
of the other function lists real shader libraries were written against (PRMan's RSL
functions, BMRT's, Aqsis' shadeops, Pixie's compiler table) is either translated or
known to the checker and reported with E4001 naming what is missing, never as an unknown
function (E3003). docs/compat.md, "Built-in audit", is the table; this test keeps the
table, :data:`AUDIT` and the registries in step."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from test_builtin_agreement import REJECTION_CALLS

from rsl_bridge.api import translate_text
from rsl_bridge.osl.builtins import OSL
from rsl_bridge.sema import builtins as B

DOC = Path(__file__).resolve().parents[1] / "docs" / "compat.md"
ALL = "RISpec 3.2, PRMan, BMRT, Aqsis, Pixie"
_R31 = "RISpec 3.1, PRMan, BMRT, Aqsis, Pixie"

#: name -> the renderers that had it (RISpec 3.2 chapter 15 names: every renderer)
AUDIT: dict[str, str] = {
    **{n: ALL for n in (
        "radians", "degrees", "sin", "asin", "cos", "acos", "tan", "atan", "pow", "exp",
        "sqrt", "inversesqrt", "log", "mod", "abs", "sign", "min", "max", "clamp", "mix",
        "floor", "ceil", "round", "step", "smoothstep", "filterstep", "spline", "Du",
        "Dv", "Deriv", "random", "noise", "pnoise", "cellnoise", "xcomp", "ycomp",
        "zcomp", "setxcomp", "setycomp", "setzcomp", "length", "normalize", "distance",
        "ptlined", "rotate", "area", "faceforward", "reflect", "refract", "fresnel",
        "transform", "vtransform", "ntransform", "depth", "calculatenormal", "comp",
        "setcomp", "ctransform", "determinant", "translate", "scale", "printf",
        "format", "concat", "match", "ambient", "diffuse", "specular", "specularbrdf",
        "phong", "trace", "texture", "environment", "shadow", "textureinfo",
        "atmosphere", "displacement", "lightsource", "surface", "incident", "opposite",
        "attribute", "option", "rendererinfo", "shadername")},
    "bump": _R31,
    "occlusion": "PRMan 11+, Aqsis, Pixie",
    "indirectdiffuse": "PRMan 11+, Pixie",
    "transmission": "PRMan 11+, Pixie",
    "visibility": "BMRT, Pixie",
    "gather": "PRMan 11+, Pixie (a statement)",
    "rayinfo": "PRMan 11+, Pixie",
    "raydepth": "Pixie",
    "raylabel": "Pixie",
    "colormap": "Pixie",
    "clearlighting": "Pixie",
    "raylevel": "BMRT",
    "isshadowray": "BMRT",
    "fulltrace": "BMRT",
    "rayhittest": "BMRT",
    "photonmap": "PRMan 11+, Pixie",
    "caustic": "PRMan 11+",
    "irradiancecache": "PRMan 11, 12",
    "bake": "PRMan 11+, Aqsis",
    "mtransform": "Aqsis",
    "bake3d": "PRMan 13+, Pixie",
    "texture3d": "PRMan 13+, Pixie",
    "subsurface": "PRMan 13+",
    "areashadow": "PRMan (prototype not checked)",
    **{n: "PRMan 13.5+ (RSL 2.0)" for n in (
        "arraylength", "resize", "reserve", "push", "pop", "getshader", "getshaders",
        "getlights", "getvar", "hasvar", "hasmethod", "isoutput", "isshadingcontext")},
}
STATEMENTS = {"gather"}  # not functions: the parser and lowering take them


def _doc_rows() -> dict[str, str]:
    text = DOC.read_text(encoding="utf-8")
    part = text.split("## Built-in audit", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in part.splitlines():
        m = re.match(r"\|\s*`(\w+)`\s*\|(.*)\|\s*$", line)
        if m:
            rows[m.group(1)] = m.group(2)
    return rows


def status(name: str) -> str:
    """"supported" or "E4001" by the OSL registry."""
    if name in STATEMENTS:
        return "supported"
    return "E4001" if OSL[name].how == "unsupported" else "supported"


def test_every_audited_name_is_in_the_table_with_its_status() -> None:
    rows = _doc_rows()
    missing = sorted(set(AUDIT) - set(rows))
    assert not missing, f"docs/compat.md's audit table lacks {missing}"
    extra = sorted(set(rows) - set(AUDIT))
    assert not extra, f"the audit table has rows the audit list lacks: {extra}"
    for name, row in rows.items():
        cells = [c.strip() for c in row.split("|")]
        assert cells[0] == AUDIT[name], (name, cells[0])
        assert cells[1].startswith(status(name)), (name, cells[1])


def test_every_table_name_is_audited() -> None:
    """A built-in added to the table gets its audit row too."""
    assert not sorted(set(B.all_names()) - set(AUDIT))


def _call(name: str) -> str:
    """A statement calling the first overload of ``name`` with plain arguments (the
    agreement test's own call for the co-shader functions, which take shader handles)."""
    sig = B.overloads(name)[0]
    if "shader" in {p.type.base for p in sig.params} | {sig.ret.base}:
        return REJECTION_CALLS[name]
    plain = {"float": "0.5", "point": "P", "vector": "I", "normal": "N", "color": "Cs",
             "string": '"x"', "matrix": "1"}
    decls, args = [], []
    for i, p in enumerate(sig.params):
        if p.output:
            decls.append(f"{p.type} o{i} = {plain[p.type.base]};")
            args.append(f"o{i}")
        else:
            args.append(plain[p.type.base])
    call = f"{name}({', '.join(args)})"
    return " ".join(decls) + (f" {call};" if sig.ret.base == "void" else
                              f" {sig.ret} r = {call};")


@pytest.mark.parametrize("name", sorted(n for n in AUDIT if n not in STATEMENTS
                                        and status(n) == "E4001"))
def test_known_names_are_reported_with_e4001_never_as_unknown(name: str) -> None:
    tr = translate_text(f"surface t() {{\n    {_call(name)}\n    Ci = 0;\n}}\n", "t.sl")
    codes = [d.code for d in tr.diagnostics if d.is_error]
    assert codes and set(codes) == {"E4001"}, (name, [d.message for d in tr.diagnostics])
    assert not tr.ok
    d = next(d for d in tr.diagnostics if d.code == "E4001")
    sig = B.overloads(name)[0]
    if "shader" in {p.type.base for p in sig.params} | {sig.ret.base}:
        return  # the shader-handle variable is what is reported first
    assert name in d.message and d.args["hint"], d.message  # the call and what is missing
    assert d.where is not None and d.where[1] == 2, d.where  # the RSL line of the call
