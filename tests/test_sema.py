"""Semantic analysis (rsl_bridge/sema/typecheck.py, scopes.py): one or more tests per rule
of the type checker's docstring and per diagnostic code of the semantic band
(E3xxx/W3xxx in rsl_bridge/diagnostics/codes.py).

Rules follow the RenderMan Interface Specification 3.2 (chapters 11-15: types, scopes,
shader types and their global variables, uniform/varying, functions, built-ins) and the
seed course notes (tests/seed/). Positive cases must check with no error; negative cases
name the exact codes they must produce, in order.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rsl_bridge.diagnostics.render import render_all_text
from rsl_bridge.pipeline import FrontEnd, front_end_text
from rsl_bridge.sema import builtins as B
from rsl_bridge.sema.scopes import FunctionSym
from rsl_bridge.sema.types import COLOR, FLOAT, MATRIX, NORMAL, POINT, STRING, VECTOR, Type
from rsl_bridge.syntax import ast as A

SEED = Path(__file__).parent / "seed"


# --------------------------------------------------------------------------- helpers


def check(text: str, name: str = "t.sl") -> FrontEnd:
    return front_end_text(text, name)


def codes(text: str) -> list[str]:
    """Every diagnostic code the front end reports for ``text``, in order."""
    return [d.code for d in check(text).diagnostics]


def rendered(fe: FrontEnd) -> str:
    return render_all_text(fe.diagnostics, fe.smap)


def clean(text: str) -> FrontEnd:
    """``text`` must check with no error and no warning."""
    fe = check(text)
    assert fe.ok and not fe.diagnostics, rendered(fe)
    return fe


def ok(text: str) -> FrontEnd:
    """``text`` must check with no error (warnings allowed)."""
    fe = check(text)
    assert fe.ok, rendered(fe)
    return fe


def surface(body: str, params: str = "") -> str:
    return f"surface s({params})\n{{\n    {body}\n}}\n"


def calls(fe: FrontEnd, name: str) -> list[A.Call]:
    assert fe.program is not None
    return [n for n in A.walk(fe.program) if isinstance(n, A.Call) and n.name == name]


def names(fe: FrontEnd, name: str) -> list[A.Name]:
    assert fe.program is not None
    return [n for n in A.walk(fe.program) if isinstance(n, A.Name) and n.name == name]


def decl_type(fe: FrontEnd, name: str) -> Type:
    """The type of the (first) declared variable ``name``."""
    assert fe.program is not None
    for n in A.walk(fe.program):
        if isinstance(n, A.Declarator) and n.name == name and n.sym is not None:
            return n.sym.type
    raise AssertionError(f"no declaration of {name}")


def init_type(fe: FrontEnd, name: str) -> Type:
    assert fe.program is not None
    for n in A.walk(fe.program):
        if isinstance(n, A.Declarator) and n.name == name and n.init is not None:
            return n.init.ty
    raise AssertionError(f"no initialised declaration of {name}")


# --------------------------------------------------------------------------- the seed


SEED_FILES = sorted(SEED.glob("*.sl"))
SEED_WARNINGS = {"lighting_functions": ["W3001", "W3001", "W3001"], "ward": ["W3001"]}


@pytest.mark.parametrize("path", SEED_FILES, ids=lambda p: p.stem)
def test_every_seed_shader_checks_without_errors(path: Path) -> None:
    fe = check(path.read_text(), path.name)
    assert fe.ok, rendered(fe)
    assert [d.code for d in fe.diagnostics] == SEED_WARNINGS.get(path.stem, []), rendered(fe)


def test_seed_ward_with_C1_says_C1_is_undeclared_and_suggests_Cl() -> None:
    fe = check((SEED / "errors" / "ward_c1.sl").read_text(), "ward_c1.sl")
    assert [d.code for d in fe.diagnostics] == ["W3001", "E3001"]
    warn, err = fe.diagnostics
    assert warn.args["name"] == "P" and warn.args["func"] == "LocIllumWardAnisotropic"
    assert err.message == "use of undeclared identifier 'C1'"
    assert err.help_text == "did you mean 'Cl'?"


def test_seed_ward_function_reads_P_without_extern_with_W3001() -> None:
    fe = ok((SEED / "ward.sl").read_text())
    (w,) = fe.diagnostics
    assert (w.code, w.severity) == ("W3001", "warning")
    assert w.help_text == "add `extern point P;` to the function body"


def test_seed_citrus_parameter_named_mix_and_calls_to_mix() -> None:
    fe = clean((SEED / "citrus.sl").read_text())
    mixes = calls(fe, "mix")
    assert len(mixes) == 2
    assert all(isinstance(c.target, B.Signature) and c.target.ret == COLOR for c in mixes)
    (param_use,) = names(fe, "mix")  # `mix * n`: the parameter
    assert param_use.sym.kind == "param" and param_use.ty == FLOAT


def test_parameter_may_share_a_builtin_name_in_a_plain_shader() -> None:
    fe = clean(surface("float m = mix(1, 2, mix); Ci = m;", "float mix = 0.5"))
    assert isinstance(calls(fe, "mix")[0].target, B.Signature)


def test_class_shader_info_counts_its_surface_method() -> None:
    # The method a class runs is its body: built-ins, lights and the globals it writes
    # through its `output color Ci, Oi` formals belong to the shader (Citrus needs its
    # ambient() light).
    fe = ok((SEED / "citrus.sl").read_text())
    assert fe.checked is not None
    (info,) = fe.checked.shaders
    assert info.kind == "surface"
    assert {"ambient", "diffuse", "specular", "mix", "noise"} <= info.calls
    assert info.uses_lights
    assert {"Ci", "Oi"} <= info.globals_written
    assert {"N", "I", "P", "Os"} <= info.globals_read


def test_shader_info_of_a_plain_shader() -> None:
    fe = ok((SEED / "plastic.sl").read_text())
    assert fe.checked is not None
    (info,) = fe.checked.shaders
    assert info.calls >= {"ambient", "diffuse", "specular", "faceforward", "normalize"}
    assert info.uses_lights and not info.uses_derivs
    assert info.globals_written == {"Ci", "Oi"}
    fe = ok(surface("Ci = Du(s) * texture(\"m\");"))
    assert fe.checked is not None and fe.checked.shaders[0].uses_derivs


def test_shader_info_follows_user_functions() -> None:
    fe = ok("color f() { extern point P; extern normal N; return diffuse(N); }\n"
            + surface("Ci = f();"))
    assert fe.checked is not None
    (info,) = fe.checked.shaders
    assert [f.name for f in info.functions] == ["f"]
    assert "diffuse" in info.calls and info.uses_lights


# --------------------------------------------------------------------------- scopes


def test_duplicate_declaration_in_one_scope_E3002() -> None:
    assert codes(surface("float a; float a;")) == ["E3002"]
    assert codes(surface("float a = 1, a = 2;")) == ["E3002"]


def test_two_parameters_of_one_name_E3002() -> None:
    assert codes(surface("", "float Kd = 1, Kd = 2")) == ["E3002"]
    assert codes(surface("", "float Kd = 1; color Kd = 2")) == ["E3002"]


def test_local_hiding_a_parameter_W3012() -> None:
    # parameters and the shader body share one scope, as in C; the compilers of RSL's day
    # let a local hide a parameter (issue 10): the initialiser still reads the parameter
    fe = check(surface("float Kd = Kd * 2; Ci = Kd;", "float Kd = 1"))
    (d,) = fe.diagnostics
    assert d.code == "W3012" and d.args["name"] == "Kd"
    init_use, body_use = names(fe, "Kd")
    assert init_use.sym.kind == "param" and body_use.sym.kind == "local"
    assert codes(surface("float Kd = 2; float Kd = 3;", "float Kd = 1")) == ["W3012", "E3002"]
    # a function's formal is not a shader parameter: still E3002
    assert codes("float f(float x) { float x = 2; return x; }\n" + surface("Ci = f(1);")) \
        == ["E3002"]


def test_inner_blocks_shadow_and_end() -> None:
    clean(surface("float a = 1; { float a = 2; Ci = a; } Ci = a;"))
    assert codes(surface("{ float b = 2; } Ci = b;")) == ["E3001"]
    assert codes(surface("if (s > 0) { float b = 2; } Ci = b;")) == ["E3001"]


def test_locals_and_parameters_may_shadow_globals() -> None:
    # the globals are an outer scope (C rules): `vector v`, `float u` are common names
    fe = clean(surface("float s = s * 2; vector v = 1; float u = 0; Ci = s + u;"))
    (use,) = [n for n in names(fe, "s") if n.sym.kind == "global"]  # the initialiser
    assert use.ty == FLOAT
    clean("light l(point from = 0; float intensity = 1)\n"
          "{ illuminate(from) Cl = intensity; }")


def test_duplicate_function_and_struct_E3002() -> None:
    assert codes("float f(float x) { return x; }\nfloat f(float y) { return y; }\n"
                 + surface("Ci = f(1);")) == ["E3002"]
    assert codes("struct A { float x; }\nstruct A { float y; }\n" + surface("")) == ["E3002"]


def test_user_overloads_by_parameters_and_by_return_type() -> None:
    fe = clean("float f(float x) { return x; }\nfloat f(point y) { return xcomp(y); }\n"
               "color g(float x) { return x; }\nfloat g(float x) { return x; }\n"
               + surface("float a = f(1); float b = f(P); color c = g(1); float d = g(1);"
                         " Ci = c * a * b * d;"))
    f_calls = calls(fe, "f")
    assert [c.target.params[0].type for c in f_calls] == [FLOAT, POINT]
    assert [c.target.ret for c in calls(fe, "g")] == [COLOR, FLOAT]


def test_undeclared_identifier_E3001_with_suggestion() -> None:
    fe = check(surface("Ci = Css;"))
    (d,) = fe.diagnostics
    assert d.code == "E3001" and d.help_text == "did you mean 'Cs'?"
    fe = check(surface("Ci = qqqqqq;"))
    assert [d.code for d in fe.diagnostics] == ["E3001"] and fe.diagnostics[0].help_text is None


# --------------------------------------------------------------------------- globals


@pytest.mark.parametrize(("kind", "name"), [
    ("surface", "Cs"), ("surface", "Os"), ("surface", "P"), ("surface", "dPdu"),
    ("surface", "dPdv"), ("surface", "N"), ("surface", "Ng"), ("surface", "u"),
    ("surface", "v"), ("surface", "du"), ("surface", "dv"), ("surface", "s"),
    ("surface", "t"), ("surface", "E"), ("surface", "I"), ("surface", "ncomps"),
    ("surface", "time"), ("surface", "dtime"), ("surface", "dPdtime"), ("surface", "Ci"),
    ("surface", "Oi"),
    ("light", "P"), ("light", "N"), ("light", "Ps"), ("light", "E"), ("light", "Cl"),
    ("light", "Ol"), ("light", "s"),
    ("displacement", "P"), ("displacement", "N"), ("displacement", "I"),
    ("displacement", "s"), ("displacement", "dPdu"),
    ("volume", "P"), ("volume", "I"), ("volume", "Ci"), ("volume", "Oi"), ("volume", "E"),
    ("imager", "P"), ("imager", "Ci"), ("imager", "Oi"), ("imager", "alpha"),
])
def test_each_shader_type_sees_its_globals(kind: str, name: str) -> None:
    g = B.GLOBALS[kind][name]
    fe = clean(f"{kind} k()\n{{\n    {g.type} x_ = {name};\n}}\n")
    (use,) = names(fe, name)
    assert use.sym.kind == "global" and use.ty == g.type and use.varying == g.varying


@pytest.mark.parametrize(("kind", "name"), [
    ("surface", "Ps"), ("surface", "alpha"), ("displacement", "Ci"), ("displacement", "Cs"),
    ("light", "Ci"), ("light", "I"), ("imager", "N"), ("imager", "s"), ("volume", "N"),
])
def test_globals_of_other_shader_types_are_undeclared(kind: str, name: str) -> None:
    assert codes(f"{kind} k()\n{{\n    float x_ = comp({name}, 0);\n}}\n") == ["E3001"]


def test_read_only_globals_are_not_assignable_E3010() -> None:
    assert codes(surface("I = 1;")) == ["E3010"]
    assert codes(surface("s = 1;")) == ["E3010"]
    assert codes(surface("PI = 3;")) == ["E3010"]
    clean(surface("Ci = 1; Oi = 1; P = P; N = N; Cs = Cs; Os = Os;"))
    clean("displacement d(float Km = 0.1) { P += Km * normalize(N); "
          "N = calculatenormal(P); }")
    assert codes("light l() { P = 0; Cl = 1; }") == ["E3010"]


def test_L_and_Cl_only_inside_illuminance_E3008() -> None:
    fe = check(surface("vector x = L;"))
    (d,) = fe.diagnostics
    assert d.code == "E3008"
    assert d.message == "'L' is only available inside an illuminance loop"
    assert codes(surface("color x = Cl;")) == ["E3008"]
    assert codes(surface("color x = Ol;")) == ["E3008"]
    clean(surface("color C = 0; illuminance(P, N, PI/2) { C += Cl * Ol * (normalize(L) . N);"
                  " } Ci = C;"))
    # a function called from an illuminance loop still needs its own loop
    assert codes("color f() { return Cl; }\n" + surface("illuminance(P) { Ci = f(); }")) \
        == ["E3008"]


def test_L_in_a_light_only_inside_illuminate_or_solar_E3008() -> None:
    fe = check("light l() { vector x = L; Cl = 1; }")
    (d,) = fe.diagnostics
    assert d.code == "E3008" and d.args["where"] == "illuminate or solar"
    clean("light l(float intensity = 1; color lightcolor = 1)\n"
          "{ Cl = 0; illuminate(point \"shader\" (0, 0, 0)) Cl = intensity * lightcolor"
          " / (L . L); }")
    clean("light l() { solar(vector (0, 0, 1), 0) { Cl = length(L); } }")


def test_illuminance_with_category_and_forms() -> None:
    clean(surface('color C = 0;\n'
                  '    illuminance("specular", P, N, PI/2) C += Cl;\n'
                  '    illuminance("-diffuse", P) C += Cl;\n'
                  '    illuminance(P) C += Cl;\n'
                  '    Ci = C;'))
    assert codes(surface("illuminance(1, P) Ci = 1;")) == ["E3005"]
    assert codes(surface("illuminance(P, N, \"x\") Ci = 1;")) == ["E3005"]


def test_illuminate_and_solar_in_light_shaders_only_E3021() -> None:
    clean('light spot(float intensity = 1; point from = point "shader" (0, 0, 0);\n'
          '           vector axis = (0, 0, 1); float angle = 0.5)\n'
          "{ illuminate(from, axis, angle) { Cl = intensity / (L . L); } }")
    clean('light sun(vector direction = vector "world" (0, 0, -1))\n'
          "{ solar(direction, 0) Cl = 1; solar() Cl = 2; }")
    fe = check(surface("illuminate(P) { Ci = 1; }"))
    (d,) = fe.diagnostics
    assert d.code == "E3021" and d.message == "illuminate is only allowed in light shaders"
    assert codes(surface("solar() { Ci = 1; }")) == ["E3021"]
    assert codes("displacement d() { illuminate(P) { P = P; } }") == ["E3021"]


def test_illuminance_and_lighting_calls_not_in_light_shaders_E3021() -> None:
    assert codes("light l() { illuminance(P) { Cl = 1; } }") == ["E3021"]
    fe = check("light l() { Cl = diffuse(N); }")
    (d,) = fe.diagnostics
    assert d.code == "E3021" and d.message == "diffuse is only allowed in surface, volume shaders"
    assert codes("light l() { Cl = ambient(); }") == ["E3021"]


def test_top_level_functions_may_serve_any_shader_of_the_file() -> None:
    # a light first, then a surface: a helper using diffuse() serves the surface
    clean("color lit(normal n) { return diffuse(n); }\n"
          "light l() { Cl = 1; }\n" + surface("Ci = lit(N);"))
    assert codes("color lit(normal n) { return diffuse(n); }\n"
                 "light l() { Cl = lit(N); }\n") == ["E3021"]


# --------------------------------------------------------------------------- types


def test_float_promotes_to_triples_and_matrix() -> None:
    fe = clean(surface("color c = 1; point p = 0; vector v2 = 1; normal n = 0;"
                       " matrix m = 1; Ci = c;"))
    assert [decl_type(fe, n) for n in ("c", "p", "v2", "n", "m")] == [
        COLOR, POINT, VECTOR, NORMAL, MATRIX]


def test_point_vector_normal_convert_among_themselves() -> None:
    fe = clean(surface("vector a = P; normal b = a; point c = b; vector d = P - P;"
                       " point e = P + d; vector f = N ^ I; float g = N . I;"))
    assert init_type(fe, "d") == VECTOR  # point - point is a vector
    assert init_type(fe, "e") == POINT
    assert init_type(fe, "f") == VECTOR


def test_color_and_point_do_not_convert_E3005() -> None:
    fe = check(surface("color c = P;"))
    (d,) = fe.diagnostics
    assert d.code == "E3005" and d.message == "cannot convert point to color"
    assert codes(surface("point p = Cs;")) == ["E3005"]
    assert codes(surface('float f = "x";')) == ["E3005"]
    assert codes(surface("float f = Cs;")) == ["E3005"]
    assert codes(surface("string n = 1;")) == ["E3005"]
    assert codes(surface("matrix m = 1; color c = m;")) == ["E3005"]


def test_binary_operator_errors_E3006() -> None:
    fe = check(surface('float a = "x" + 1;'))
    (d,) = fe.diagnostics
    assert d.code == "E3006" and d.message == "operator '+' cannot be applied to string and float"
    assert codes(surface("float e = Cs . N;")) == ["E3006"]  # colour . normal
    assert codes(surface("float e = s . t;")) == ["E3006"]
    assert codes(surface('string a = "x"; float f = a < "y";')) == ["E3006"]
    assert codes(surface("float a = P < 1;")) == ["E3006"]
    assert codes(surface("float a[2] = {1, 2}; float b[2] = {3, 4}; float c = a + b;")) \
        == ["E3006"]
    assert codes(surface('float a = 1; a += "x";')) == ["E3006"]
    assert codes(surface('float a = s > 0.5 ? "a" : 0;')) == ["E3006"]
    clean(surface('string a = "x"; float e = a == "y"; color c = Cs ^ Os; Ci = c * e;'))


def test_unary_operator_errors_E3007() -> None:
    fe = check(surface('string x = "a"; float a = -x;'))
    (d,) = fe.diagnostics
    assert d.code == "E3007" and d.message == "operator '-' cannot be applied to string"
    assert codes(surface("float a = !P;")) == ["E3007"]
    clean(surface("float a = !(s > 0); vector v2 = -I; matrix m = 1; matrix n = -m;"))


def test_matrix_operations() -> None:
    fe = clean(surface('matrix m1 = 1, m2 = matrix "world" 1;\n'
                       "    matrix a = m1 / m2; matrix b = 1 / m1; matrix c = m1 * m2;\n"
                       "    matrix d = m1 * 2; matrix e = m1 + m2; float eq = m1 == m2;\n"
                       "    matrix z = 0;"))
    for n in "abcde":
        assert init_type(fe, n) == MATRIX
    assert init_type(fe, "eq") == FLOAT
    clean(surface("matrix m = (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1);"))
    assert codes(surface("matrix m = 1; point p = m * P;")) == ["E3006"]
    clean(surface('matrix m = 1; point p = transform(m, P); float d = determinant(m);'))


def test_arrays_with_fixed_length() -> None:
    fe = clean(surface("float a[3] = {1, 2, 3}; float b = a[0] + a[2]; a[1] = b;"
                       " color pal[2] = {color 1, color (1, 0, 0)}; Ci = pal[1] * b;",
                       "float w[2] = {0.5, 0.5}"))
    assert decl_type(fe, "a") == Type("float", 3)
    assert decl_type(fe, "w") == Type("float", 2)
    clean(surface("float a[2]; float g[]; float h[2]; h = a; g = a;"))
    assert codes(surface("float a[3]; float b[2]; b = a;")) == ["E3005"]


def test_array_initialiser_length_E3022() -> None:
    fe = check(surface("float a[3] = {1, 2};"))
    (d,) = fe.diagnostics
    assert d.code == "E3022"
    assert d.message == "array 'a' initialiser has 2 element(s); 3 expected"
    assert codes(surface("float a[3] = {};")) == ["E3022"]
    clean(surface("float grow[] = {1, 2, 3, 4};"))


def test_over_long_array_initialiser_is_truncated_W3013() -> None:
    # aqsl warned and dropped the extra values (issue 10); the dropped values are checked
    fe = check(surface("Ci = w[2];", "float w[3] = {1, 2, 3, 4, 5}"))
    (d,) = fe.diagnostics
    assert d.code == "W3013"
    assert d.message == ("array 'w' initialiser has 5 values; the 2 past its size 3 are "
                         "dropped")
    (decl,) = [n for n in A.walk(fe.program) if isinstance(n, A.Declarator) and n.name == "w"]
    assert len(decl.init.items) == 3 and decl.init.ty == Type("float", 3)
    assert codes(surface('float a[2] = {1, 2, "x"};')) == ["E3005", "W3013"]


def test_indexing_E3017() -> None:
    clean(surface("float x = P[0]; color c = 0; c[1] = x;"))
    fe = check(surface("float f = 1; float g = f[0];"))
    (d,) = fe.diagnostics
    assert d.code == "E3017" and d.message == "cannot index float"
    assert codes(surface('float f = "abc"[1];')) == ["E3017"]  # a channel only in texture()
    assert codes(surface("float a[2]; float b = a[\"x\"];")) == ["E3005"]


STRUCTS = """\
struct Ray
{
    point origin = 0;
    vector dir;
    float t[2];
}

Ray makeray(point o; vector d)
{
    Ray r;
    r->origin = o;
    r->dir = d;
    return r;
}
"""


def test_struct_field_access_with_arrow() -> None:
    fe = clean(STRUCTS + surface("Ray r = makeray(P, I); r->t[1] = 2; float x = r->t[0];"
                                 " vector d = r->dir; float l = length(r->origin); Ci = x;"))
    assert init_type(fe, "x") == FLOAT
    assert init_type(fe, "d") == VECTOR


def test_unknown_member_E3018() -> None:
    fe = check(STRUCTS + surface("Ray r; float x = r->q;"))
    (d,) = fe.diagnostics
    assert d.code == "E3018" and d.message == "'Ray' has no component or member 'q'"
    assert codes(surface("float f = 1; float g = f->x;")) == ["E3018"]


def test_tuple_components_E3023() -> None:
    fe = check(surface("point p = (1, 2);"))
    (d,) = fe.diagnostics
    assert d.code == "E3023"
    assert d.message == "wrong number of components: a tuple takes 3 or 16, got 2"
    fe = clean(surface("color c = (1, 0, 0); Ci = (0, 1, 0) * c;"))
    assert init_type(fe, "c") == COLOR


def test_void_variable_E3024() -> None:
    fe = check(surface("void x;"))
    (d,) = fe.diagnostics
    assert d.code == "E3024" and d.message == "the type of 'x' cannot be void"


def test_condition_must_be_float_E3015() -> None:
    assert codes(surface('if ("a") Ci = 1;')) == ["E3015"]
    assert codes(surface("while (P) Ci = 1;")) == ["E3015"]
    assert codes(surface("float i; for (i = 0; Cs; i += 1) Ci = 1;")) == ["E3015"]
    assert codes(surface("float a = Cs ? 1 : 0;")) == ["E3015"]
    clean(surface("if (s > 0.5 && t < 0.5 || !(s == t)) Ci = 1; if (s) Ci = 0;"))


def test_spaces_E3020_lists_the_known_ones() -> None:
    fe = check(surface('color c = color "hsx" (0, 0, 0);'))
    (d,) = fe.diagnostics
    assert d.code == "E3020" and d.message == "unknown space 'hsx' for color"
    assert fe.diagnostics[0].help_text == "known spaces: rgb, hsv, hsl, YIQ, xyz, XYZ, xyY"
    assert codes(surface('float f = float "world" 1;')) == ["E3020"]
    clean(surface('point p = point "shader" (s, t, 0); vector v2 = vector "world" (0, 0, 1);'
                  ' normal n = normal "object" (0, 0, 1); color h = color "hsv" (0.5, 1, 1);'
                  ' matrix m = matrix "camera" 1;'))


# --------------------------------------------------------------------------- overloads


def test_noise_return_type_follows_the_expected_type() -> None:
    fe = clean(surface("color c = noise(P); float f = noise(P); point p = noise(P);"
                       " vector w = noise(s, t); Ci = c * f;"))
    assert [c.ty for c in calls(fe, "noise")] == [COLOR, FLOAT, POINT, VECTOR]
    assert [c.target.ret for c in calls(fe, "noise")] == [COLOR, FLOAT, POINT, VECTOR]


def test_expected_type_reaches_through_assignments_operators_and_returns() -> None:
    fe = clean("color f() { extern point P; return noise(P); }\n"
               + surface("Ci = noise(P); Ci *= noise(P); Ci = 0.5 * noise(P * 2) + f();"
                         " float k = noise(P) * 2;"))
    assert [c.ty for c in calls(fe, "noise")] == [COLOR, COLOR, COLOR, COLOR, FLOAT]


def test_type_prefixed_calls() -> None:
    fe = clean(surface('color c = color noise(P); float f = float noise(P);\n'
                       '    float g = float texture("m", s, t); color h = color texture("m");\n'
                       '    Ci = c * f * g * h * color environment("sky", I);'))
    assert [c.ty for c in calls(fe, "noise")] == [COLOR, FLOAT]
    assert [c.ty for c in calls(fe, "texture")] == [FLOAT, COLOR]
    assert calls(fe, "environment")[0].ty == COLOR


def test_texture_channel_selection() -> None:
    fe = clean(surface('float f = texture("m"[1], s, t); color c = texture(name[0]);'
                       ' float sh = shadow("shad"[0], P); Ci = c * f * sh;',
                       'string name = "grid.tx"'))
    (first, second) = calls(fe, "texture")
    assert first.args[0].ty == STRING and first.target.ret == FLOAT
    assert second.target.ret == COLOR


def test_texture_on_an_array_of_names_indexes_the_array() -> None:
    params = 'string names[2] = {"a", "b"}; float nums[2] = {1, 2}'
    clean(surface("float f = texture(names[1], s, t); float g = texture(names[0][2]);"
                  " Ci = f * g;", params))
    # `nums[1]` is a float, not a texture name
    assert codes(surface("float f = texture(nums[1], s, t);", params)) == ["E3004"]


def test_wrong_overload_E3004_lists_candidates() -> None:
    fe = check(surface('float a = smoothstep("a", 1, 2);'))
    (d,) = fe.diagnostics
    assert d.code == "E3004"
    assert d.message == "no overload of 'smoothstep' takes (string, float, float)"
    assert d.help_text == ("candidates: float smoothstep(float, float, float); "
                           "color smoothstep(color, color, color)")
    assert codes(surface("float a = sin(1, 2);")) == ["E3004"]
    assert codes(surface("float a = length(Cs);")) == ["E3004"]
    assert codes("float f(float x) { return x; }\n" + surface("Ci = f(Cs);")) == ["E3004"]


def test_E3004_shows_a_name_value_list_as_such() -> None:
    # a built-in taking only "name", value pairs once printed as `getlights(, ...)`
    (d,) = check(surface('shader ls[] = getlights("category");')).diagnostics
    assert d.code == "E3004"
    assert d.help_text == 'candidates: shader[] getlights(..."name", value)'


def test_unknown_function_E3003() -> None:
    fe = check(surface("float a = noize(P);"))
    (d,) = fe.diagnostics
    assert d.code == "E3003" and d.message == "unknown function 'noize'"
    assert d.help_text == "did you mean 'noise'?"


def test_calling_a_variable_E3019() -> None:
    fe = check(surface("float a = 1; float b = a(2);"))
    (d,) = fe.diagnostics
    assert d.code == "E3019" and d.message == "'a' is not a function"


def test_user_functions_come_before_builtins() -> None:
    fe = clean("color diffuse(normal N) { return 1; }\n" + surface("Ci = diffuse(N);"))
    (call,) = calls(fe, "diffuse")
    assert isinstance(call.target, FunctionSym)
    # a user function that does not fit leaves the built-in overloads in play
    fe = clean("float noise(string x) { return 0; }\n" + surface("Ci = noise(P);"))
    assert isinstance(calls(fe, "noise")[0].target, B.Signature)


# --------------------------------------------------------------------------- uniform/varying


def test_varying_value_into_uniform_variable_E3009() -> None:
    fe = check(surface("", "float u0 = s"))
    (d,) = fe.diagnostics
    assert d.code == "E3009" and d.message == "a varying value cannot be assigned to uniform 'u0'"
    assert d.help_text == "declare 'u0' varying, or make the value uniform"
    # a uniform local is made varying instead (W3004); parameters are not
    assert codes(surface("uniform float a = 1; a = s;")) == ["W3004"]
    assert codes(surface("Kd = s;", "uniform float Kd = 1")) == ["E3009"]
    clean(surface("uniform float a = sin(1) + time; uniform float b = a * 2;"
                  " varying float c = a; Ci = c;"))


def varying_of(fe: FrontEnd, name: str) -> bool:
    (decl,) = [n for n in A.walk(fe.program) if isinstance(n, A.Declarator) and n.name == name]
    return decl.sym.varying


def test_uniform_local_receiving_a_varying_value_becomes_varying_W3004() -> None:
    # issue 10, case 1: the decision is on the Symbol before lowering, so every use of the
    # variable, including those checked before the store, is varying
    fe = check(surface("uniform color c = 0; float k = comp(c, 0);"
                       " c = color(random(), random(), random()); Ci = c * k;"))
    (d,) = fe.diagnostics
    assert d.code == "W3004" and d.args["name"] == "c"
    assert d.message == "uniform 'c' receives a varying value here; it is made varying"
    assert varying_of(fe, "c") and varying_of(fe, "k")
    assert all(n.varying for n in names(fe, "c"))
    assert codes(surface("uniform float a = noise(P);")) == ["W3004"]
    assert codes(surface("uniform color c = Cs;")) == ["W3004"]
    # it spreads: a uniform local that receives the promoted one becomes varying too
    fe = check(surface("uniform float a = 1; uniform float b = a; a = s; Ci = b;"))
    assert [d.code for d in fe.diagnostics] == ["W3004", "W3004"]
    assert varying_of(fe, "a") and varying_of(fe, "b")


def test_promoted_uniform_is_varying_in_the_ir() -> None:
    from rsl_bridge.api import translate_text
    from rsl_bridge.ir import nodes as N

    tr = translate_text(surface("uniform float i; float fw = s, n = 0;"
                                " for (i = 0; i < 4 && fw < 1; i += 1) { fw *= 2; n += 1; }"
                                " Ci = n + i;"))
    assert tr.ok and [d.code for d in tr.diagnostics] == ["W3004"]
    refs = [n for n in _ir_nodes(tr.shader) if isinstance(n, N.Ref) and n.var.name == "i"]
    assert len(refs) >= 4 and all(r.var.varying and r.varying for r in refs)


def _ir_nodes(node: object):
    """Every IR node under ``node`` (a generic walk over the dataclass fields)."""
    import dataclasses

    stack, seen = [node], set()
    while stack:
        n = stack.pop()
        if id(n) in seen:
            continue
        seen.add(id(n))
        if isinstance(n, list | tuple):
            stack.extend(n)
        elif dataclasses.is_dataclass(n) and not isinstance(n, type):
            yield n
            stack.extend(getattr(n, f.name) for f in dataclasses.fields(n))


def test_parameters_uniform_unless_declared_varying() -> None:
    assert codes(surface("Kd = s;", "float Kd = 1")) == ["E3009"]
    assert codes(surface("", "float Kd = s")) == ["E3009"]
    clean(surface("Kd = s;", "varying float Kd = 1"))
    fe = clean(surface("Ci = Kd * Km;", "float Kd = 1; varying float Km = 1"))
    kd, km = names(fe, "Kd")[0], names(fe, "Km")[0]
    assert not kd.varying and km.varying


def test_uniform_variable_under_varying_control_flow_E3009() -> None:
    fe = check(surface("if (s > 0.5) a = 2;", "float a = 1"))
    (d,) = fe.diagnostics
    assert d.code == "E3009"
    assert d.help_text == ("the assignment sits under varying control flow (a condition "
                           "that differs between points); declare 'a' varying")
    # a uniform local is made varying instead (W3004, issue 10); a parameter is not
    assert codes(surface("uniform float i; for (i = 0; i < s; i += 1) { }")) == ["W3004"]
    assert codes(surface("uniform float n = 0; while (s > n) n += 1;")) == ["W3004"]
    assert codes(surface("uniform float n = 0; illuminance(P) { n += 1; }")) == ["W3004"]
    assert codes(surface("if (s > 0.5) Kd = 2;", "float Kd = 1")) == ["E3009"]
    assert codes(surface("illuminance(P) { Kd += 1; }", "float Kd = 1")) == ["E3009"]
    clean(surface("uniform float a = 1; if (a > 0.5) a = 2; float b = 0; if (s > 0.5) b = 1;"
                  " uniform float i; for (i = 0; i < 3; i += 1) b += i; Ci = b;"))


def test_uniform_formal_takes_no_varying_argument_E3009() -> None:
    fn = "float f(uniform float x) { return x; }\n"
    fe = check(fn + surface("Ci = f(s);"))
    (d,) = fe.diagnostics
    assert d.code == "E3009" and d.args["name"] == "x"
    clean(fn + surface("Ci = f(1) + f(time);"))


def test_varying_value_back_through_an_output_argument_E3009() -> None:
    # into a uniform local: made varying (W3004); into a parameter: an error
    assert codes(surface("uniform float kr, kt; fresnel(I, N, 1.5, kr, kt);")) \
        == ["W3004", "W3004"]
    assert codes(surface("float kt; fresnel(I, N, 1.5, Kr, kt);", "float Kr = 0")) \
        == ["E3009"]
    clean(surface('uniform float r; attribute("identifier:name", r);'
                  ' uniform float res[2]; textureinfo("m", "resolution", res);'))
    assert codes(surface('uniform float r; if (s > 0.5) attribute("x", r);')) == ["W3004"]
    fns = "void f(output float a) { a = 1; }\nvoid g(output uniform float a) { a = 1; }\n"
    assert codes(fns + surface("uniform float u0; g(u0); f(u0);")) == ["W3004"]
    assert codes(fns + surface("g(Kd); f(Kd);", "float Kd = 1")) == ["E3009"]


def test_user_function_result_is_varying_when_its_body_reads_varying_state() -> None:
    fns = ("float px() { extern point P; return xcomp(P); }\n"
           "float twice(float x) { return 2 * x; }\n"
           "float rnd() { return random(); }\n"
           "float wrap() { return rnd(); }\n"
           "uniform float declared(float x) { return x; }\n")
    clean(fns + surface("uniform float a = twice(Kd); uniform float c = declared(Kd);",
                        "float Kd = 1"))
    # a varying result makes the uniform local varying (W3004); a parameter default errs
    assert codes(fns + surface("uniform float b = px();")) == ["W3004"]
    assert codes(fns + surface("uniform float b = wrap();")) == ["W3004"]
    assert codes(fns + surface("uniform float b = twice(s);")) == ["W3004"]
    assert codes(fns + surface("", "float b = twice(s)")) == ["E3009"]
    fe = ok(fns + surface("float x = px() + twice(1);"))
    px, tw = calls(fe, "px")[0], calls(fe, "twice")[-1]
    assert px.varying and not tw.varying


def test_varying_annotations_on_expressions() -> None:
    fe = clean(surface("float a = sin(Kd) + s; float b = arraylength(w);"
                       " uniform float c = sin(Kd); Ci = a + b + c;",
                       "float Kd = 1; float w[2] = {1, 2}"))
    sin_calls = calls(fe, "sin")
    assert not sin_calls[0].varying
    assert not calls(fe, "arraylength")[0].varying
    assert [n.varying for n in names(fe, "s")] == [True]


# --------------------------------------------------------------------------- outputs


def test_output_argument_needs_an_assignable_variable_E3016() -> None:
    fe = check(surface("setxcomp(P + P, 1);"))
    (d,) = fe.diagnostics
    assert d.code == "E3016"
    assert d.message == ("argument 1 of 'setxcomp' is an output and needs an assignable "
                         "variable")
    assert codes(surface("float kt; fresnel(I, N, 1.5, 1, kt);")) == ["E3016"]
    assert codes("void f(output float a) { a = 1; }\n" + surface("f(1);")) == ["E3016"]


def test_output_argument_that_is_read_only_E3010() -> None:
    fe = check(surface("fresnel(I, N, 1.5, s, t);"))
    assert [d.code for d in fe.diagnostics] == ["E3010", "E3010"]
    assert fe.diagnostics[0].message == "'s' is not assignable"
    assert codes(surface("float kt; fresnel(I, N, 1.5, PI, kt);")) == ["E3010"]


def test_output_formals() -> None:
    fns = ("void setup(output float a; output color c)\n"
           "{\n    a = 1;\n    c = color \"rgb\" (a, a, a);\n    return;\n}\n")
    clean(fns + surface("float a; color c; setup(a, c); Ci = c * a;"))
    clean(fns + surface("float a[2]; color c; setup(a[1], c); Ci = c;"))
    # an output must have the formal's type (point, vector and normal aside)
    assert codes(fns + surface("color a; color c; setup(a, c);")) == ["E3004"]
    clean("void f(output vector a) { a = 1; }\n" + surface("point p; f(p);"))
    clean(surface("point p = P; setxcomp(p, 1); color c; setcomp(c, 0, 1); Ci = c;"))


def test_output_argument_may_be_a_struct_field() -> None:
    clean("struct H { float kr; float kt; }\n"
          + surface("H h; fresnel(I, N, 1.5, h->kr, h->kt); Ci = h->kr;"))


def test_fixed_size_array_into_resizable_output_parameter() -> None:
    # attribute() and textureinfo() fill an array of any length (a colleague's report:
    # outputs matched exactly, so `float res[2]` was rejected)
    fe = clean(surface('float res[2]; float found = attribute("identifier:name", res);\n'
                       '    float r2[2]; textureinfo("m", "resolution", r2);\n'
                       '    matrix mm[1]; option("x", mm); Ci = found;'))
    (call,) = calls(fe, "attribute")
    assert call.target.params[1].type == Type("float", 0)
    clean(surface('float g[]; attribute("x", g); float one; attribute("x", one);'))
    # a user function's `output float a[]` takes any length too, but not another type
    fn = "void fill(output float a[]) { a[0] = 1; }\n"
    clean(fn + surface("float a[3]; fill(a); float g[]; fill(g);"))
    assert codes(fn + surface("color c[3]; fill(c);")) == ["E3004"]


def test_resizing_builtins_need_a_resizable_array() -> None:
    clean(surface("float g[]; resize(g, 3); push(g, 1); reserve(g, 8); float l = pop(g);"
                  " Ci = l + arraylength(g);"))
    assert codes(surface("float a[3]; push(a, 1);")) == ["E3004"]
    assert codes(surface("float a[3]; resize(a, 4);")) == ["E3004"]


# --------------------------------------------------------------------------- functions


def test_return_outside_a_function_E3011() -> None:
    fe = check(surface("return 1;"))
    (d,) = fe.diagnostics
    assert d.code == "E3011" and d.message == "return outside a function"


def test_function_must_return_E3012() -> None:
    fe = check("float f(float x) { x = 1; }\n" + surface("Ci = f(1);"))
    (d,) = fe.diagnostics
    assert d.code == "E3012" and d.message == "function 'f' must return float"
    # a bare return is reported where it stands, once
    fe = check("float f(float x) { return; }\n" + surface("Ci = f(1);"))
    assert [d.code for d in fe.diagnostics] == ["E3012"]
    assert fe.diagnostics[0].span.start == fe.pre.text.index("return")
    # a nested function's return is not the outer function's
    assert codes("float f() { float g() { return 1; } float x = g(); }\n"
                 + surface("Ci = f();")) == ["E3012"]
    clean("void f() { return; }\n" + surface("f();"))


def test_return_type_mismatch_E3005() -> None:
    fe = check('float f(float x) { return "a"; }\n' + surface("Ci = f(1);"))
    (d,) = fe.diagnostics
    assert d.code == "E3005" and d.message == "cannot convert string to float"
    assert codes("float f() { return color (1, 1, 1); }\n" + surface("Ci = f();")) \
        == ["E3005"]
    fe = check("void f(float x) { return 1; }\n" + surface("f(1);"))
    assert [d.code for d in fe.diagnostics] == ["E3005"]
    assert fe.diagnostics[0].message == "cannot convert float to void"
    clean("color f() { return 1; }\nvector g() { extern point P; return P; }\n"
          + surface("Ci = f() * g()[0];"))


def test_nested_functions() -> None:
    fe = clean(surface("float outer(float x) {\n"
                       "        float inner(float y) { return y * 2; }\n"
                       "        return inner(x);\n    }\n    Ci = outer(s);"))
    assert isinstance(calls(fe, "inner")[0].target, FunctionSym)
    # a nested function is not visible outside its enclosing function
    assert codes(surface("float outer(float x) { float inner(float y) { return y; }"
                         " return x; } Ci = inner(s);")) == ["E3003"]


def test_extern_reaches_an_enclosing_functions_variable() -> None:
    clean("float outer(float x)\n{\n    float k = 2;\n"
          "    float inner(float y) { extern float k; return y * k; }\n"
          "    return inner(x);\n}\n" + surface("Ci = outer(s);"))
    clean(surface("float k = 2; void g(float x) { extern float k; k = x; } g(s); Ci = k;"))


def test_enclosing_variable_without_extern_E3001_suggests_extern() -> None:
    fe = check(surface("float k = 2; float g(float x) { return x * k; } Ci = g(s);"))
    (d,) = fe.diagnostics
    assert d.code == "E3001"
    assert d.help_text == ("'k' belongs to an enclosing scope; add `extern float k;` to the "
                           "function body to use it")


def test_extern_of_a_global_needs_no_warning() -> None:
    clean("float f() { extern point P; extern uniform float time; return xcomp(P) * time; }\n"
          + surface("Ci = f();"))
    assert codes("float f() { extern point Q; return 0; }\n" + surface("Ci = f();")) \
        == ["E3001"]


def test_extern_with_the_wrong_type_E3025() -> None:
    fe = check("float f() { extern color P; return comp(P, 0); }\n" + surface("Ci = f();"))
    (d,) = fe.diagnostics  # once: uses of P are not reported again
    assert d.code == "E3025"
    assert d.message == "extern 'P' is declared color, but the variable is point"
    assert d.help_text == "declare it `extern point P;`"


def test_global_without_extern_warns_once_per_function_W3001() -> None:
    fe = check("float f() { float a = 0; if (a > 0) { a = xcomp(P); } a += ycomp(P);"
               " { a += zcomp(P); } return a; }\n" + surface("Ci = f();"))
    assert [d.code for d in fe.diagnostics] == ["W3001"]
    assert fe.ok
    # the warning's alias does not block a later local of that name
    fe = check("float f() { float a = 0; { a = xcomp(P); point P = 1; a += xcomp(P); }"
               " return a; }\n" + surface("Ci = f();"))
    assert [d.code for d in fe.diagnostics] == ["W3001"]
    # each function is warned about on its own
    assert codes("float f() { return xcomp(P); }\nfloat g() { return ycomp(P); }\n"
                 + surface("Ci = f() + g();")) == ["W3001", "W3001"]


def test_class_shaders_with_public_methods() -> None:
    fe = clean("class Layered(float Kd = 0.5; string layername = \"base\")\n"
               "{\n"
               "    varying color accum = 0;\n"
               "    uniform float count = 0;\n"
               "    public void begin() { accum = 0; count += 1; }\n"
               "    public void surface(output color Ci, Oi) {\n"
               "        Ci = accum * scale(Kd) * diffuse(N); Oi = Os;\n"
               "    }\n"
               "    public void displacement(output point P; output normal N) { P += N * Kd; }\n"
               "    float scale(float x) { return x * Kd; }\n"
               "}\n")
    assert fe.checked is not None
    info, disp = fe.checked.shaders  # surface and displacement methods: two shaders
    assert info.kind == "surface" and info.name == "Layered"
    assert [p.name for p in info.params] == ["Kd", "layername"]
    assert disp.kind == "displacement" and disp.name == "Layered_displacement"
    assert disp.params == info.params


def test_class_method_named_after_a_shader_type_runs_as_that_type() -> None:
    clean("class Lamp(float intensity = 1)\n{\n"
          "    public void light(output vector L; output color Cl) {\n"
          "        illuminate(point \"shader\" (0, 0, 0)) { Cl = intensity / (Ps . Ps); }\n"
          "    }\n"
          "    public void surface(output color Ci, Oi) { Ci = diffuse(N); Oi = Os; }\n"
          "}\n")
    assert codes("class C(float k = 1)\n{\n"
                 "    public void surface(output color Ci, Oi) { illuminate(P) { Ci = 1; } }\n"
                 "}\n") == ["E3021"]


# --------------------------------------------------------------------------- loops


def test_break_outside_a_loop_E3013() -> None:
    fe = check(surface("break;"))
    (d,) = fe.diagnostics
    assert d.code == "E3013" and d.message == "'break' used outside a loop"
    assert codes(surface("continue;")) == ["E3013"]
    assert codes(surface("if (s > 0) break;")) == ["E3013"]
    # a nested function does not see the loops around it
    assert codes(surface("float i; for (i = 0; i < 2; i += 1) {"
                         " void f() { break; } f(); }")) == ["E3013"]


def test_break_level_beyond_the_loops_E3014() -> None:
    fe = check(surface("float i, j;\n    for (i = 0; i < 2; i += 1)\n"
                       "        for (j = 0; j < 2; j += 1)\n            break 3;"))
    (d,) = fe.diagnostics
    assert d.code == "E3014"
    assert d.message == "break/continue level 3 exceeds the 2 enclosing loop(s)"
    assert codes(surface("float i = 0; while (i < 1) { i += 1; continue 2; }")) == ["E3014"]
    clean(surface("float i, j; for (i = 0; i < 2; i += 1) for (j = 0; j < 2; j += 1)"
                  " { if (j > i) continue 2; if (i * j > 6) break 2; }"))
    clean(surface("illuminance(P) { if (s > 0.5) break; Ci += Cl; }"))


# --------------------------------------------------------------------------- warnings


def test_unused_result_of_a_builtin_W3003() -> None:
    fe = check(surface("normalize(N); float r; attribute(\"x\", r); printf(\"x\");"))
    assert fe.ok
    (d,) = fe.diagnostics
    assert d.code == "W3003" and d.message == "the result of 'normalize' is not used"
    # user functions may work through outputs and externs: no warning
    clean("float f() { extern color Ci; Ci = 1; return 0; }\n" + surface("f();"))


# --------------------------------------------------------------------------- other inputs


def test_light_volume_displacement_imager_shaders() -> None:
    clean("light pointlight(float intensity = 1; color lightcolor = 1;\n"
          '                 point from = point "shader" (0, 0, 0))\n'
          "{ illuminate(from) Cl = intensity * lightcolor / (L . L); }")
    clean("light ambientlight(float intensity = 1; color lightcolor = 1)\n"
          "{ Cl = intensity * lightcolor; }")
    clean("volume fog(color atmcolor = 1; float mindistance = 1)\n"
          "{ Ci = mix(Ci, atmcolor, 1 - exp(-length(I) / mindistance)); Oi = 1; }")
    clean("imager bg(color background = 0) { Ci = Ci * alpha + background * (1 - alpha); }")
    clean("displacement bumpy(float Km = 0.1)\n"
          "{ P += Km * noise(P) * normalize(N); N = calculatenormal(P); }")


def test_gather_and_coshader_handles() -> None:
    clean(surface('color hc = 0; gather("illuminance", P, N, PI/2, 16, "surface:Ci", hc)'
                  " { Ci += hc; } else { Ci += 1; }"))
    # no co-shader is present: the handle is null (W4011) and what it reaches gives 0
    assert codes(surface('shader sh = getshader("x"); shader all[] = getshaders();'
                         " float n = arraylength(all); float k = sh->Kd; "
                         "sh->surface(Ci, Oi);")) == ["W4011", "W4012", "W4012"]


def test_pairs_need_an_even_count_of_name_value_arguments() -> None:
    """filterstep(edge, s1, s2) is the two-value form, not (edge, s1) plus an odd pair."""
    from rsl_bridge.pipeline import front_end_text
    from rsl_bridge.syntax import ast as A

    fe = front_end_text("surface f() { float a = filterstep(0.5, s, t); "
                        'float b = filterstep(0.5, s, "width", 2); Ci = a + b; }', "f.sl")
    assert fe.ok, [d.message for d in fe.diagnostics]
    calls = [n for n in A.walk(fe.program) if isinstance(n, A.Call) and n.name == "filterstep"]
    assert [len(c.target.params) for c in calls] == [3, 2]


# --------------------------------------------------------------------------- leniencies
# Issue 10 (docs/compat.md): what PRMan, BMRT, Aqsis or Pixie accepted is accepted, with
# the W-code that says what was assumed; what every compiler rejected stays an error.


def test_casts_between_colour_and_point_like_W3005() -> None:
    fe = check(surface("vector V = -I; color a = color(N); color b = color(V);"
                       " point q = point(Cs); Ci = a + b + color(P) + color(q);"))
    assert [d.code for d in fe.diagnostics] == ["W3005"] * 5
    assert fe.diagnostics[0].message == "cast from normal to color: the components are copied " \
                                        "unchanged"
    assert init_type(fe, "a") == COLOR and init_type(fe, "q") == POINT
    # the implicit conversion stays an error, and so does a cast from a matrix or a string
    assert codes(surface("color c = P;")) == ["E3005"]
    assert codes(surface("matrix m = 1; color c = color(m);")) == ["E3005"]
    assert codes(surface('color c = color("x");')) == ["E3005"]


def test_comp_and_setcomp_on_points_W3006() -> None:
    fe = check(surface("float x = comp(P, 0); vector v = I; setcomp(v, 1, x);"
                       " normal n = N; Ci = comp(n, 2) + comp(v, 1);"))
    assert [d.code for d in fe.diagnostics] == ["W3006"] * 4
    assert fe.diagnostics[0].message == ("'comp' on a point: the point's components are used "
                                         "as a colour's")
    comp_p = calls(fe, "comp")[0]
    assert isinstance(comp_p.target, B.Signature) and comp_p.target.params[0].type == POINT
    assert comp_p.ty == FLOAT
    # the colour and matrix forms are unchanged and other argument lists still fail
    clean(surface("float x = comp(Cs, 0); matrix m = 1; float y = comp(m, 0, 1);"
                  " Ci = x + y;"))
    assert codes(surface("float x = comp(P, 0, 1);")) == ["E3004"]
    assert codes(surface("setcomp(P, 0);")) == ["E3004"]
    assert codes(surface('float x = comp(P, "a");')) == ["E3004"]


def test_colour_pow_and_mix_W3007() -> None:
    fe = check(surface("color g = pow(Cs, 1 / 2.2); color m = mix(Cs, Os, Cs);"
                       " Ci = g + m + pow(Cs, Os);"))
    assert [d.code for d in fe.diagnostics] == ["W3007"] * 3
    pow_c = calls(fe, "pow")[0]
    assert pow_c.ty == COLOR and [p.type for p in pow_c.target.params] == [COLOR, COLOR]
    mix_c = calls(fe, "mix")[0]
    assert mix_c.ty == COLOR and [p.type for p in mix_c.target.params] == [COLOR] * 3
    # float forms are untouched; points are not colours
    clean(surface("float f = pow(s, 2); color c = mix(Cs, Os, 0.5); Ci = c * f;"))
    assert calls(check(surface("float f = pow(s, 2);")), "pow")[0].ty == FLOAT
    assert codes(surface("point q = pow(P, 2);")) == ["E3004"]
    assert codes(surface("color c = mix(Cs, P, Cs);")) == ["E3004"]
    assert codes(surface("float f = pow(s);")) == ["E3004"]


def test_L_in_lights_W3008_W3009() -> None:
    # an ambient light's `L = 0;`: nothing to set; the statement keeps only its value
    fe = check("light amb(float intensity = 1) { Cl = intensity; L = 0; }")
    (d,) = fe.diagnostics
    assert d.code == "W3008"
    (stmt,) = [n for n in A.walk(fe.program) if isinstance(n, A.ExprStmt)
               and isinstance(n.expr, A.FloatLit)]
    assert stmt.expr.value == 0
    # uberlight-style: L assigned inside illuminate
    fe = check("light l(point from = 0) { illuminate(from) { L = Ps - from; Cl = 1; } }")
    assert [d.code for d in fe.diagnostics] == ["W3009"]
    assert codes("light l() { solar(vector(0, 0, 1), 0) { L = vector(0, 0, 1); Cl = 1; } }") \
        == ["W3009"]
    # still errors: reading L outside, a value that is no vector, L in a surface, P in a light
    assert codes("light l() { vector x = L; Cl = 1; }") == ["E3008"]
    assert codes('light l() { L = "x"; Cl = 1; }') == ["E3005", "W3008"]
    assert codes(surface("L = 0;")) == ["E3008", "E3010"]
    assert codes("light l() { P = 0; Cl = 1; }") == ["E3010"]


def test_alpha_assigned_in_an_imager_is_plain_rsl() -> None:
    """alpha is an imager's writable global (RISpec 3.2 table 12.5; it was leniency W3010
    before the reference could run imagers)."""
    fe = check("imager bg(color bgcolor = 1) { Ci += (1 - alpha) * bgcolor; Oi = 1; alpha = 1; }")
    assert fe.diagnostics == []
    assert codes(surface("alpha = 1;")) == ["E3001"]
    assert codes("imager bg() { time = 1; }") == ["E3010"]


def test_eye_is_camera_space_W3011() -> None:
    fe = check(surface('point a = point "eye" (0, 0, 1); point b = transform("eye", P);'
                       ' matrix m = matrix "eye" 1; Ci = comp(m, 0, 0) * xcomp(a + b);'))
    assert [d.code for d in fe.diagnostics] == ["W3011"] * 3
    assert codes(surface('color c = color "eye" (1, 0, 0);')) == ["E3020"]
    assert codes(surface('point p = point "eyes" (1, 0, 0);')) == []  # a named space


def test_named_coordinate_systems_are_accepted_W3016_near_a_standard_name() -> None:
    clean(surface('point a = transform("projector", P); vector b = vtransform("shadowcamera",'
                  ' "world", I); normal c = ntransform("lightsource", N);'
                  ' point d = point "projector" (0, 0, 0); matrix m = matrix "projector" 1;'
                  ' Ci = xcomp(a + b + c + d) * comp(m, 0, 0);'))
    fe = check(surface('point p = point "wrld" (0, 0, 0); point q = transform("objetc", P);'
                       ' Ci = color(p + q);'))
    w = [d for d in fe.diagnostics if d.code == "W3016"]
    assert [d.message for d in w] == [
        "'wrld' is not a standard space: it is taken as a named coordinate system",
        "'objetc' is not a standard space: it is taken as a named coordinate system"]
    assert w[0].help_text.startswith("did you mean 'world'?")
    assert w[1].help_text.startswith("did you mean 'object'?")


def test_literals_outside_float32_warn_W3014() -> None:
    """Cycles computes in float32: 1e39 is infinite there and 1e-50 is 0, while the
    float64 reference keeps both (issue: an all-black pixel where the reference is finite)."""
    from rsl_bridge.pipeline import front_end_text

    fe = front_end_text("surface s() { float a = 1e39; float b = 1e-50; float c = 3e38;\n"
                        "  Ci = a * b * c; }", "s.sl")
    w = [d for d in fe.diagnostics if d.code == "W3014"]
    assert fe.ok and len(w) == 2
    assert "infinite" in w[0].message and "1e39" in w[0].message
    assert "where it is 0" in w[1].message


def test_a_named_space_missing_from_the_rig_W3015_at_its_first_use() -> None:
    """The checker records where a named space is first used; the translation warns there
    when the rig has no [coordsys] entry for it (it must come from the scene)."""
    from rsl_bridge.api import translate_text
    from rsl_bridge.rig import Rig

    src = surface('point a = transform("projector", P); point b = point "projector" (0, 0, 1);'
                  ' Ci = xcomp(a + b);')
    tr = translate_text(src, "t.sl")
    (d,) = tr.diagnostics
    assert d.code == "W3015" and tr.smap.locate(d.span.start).line_col == (3, 25)
    rig = Rig.from_toml_text('[coordsys.projector]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\n')
    assert translate_text(src, "t.sl", lights=rig).diagnostics == []


def test_co_shader_handles_E3030_E3031_E3032(tmp_path: Path) -> None:
    """Co-shaders are resolved at translation time (sema/coshaders.py): getshader() takes
    a constant name (E3030), a co-shader is a class (E3031), and the co-shaders present
    agree on the type of a method they share (E3032)."""
    from rsl_bridge.pipeline import Options

    stripes = Path(__file__).parent / "shaders" / "coshaders" / "stripes.sl"
    here = Options(coshaders={"p": stripes})
    fe = front_end_text('surface s(string n = "p") { shader h = getshader(n); Ci = 0; }',
                        "s.sl", here)
    assert [d.code for d in fe.diagnostics] == ["E3030"]
    assert "constant string" in fe.diagnostics[0].message
    fe = front_end_text('surface s() { shader h = getshader("p"); Ci = h->tint(Cs); '
                        'float x = h->phase; Oi = h != null; }', "s.sl", here)
    assert fe.ok and fe.diagnostics == []
    (tint,) = [e for e in _arrows(fe) if e.member == "tint"]
    assert tint.ty == COLOR and [c.handle for c, _ in tint.target] == ["p"]
    plain = tmp_path / "plain.sl"
    plain.write_text("surface plain() { Ci = 1; }\n")
    fe = front_end_text("surface s() { Ci = 1; }", "s.sl", Options(coshaders={"p": plain}))
    assert [d.code for d in fe.diagnostics] == ["E3031"]
    grey = tmp_path / "grey.sl"
    grey.write_text("class grey() { public float tint(color c) { return 0.5; } }\n")
    fe = front_end_text("surface s() { shader h = getshader(\"p\"); Ci = h->tint(Cs); }",
                        "s.sl", Options(coshaders={"p": stripes, "q": grey}))
    assert [d.code for d in fe.diagnostics] == ["E3032"]


def test_handle_queries_E3033_E3034_and_fetch_cycles_E3035(tmp_path: Path) -> None:
    """getvar/hasvar/hasmethod name a member or method as a literal (E3033), getlights()
    takes only a literal category (E3034), and a co-shader may not fetch itself, nor one
    that fetches it back (E3035, at the call closing the cycle, in that file)."""
    from rsl_bridge.pipeline import Options
    from rsl_bridge.rig import Light, Rig

    stripes = Path(__file__).parent / "shaders" / "coshaders" / "stripes.sl"
    here = Options(coshaders={"p": stripes})
    fe = front_end_text('surface s(string n = "phase") { shader h = getshader("p");\n'
                        "  Ci = hasvar(h, n) + hasmethod(h, \"tint\"); }", "s.sl", here)
    (d,) = fe.diagnostics
    assert d.code == "E3033" and "hasvar()" in d.message
    assert fe.smap.locate(d.span.start).line_col == (2, 18)  # the name n
    rig = Rig([Light("key", "pointlight", category="front")])
    fe = front_end_text('surface s(string c = "front") { shader l[] = getlights("category",'
                        " c); Ci = 0; }", "s.sl", Options(rig=rig))
    assert [d.code for d in fe.diagnostics] == ["E3034"]
    fe = front_end_text('surface s() { shader l[] = getlights("category", "front");\n'
                        '  Ci = l[0]->intensity + hasmethod(l[0], "light"); }', "s.sl",
                        Options(rig=rig))
    assert fe.ok and fe.diagnostics == [] and fe.checked.fetched == {"light:key"}
    loop = tmp_path / "loop.sl"
    loop.write_text('class loop() {\n  public color tint(color c) {\n'
                    '    shader me = getshader("p");\n    return me->tint(c);\n  }\n}\n')
    fe = front_end_text("surface s() { Ci = 1; }", "s.sl", Options(coshaders={"p": loop}))
    (d,) = fe.diagnostics
    assert d.code == "E3035" and "p -> p" in d.message
    assert d.origin[0].name.endswith("loop.sl") and d.origin[1] > 0


def _arrows(fe: FrontEnd) -> list[A.Arrow]:
    from dataclasses import fields

    out, stack = [], [fe.program]
    while stack:
        n = stack.pop()
        if isinstance(n, list):
            stack.extend(n)
        elif isinstance(n, A.Node):
            if isinstance(n, A.Arrow):
                out.append(n)
            stack.extend(getattr(n, f.name) for f in fields(n) if f.name not in ("span", "ty"))
    return out


# ------------------------------------------------------- the per-process shared tables


def _global_symbols(fe: FrontEnd) -> dict[str, object]:
    """name -> Symbol of every global a checked program's names refer to."""
    assert fe.program is not None
    return {n.name: n.sym for n in A.walk(fe.program)
            if isinstance(n, A.Name) and n.sym is not None and n.sym.kind == "global"}


def test_each_check_makes_its_own_globals_from_the_shared_table() -> None:
    """The globals' lazy table (typecheck._lazy_globals, one per shader kind) is shared by
    every check and never changed: each check makes its own Symbols, with uids of its
    own, and what one check does to its symbols does not reach the next."""
    from rsl_bridge.sema import typecheck as T

    table = T._lazy_globals("surface")
    before = {name: (dict(attrs), k) for name, (attrs, k) in table.items()}
    text = surface("Ci = Cs * Os; Oi = Os;")
    first, second = _global_symbols(ok(text)), _global_symbols(ok(text))
    assert set(first) == {"Ci", "Cs", "Os", "Oi"} == set(second)
    for name in first:
        assert first[name] is not second[name]
        assert first[name].uid != second[name].uid
    first["Cs"].varying = not first["Cs"].varying  # (a later check must not see it)
    assert _global_symbols(ok(text))["Cs"].varying == second["Cs"].varying
    assert {name: (dict(attrs), k) for name, (attrs, k) in table.items()} == before
    assert T._lazy_globals("light") is not table and "L" in T._lazy_globals("light")


def test_the_constants_follow_the_builtins_table(monkeypatch: pytest.MonkeyPatch) -> None:
    """The constants' shared table (typecheck._lazy_constants) is keyed on the contents
    of builtins.CONSTANTS: a constant added there is declared, one taken away is not."""
    text = surface("float x = TAU; Ci = x;")
    assert "E3001" in codes(text)
    monkeypatch.setitem(B.CONSTANTS, "TAU", FLOAT)
    fe = ok(text)
    sym = next(n.sym for n in A.walk(fe.program) if isinstance(n, A.Name) and n.name == "TAU")
    assert (sym.kind, sym.type, sym.varying, sym.writable, sym.uid) == (
        "constant", FLOAT, False, False, 0)
    monkeypatch.delitem(B.CONSTANTS, "TAU")
    assert "E3001" in codes(text)


def test_the_remembered_builtin_choice_is_keyed_on_every_type() -> None:
    """A built-in call's choice is remembered per (name, argument types, expected type)
    (calls._BUILTIN_CHOICE), and whether the table takes a lenient built-in's arguments
    per name and argument types (lenient._TABLE_FITS): each program's choices and
    diagnostics are those made with the memos empty,
    whatever calls filled it before; a fixed-length array and a resizable one, a scalar
    and an array, and each expected type are told apart (calls._choice_key)."""
    from rsl_bridge.sema import calls as C
    from rsl_bridge.sema import lenient as L

    programs = [
        surface("float b[]; push(b, 1); Ci = 0;"),
        surface("float a[3] = {1, 2, 3}; push(a, 1); Ci = 0;"),
        surface("color c = noise(P); Ci = c;"),
        surface("float f = noise(P); Ci = f;"),
        surface("vector v = noise(P); Ci = color(v);"),
        surface("point q = noise(1); Ci = color(q);"),
        surface("float g = noise(1); Ci = g;"),
        surface("float n = abs(-1); Ci = n;"),
        surface("color m = abs(Cs); Ci = m;"),
        surface("color k = mix(Cs, Os, 0.5); Ci = k;"),
        surface("color k = mix(Cs, Os, Cs); Ci = k;"),  # W3007: a derived signature
        surface("float x = comp(P, 0); Ci = x;"),  # W3006
        surface("float y = comp(Cs, 0); Ci = y;"),
        surface("float z = pow(2, 3); Ci = z;"),
        surface("color w = pow(Cs, 2); Ci = w;"),  # W3007
    ]

    def answers(text: str) -> tuple[list[str], list[str]]:
        fe = check(text)
        targets = [str(c.target and (c.target.ret, [p.type for p in c.target.params]))
                   for c in A.walk(fe.program) if isinstance(c, A.Call)]
        return [d.code for d in fe.diagnostics], targets

    alone = []
    for text in programs:
        C._BUILTIN_CHOICE.clear()
        L._TABLE_FITS.clear()
        alone.append(answers(text))
    assert alone[1][0] == ["E3004"] and alone[0][0] == []  # (push takes only T[])
    assert [a[0] for a in alone[-6:]] == [[], ["W3007"], ["W3006"], [], [], ["W3007"]]
    for order in (programs, programs[::-1]):
        C._BUILTIN_CHOICE.clear()
        L._TABLE_FITS.clear()
        warm = {text: answers(text) for text in order}
        assert [warm[text] for text in programs] == alone
    key = C._choice_key
    assert len({key("f", [FLOAT], None), key("f", [Type("float", 3)], None),
                key("f", [Type("float", 0)], None), key("f", [FLOAT], FLOAT),
                key("f", [FLOAT], Type("float", 3)), key("g", [FLOAT], None),
                key("f", [FLOAT, FLOAT], None), key("f", [COLOR], None)}) == 8
    assert key("f", [Type("float", 3)], Type("color")) == key("f", [Type("float", 3)], COLOR)


def _reference_binary_result(op: str, a: Type, b: Type) -> Type | None:
    """types.binary_result as it was written on Type's properties and ``==`` (before it
    read the fields directly), the reference for the test below."""
    from rsl_bridge.sema.types import ERROR, can_convert

    if a == ERROR or b == ERROR:
        return ERROR
    if a.is_array or b.is_array:
        return None
    if op in ("&&", "||", "<", ">", "<=", ">="):
        return FLOAT if a.is_float and b.is_float else None
    if op in ("==", "!="):
        return FLOAT if a == b or can_convert(a, b) or can_convert(b, a) else None
    if op == ".":
        ok = a.is_triple and b.is_triple and (a.base == "color") == (b.base == "color")
        return FLOAT if ok else None
    if op == "^":
        if a.is_pointlike and b.is_pointlike:
            return VECTOR
        return COLOR if a.base == "color" and b.base == "color" else None
    if "string" in (a.base, b.base):
        return None
    if "matrix" in (a.base, b.base):
        both = a.base in ("matrix", "float") and b.base in ("matrix", "float")
        return MATRIX if both and op in ("*", "/", "+", "-") else None
    if op not in ("+", "-", "*", "/"):
        return None
    if a == b:
        return a
    if a.is_float and b.is_triple:
        return b
    if b.is_float and a.is_triple:
        return a
    if a.is_pointlike and b.is_pointlike:
        return POINT if "point" in (a.base, b.base) else VECTOR
    return None


def test_binary_result_agrees_with_its_reference() -> None:
    """Every operator on every pair of the checker's types (scalars, arrays of each
    length kind, the error type, a struct): the operator table read on the types'
    fields gives what the same rules on Type's properties give."""
    from rsl_bridge.sema.types import ERROR, binary_result

    bases = ("float", "point", "vector", "normal", "color", "matrix", "string", "void",
             "shader", "mystruct")
    types = [ERROR, Type("<error>", 2), *(Type(b, n) for b in bases for n in (None, 0, 3))]
    ops = ("+", "-", "*", "/", "&&", "||", "==", "!=", "<", ">", "<=", ">=", ".", "^", "%")
    for op in ops:
        for a in types:
            for b in types:
                assert binary_result(op, a, b) == _reference_binary_result(op, a, b), (op, a, b)


def test_binary_operators_type_as_the_operator_table_says() -> None:
    """``a OP b`` for every operator and every pair of scalar types: the checker's type
    (which it finds without ``binary_result`` for the commonest operands) is the table's
    (``point - point`` a vector), and E3006 exactly where the table has no entry."""
    from rsl_bridge.sema.types import binary_result

    names = ("float", "point", "vector", "normal", "color", "matrix", "string")
    ops = ("+", "-", "*", "/", "&&", "||", "==", "!=", "<", ">", "<=", ">=", ".", "^")
    for left in names:
        for right in names:
            decls = f"{left} a; {right} b; "
            fe = check(surface(decls + " ".join(f"a {op} b;" for op in ops)))
            binaries = [n for n in A.walk(fe.program) if isinstance(n, A.Binary)]
            errors = [d for d in fe.diagnostics if d.code == "E3006"]
            want = [binary_result(op, BY[left], BY[right]) for op in ops]
            want = [VECTOR if (op, left, right) == ("-", "point", "point") else w
                    for op, w in zip(ops, want, strict=True)]
            assert [b.op for b in binaries] == list(ops)
            assert len(errors) == want.count(None), (left, right)
            for b, w in zip(binaries, want, strict=True):
                assert b.ty == (w if w is not None else Type("<error>")), (b.op, left, right)


BY = {t.base: t for t in (FLOAT, POINT, VECTOR, NORMAL, COLOR, MATRIX, STRING)}


def test_a_braced_branch_is_one_scope() -> None:
    """A branch or loop body in braces is checked in the block's own scope (the
    branch's, which would stay empty, is not made): its names clash among themselves,
    shadow the enclosing ones and end with it, as in C."""
    assert codes(surface("if (u > 0) { float x = 1; float x = 2; } Ci = 0;")) == ["E3002"]
    assert codes(surface("float x = 0; if (u > 0) { float x = 1; Ci = x; } else "
                         "{ float x = 2; Ci = x; } Ci += x;")) == []
    assert codes(surface("while (u > 0) { float y = 1; } Ci = y;")) == ["E3001"]
    assert codes(surface("for (;;) { float z = 1; break; } if (u > 0) float z = 2;"
                         " Ci = 0;")) == []


@pytest.mark.parametrize("text, what", [
    ("0", None), ("0.0", None), ("1", None), ("1e-45", None), ("7.1e-46", None),
    ("7e-46", "0"), ("1e-50", "0"), ("3.4028234663852886e38", None), ("3.4028235e38", "infinite"),
    ("3.5e38", "infinite"), ("1e400", "infinite")])
def test_W3014_at_the_float32_limits(text: str, what: str | None) -> None:
    """A literal is typed in check_expr itself unless it warns: the warning still comes
    exactly where float32 makes it infinite (beyond its largest finite value) or 0 (below
    half its smallest denormal), and nowhere else."""
    fe = check(surface(f"float a = {text}; Ci = a;"))
    warned = [d for d in fe.diagnostics if d.code == "W3014"]
    assert fe.ok and len(warned) == (what is not None)
    if what is not None:
        assert ("infinite" if what == "infinite" else "where it is 0") in warned[0].message
