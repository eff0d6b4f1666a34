"""The builtin table (rsl_bridge/sema/builtins.py): complete, well-formed, and able to
type the seed's calls. Resolution here is a minimal stand-in for the type checker's."""

from __future__ import annotations

import pytest

from rsl_bridge.kinds import CLASS_METHOD_KINDS, DECLARED_KINDS
from rsl_bridge.sema import builtins as B
from rsl_bridge.sema.types import (
    BY_NAME,
    COLOR,
    FLOAT,
    NORMAL,
    POINT,
    SHADER,
    STRING,
    VECTOR,
    VOID,
    Type,
    conversion_cost,
)

# Every function of RISpec 3.2 chapter 15, section by section.
RISPEC_CH15 = [
    # 15.1 mathematical
    "radians", "degrees", "sin", "asin", "cos", "acos", "tan", "atan", "pow", "exp", "sqrt",
    "inversesqrt", "log", "mod", "abs", "sign", "min", "max", "clamp", "mix", "floor", "ceil",
    "round", "step", "smoothstep", "filterstep", "spline", "Du", "Dv", "Deriv", "random",
    "noise", "pnoise", "cellnoise",
    # 15.2 geometric
    "xcomp", "ycomp", "zcomp", "setxcomp", "setycomp", "setzcomp", "length", "normalize",
    "distance", "ptlined", "rotate", "area", "faceforward", "reflect", "refract", "fresnel",
    "transform", "vtransform", "ntransform", "depth", "calculatenormal",
    # 15.3 colour, 15.4 matrix
    "comp", "setcomp", "ctransform", "determinant", "translate", "scale",
    # 15.5 string
    "printf", "format", "concat", "match",
    # 15.6 shading and lighting
    "ambient", "diffuse", "specular", "specularbrdf", "phong", "trace",
    # 15.7 texture mapping
    "texture", "environment", "shadow", "textureinfo", "bump",
    # 15.8 message passing and information
    "atmosphere", "displacement", "incident", "opposite", "lightsource", "surface",
    "attribute", "option", "rendererinfo", "shadername",
]  # fmt: skip
RSL2 = [
    "arraylength", "resize", "push", "pop", "getshader", "getshaders", "getlights", "getvar",
    "hasvar", "isoutput", "isshadingcontext",
]  # fmt: skip
STATEMENTS = ["illuminance", "illuminate", "solar", "gather", "PI"]


def _cost(sig: B.Signature, args: list[Type]) -> int | None:
    """Total conversion cost of ``args`` against ``sig``; None when it cannot match."""
    if not sig.accepts_count(len(args)):
        return None
    total = 0
    for i, arg in enumerate(args):
        if i < sig.arity:
            param = sig.params[i]
            want = param.type
            # an output argument must be the parameter's own type (it is written back)
            if param.output and arg != want and not (want.array == 0 and arg.base == want.base):
                return None
        elif sig.variadic == "repeat":
            want = sig.params[-1].type
        elif sig.variadic == "pairs" and (i - sig.arity) % 2 == 0:
            want = STRING
        else:
            continue
        c = conversion_cost(arg, want)
        if c is None:
            return None
        total += c
    return total


def resolve(name: str, args: list[Type], expected: Type | None = None) -> B.Signature | None:
    best: tuple[int, B.Signature] | None = None
    for sig in B.overloads(name):
        c = _cost(sig, args)
        if c is None:
            continue
        if expected is not None and sig.ret != expected:
            c += 10
        if best is None or c < best[0]:
            best = (c, sig)
    return best[1] if best else None


@pytest.mark.parametrize("name", RISPEC_CH15 + RSL2)
def test_every_function_is_in_the_table(name: str) -> None:
    assert B.is_builtin(name), name
    assert B.overloads(name)


def test_statements_and_constants_are_not_functions() -> None:
    for name in STATEMENTS:
        assert not B.is_builtin(name)
    assert B.CONSTANTS == {"PI": FLOAT, "null": SHADER}
    assert abs(B.CONSTANT_VALUES["PI"] - 3.141592653589793) < 1e-15
    assert set(B.CONSTANT_OSL) == set(B.CONSTANTS)


def test_no_duplicate_signatures() -> None:
    keys = [s.key for s in B.BUILTINS]
    dups = {k for k in keys if keys.count(k) > 1}
    assert not dups


def test_overloads_differ_in_parameters_or_return() -> None:
    for name in B.all_names():
        sigs = B.overloads(name)
        assert len({s.key for s in sigs}) == len(sigs)


def test_the_lazily_parsed_table_agrees_with_its_lookups() -> None:
    """BUILTINS, overloads() and is_lowered() read one table (sema/builtins.py parses a
    name's prototypes on its first lookup): the same signatures, in the same order."""
    by_name: dict[str, list] = {}
    for s in B.BUILTINS:
        by_name.setdefault(s.name, []).append(s)
    assert list(by_name) == B.all_names()
    for name, sigs in by_name.items():
        got = B.overloads(name)
        assert len(got) == len(sigs) and all(a is b for a, b in zip(got, sigs, strict=True))
        assert B.is_lowered(name) == sigs[0].lowered


def _valid(t: Type) -> bool:
    return t.base in BY_NAME and (t.array is None or t.array >= 0)


def test_every_signature_is_well_formed() -> None:
    for s in B.BUILTINS:
        assert s.name.isidentifier(), s
        assert _valid(s.ret), s
        assert s.variadic in B.VARIADIC_KINDS, s
        assert s.varying in B.VARYING_RULES, s
        assert s.contexts is None or set(s.contexts) <= set(DECLARED_KINDS), s
        assert s.only_in in (None, B.ILLUMINANCE, B.ILLUMINATE), s
        assert s.reads <= set(B.GLOBALS["surface"]), s
        assert not (s.resizes and s.pure), s
        assert s.doc and s.section, s
        assert len({p.name for p in s.params}) == len(s.params), s
        for p in s.params:
            assert _valid(p.type) and p.type != VOID, s
        if s.variadic == "repeat":
            assert s.params, s
        if s.channel:
            assert s.params[0].type == STRING, s
        if s.needs_lights:
            assert s.contexts is not None and s.varying == "varying", s


def test_overloads_returns_a_copy_in_priority_order() -> None:
    sigs = B.overloads("noise")
    first: dict[tuple, Type] = {}
    for s in sigs:
        first.setdefault(tuple(p.type for p in s.params), s.ret)
    assert set(first.values()) == {FLOAT}  # float first per domain: RSL's ambiguous default
    sigs.clear()
    assert B.overloads("noise")
    assert B.overloads("no_such_function") == []


def test_prototype_parser() -> None:
    s = B.parse_prototype("void fresnel(vector I; normal N; float eta; output float Kr, Kt)")
    assert [(p.name, p.type, p.output) for p in s.params] == [
        ("I", VECTOR, False),
        ("N", NORMAL, False),
        ("eta", FLOAT, False),
        ("Kr", FLOAT, True),
        ("Kt", FLOAT, True),
    ]
    s = B.parse_prototype("float spline(string basis; float value; color fvals[])")
    assert s.params[-1].type == Type("color", 0)
    assert B.parse_prototype("float texture(string n; ...pairs)").variadic == "pairs"
    for bad in ("float f(x)", "float f(banana x)", "nonsense", "float f(float x; ...more)"):
        with pytest.raises(ValueError):
            B.parse_prototype(bad)


S = STRING
SEED_CALLS = [
    # (name, argument types, expected return or None, resolved return)
    ("faceforward", [NORMAL, VECTOR], None, NORMAL),
    ("normalize", [NORMAL], None, NORMAL),
    ("normalize", [VECTOR], None, VECTOR),
    ("ambient", [], None, COLOR),
    ("diffuse", [NORMAL], None, COLOR),
    ("specular", [NORMAL, VECTOR, FLOAT], None, COLOR),
    ("specularbrdf", [VECTOR, NORMAL, VECTOR, FLOAT], None, COLOR),
    ("mix", [COLOR, COLOR, FLOAT], None, COLOR),
    ("smoothstep", [FLOAT, FLOAT, FLOAT], None, FLOAT),
    ("smoothstep", [COLOR, COLOR, COLOR], None, COLOR),
    ("abs", [FLOAT], None, FLOAT),
    ("ptlined", [POINT, POINT, POINT], None, FLOAT),
    ("distance", [POINT, POINT], None, FLOAT),
    ("mod", [FLOAT, FLOAT], None, FLOAT),
    ("sqrt", [FLOAT], None, FLOAT),
    ("setcomp", [COLOR, FLOAT, FLOAT], None, VOID),
    ("acos", [FLOAT], None, FLOAT),
    ("sin", [FLOAT], None, FLOAT),
    ("tan", [FLOAT], None, FLOAT),
    ("exp", [FLOAT], None, FLOAT),
    ("clamp", [FLOAT, FLOAT, FLOAT], None, FLOAT),
    ("max", [FLOAT, FLOAT], None, FLOAT),
    ("min", [FLOAT, FLOAT], None, FLOAT),
    ("pow", [FLOAT, FLOAT], None, FLOAT),
    ("sign", [FLOAT], None, FLOAT),
    ("noise", [POINT], None, FLOAT),
    ("noise", [POINT], COLOR, COLOR),
    # beyond the seed: variadics, outputs, return-type overloads
    ("max", [COLOR, COLOR, COLOR, COLOR], None, COLOR),
    ("spline", [FLOAT, FLOAT, FLOAT, FLOAT, FLOAT, FLOAT], None, FLOAT),
    ("spline", [S, FLOAT, COLOR, COLOR, COLOR, COLOR], None, COLOR),
    ("texture", [S, FLOAT, FLOAT, S, FLOAT], COLOR, COLOR),
    ("texture", [S], None, FLOAT),
    ("fresnel", [VECTOR, NORMAL, FLOAT, FLOAT, FLOAT, VECTOR, VECTOR], None, VOID),
    ("transform", [S, S, POINT], None, POINT),
    ("surface", [S, COLOR], None, FLOAT),
    ("printf", [S, FLOAT, COLOR, POINT], None, VOID),
    ("rotate", [Type("matrix"), FLOAT, VECTOR], None, Type("matrix")),
    ("pop", [Type("float", 0)], None, FLOAT),
]


@pytest.mark.parametrize(("name", "args", "expected", "ret"), SEED_CALLS)
def test_seed_calls_resolve(name, args, expected, ret) -> None:
    sig = resolve(name, args, expected)
    assert sig is not None, (name, args)
    assert sig.ret == ret, str(sig)


@pytest.mark.parametrize(
    ("name", "args"),
    [
        ("sin", [COLOR]),  # no colour sin in RSL
        ("texture", [S, FLOAT]),  # one coordinate, no pair
        ("setcomp", [FLOAT, FLOAT, FLOAT]),  # output argument must be a colour or matrix
        ("ambient", [NORMAL]),
        ("concat", [S]),
    ],
)
def test_bad_calls_do_not_resolve(name, args) -> None:
    assert resolve(name, args) is None


def test_properties_of_key_builtins() -> None:
    (diffuse,) = B.overloads("diffuse")
    assert diffuse.needs_lights and diffuse.contexts == ("surface", "volume")
    assert all(s.needs_derivs and s.varying == "varying" for s in B.overloads("Du"))
    assert all(s.needs_derivs for s in B.overloads("texture"))
    assert all(s.channel for s in B.overloads("texture") + B.overloads("shadow"))
    assert all(s.varying == "varying" for s in B.overloads("random"))
    assert all(s.only_in == B.ILLUMINANCE for s in B.overloads("lightsource"))
    assert resolve("faceforward", [NORMAL, VECTOR]).reads == {"Ng"}  # RSL Ng, implicitly
    assert not resolve("faceforward", [NORMAL, VECTOR, VECTOR]).reads
    assert {s.lowered for s in B.BUILTINS if s.name in ("diffuse", "specular", "phong")} == {True}
    assert not any(s.pure for s in B.overloads("random") + B.overloads("printf"))
    assert all(s.resizes for s in B.overloads("push"))
    assert resolve("specularbrdf", [VECTOR, NORMAL, VECTOR, FLOAT]).needs_lights is False


def test_globals_follow_rispec_chapter_12() -> None:
    assert set(CLASS_METHOD_KINDS) <= set(B.GLOBALS)
    for kind, table in B.GLOBALS.items():
        for name, g in table.items():
            assert _valid(g.type) and g.doc, (kind, name)
            assert g.only_in in (None, B.ILLUMINANCE, B.ILLUMINATE), (kind, name)
    surf = B.GLOBALS["surface"]
    seed = "P N Ng I Cs Os u v s t dPdu dPdv time du dv L Cl Ci Oi".split()
    assert set(seed) <= set(surf)
    assert {n for n, g in surf.items() if g.only_in} == {"L", "Cl", "Ol"}
    assert surf["Ci"].writable and surf["Oi"].writable and not surf["Ng"].writable
    assert not surf["E"].varying and not surf["time"].varying and surf["P"].varying
    light = B.GLOBALS["light"]
    assert light["L"].only_in == B.ILLUMINATE and "Ps" in light and "I" not in light
    assert light["Cl"].writable and light["Cl"].only_in is None  # ambient lights set Cl
    disp = B.GLOBALS["displacement"]
    assert disp["P"].writable and disp["N"].writable and "Ci" not in disp
    assert B.GLOBALS["volume"]["Ci"].writable and "N" not in B.GLOBALS["volume"]
    imager = B.GLOBALS["imager"]
    assert imager["alpha"].type == FLOAT and imager["alpha"].varying and imager["alpha"].writable
    assert B.GLOBALS["class"] is surf
    assert B.global_var("imager", "N") is None
    assert B.global_var("surface", "P") is surf["P"]
