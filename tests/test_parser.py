"""Front end tests: lexer + parser, the AST dump and the RSL printer.

Constructs follow the RenderMan Interface Specification 3.2, chapters 11-15 (shader
types, parameters, statements, lighting constructs, expressions) and the RSL 2.0 notes
(shader objects, co-shaders, structs, resizable arrays). Tree shapes are checked through
``dump``; every construct snippet and every seed shader also goes through the round trip
parse -> to_rsl -> parse and must give the same dump. Diagnostics are compared as the full
rendered text.
"""

from __future__ import annotations

import random
import sys
import textwrap
from pathlib import Path

import pytest

from rsl_bridge.diagnostics import Reporter
from rsl_bridge.diagnostics.render import render_all_text
from rsl_bridge.source import SourceFile, SourceMap, Span
from rsl_bridge.syntax import ast as A
from rsl_bridge.syntax.dump import dump, to_rsl
from rsl_bridge.syntax.lexer import tokenize
from rsl_bridge.syntax.parser import BINARY_LEVELS, parse

SEED = Path(__file__).parent / "seed"
SEED_SHADERS = sorted(SEED.glob("*.sl"))


# --------------------------------------------------------------------------- helpers


def parse_text(text: str) -> tuple[A.Program, Reporter]:
    reporter = Reporter()
    program = parse(tokenize(text, reporter), text, reporter)
    return program, reporter


def parse_ok(text: str) -> A.Program:
    program, reporter = parse_text(text)
    assert not reporter.items, rendered(text, reporter)
    return program


def rendered(text: str, reporter: Reporter, name: str = "test.sl") -> str:
    return render_all_text(reporter.items, SourceMap.identity(SourceFile(name, text)))


def diagnostics(text: str, name: str = "test.sl") -> str:
    _, reporter = parse_text(text)
    return rendered(text, reporter, name)


def codes(text: str) -> list[str]:
    return [d.code for d in parse_text(text)[1].items]


def body(stmts: str) -> list[A.Stmt]:
    """The statements of a surface shader whose body is ``stmts``."""
    shader = parse_ok(f"surface t()\n{{\n{stmts}\n}}\n").items[0]
    assert isinstance(shader, A.ShaderDef) and shader.body is not None
    return shader.body.stmts


def body_dump(stmts: str) -> str:
    return "\n".join(dump(s) for s in body(stmts))


def expr(source: str) -> A.Expr:
    """The expression ``source``, parsed as the right side of an assignment."""
    (stmt,) = body(f"x = ({source});")
    assert isinstance(stmt, A.ExprStmt) and isinstance(stmt.expr, A.Assign)
    assert stmt.expr.value is not None
    return stmt.expr.value


def expr_dump(source: str) -> str:
    return dump(expr(source))


def assert_round_trip(text: str) -> None:
    """parse -> to_rsl -> parse gives the same tree, and printing is then a fixed point."""
    first = parse_ok(text)
    printed = to_rsl(first)
    second = parse_ok(printed)
    assert dump(second) == dump(first), printed
    assert to_rsl(second) == printed


def dedent(text: str) -> str:
    return textwrap.dedent(text).strip("\n")


# --------------------------------------------------------------------------- snippets
# Each construct snippet is checked for its tree shape below and by the round trip.

SHADER_BODIES = {
    "surface": "Oi = Os; Ci = Os * Cs * diffuse(faceforward(normalize(N), I));",
    "displacement": "P += Km * normalize(N); N = calculatenormal(P);",
    "light": "illuminate (from) Cl = intensity * lightcolor / (L . L);",
    "volume": "Ci = mix(Ci, atmcolor, 1 - exp(-length(I) / mindistance)); Oi = 1;",
    "imager": "Ci = Ci * alpha + background * (1 - alpha); Oi = 1;",
    "transformation": 'P = transform("shader", "world", P);',
}

CLASS_SHADER = """\
class Layered(float Kd = 0.5; string layername = "base")
{
    varying color accum = 0;
    uniform float count = 0, total;
    shader m_layers[];

    public void construct() { m_layers = getshaders(); }
    public void begin() { accum = 0; count += 1; }
    public void prelighting(output color Ci, Oi) { accum = Cs; }
    public void lighting(output color Ci, Oi) { Ci = accum * Kd * diffuse(N); }
    public void opacity(output color Oi) { Oi = Os; }
    public void surface(output color Ci, Oi) { Ci = accum; Oi = Os; }
    public void displacement(output point P; output normal N) { P += N * Kd; }
    public void light(output vector L; output color Cl) { Cl = 1; }
    float scale(float x) { return x * Kd; }
    private float unity() { return 1; }
}
"""

COSHADERS = """\
surface useshaders(string name = "layer1")
{
    shader one = getshader(name);
    shader all[] = getshaders();
    float n = arraylength(all);
    one->surface(Ci, Oi);
    all[0]->lighting(Ci, Oi);
    float k = one->Kd;
    color c = one->scaled(2)->tint;
    if (one != null)
        Ci *= one->Kd;
}
"""

STRUCTS = """\
struct Ray
{
    point origin = 0;
    vector dir;
    float t[2];
}

struct Hit { Ray ray; float dist = 1e30; };

Ray makeray(point o; vector d)
{
    Ray r;
    r->origin = o;
    r->dir = d;
    return r;
}

surface usestruct()
{
    Ray r = makeray(P, I);
    Hit h;
    h->ray = r;
    h->ray->t[1] = h->dist;
    Ci = color (r->dir . N);
}
"""

ARRAYS = """\
surface arrays(float weights[3] = {0.2, 0.3, 0.5}; string names[2] = {"a", "b"})
{
    float fixed[4];
    float grow[];
    color palette[] = {color 1, color (1, 0, 0)};
    resize(grow, 3);
    push(grow, weights[0] + weights[arraylength(weights) - 1]);
    float last = pop(grow);
    fixed[0] = grow[arraylength(grow) - 1];
    Ci = palette[1] * fixed[0] * last;
}
"""

FUNCTIONS = """\
void setup(output float a; output color c;)
{
    a = 1;
    c = color "rgb" (a, a, a);
    return;
}

float twice(float x) { return 2 * x; }

color shade(normal N; vector V, I; uniform float Ka = 1, Kd = 0.5;)
{
    extern point P;
    extern uniform float time;
    float helper(float y)
    {
        color inner(color k) { return k * y; }
        return y * y;
    }
    return Ka * ambient() + Kd * helper(V . I) * diffuse(N);
}

surface calls(output varying color result = 0; uniform float Ks = 0.5, roughness = 0.1;)
{
    float a;
    color c;
    setup(a, c);
    result = c * twice(a) * shade(N, -I, I);
}
"""

STATEMENTS = """\
surface statements(float n = 4)
{
    float a = 0, b = 1, c;
    {
        float inner = 2;
        {
            a = inner;
        }
    }
    ;
    if (a > b)
        a = b;
    else if (a < b)
        b = a;
    else {
        c = 0;
    }
    if (a) if (b) c = 1; else c = 2;
    while (a < n) {
        a += 1;
        if (a == 2)
            continue;
        if (a > 3)
            break;
    }
    for (a = 0; a < n; a += 1) {
        for (b = 0; b < n; b += 1) {
            if (b > a)
                continue 2;
            if (a * b > 6)
                break 2;
        }
    }
    for (;;)
        break;
    for (; a < 1;)
        a = 1;
    a -= 1; b *= 2; c /= 3;
    Ci = a + b + c;
}
"""

LIGHTING = """\
surface lighting(float Ks = 1)
{
    color C = 0;
    illuminance (P)
        C += Cl;
    illuminance (P, N, PI / 2) {
        C += Cl * normalize(L) . N;
    }
    illuminance ("specular", P)
        C += Cl;
    illuminance ("-diffuse", P, N, PI / 2)
        C += Ks * Cl;
    color hitc = 0;
    float hits = 0;
    gather ("illuminance", P, N, PI / 2, 16, "surface:Ci", hitc) {
        hits += 1;
    } else {
        C += environment("sky.tex", N);
    }
    gather ("illuminance", P, reflect(I, N), 0, 1)
        C += 1;
    Ci = C;
}

light spot(float intensity = 1; point from = point "shader" (0, 0, 0);
           vector axis = (0, 0, 1); float angle = 0.5)
{
    illuminate (from)
        Cl = intensity;
    illuminate (from, axis, angle) {
        Cl = intensity / (L . L);
    }
}

light sun(vector direction = vector "world" (0, 0, -1))
{
    solar ()
        Cl = 1;
    solar (direction, 0) {
        Cl = 2;
    }
}
"""

EXPRESSIONS = """\
surface expressions(string texname = "grid.tx")
{
    float f = texture(texname[1], s, t);
    color c = color texture(texname, s, t);
    float g = float texture(texname, s, t);
    color n = color noise(P);
    point p = point "shader" (s, t, 0);
    color h = color "hsv" (0.5, 1, 1);
    matrix m = matrix "world" (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1);
    matrix one = 1;
    vector v = vector (1, 2, 3);
    normal nn = normal "object" (0, 0, 1);
    float d = N . I;
    vector x = N ^ I;
    float q = f > 0.5 ? f : f < 0.2 ? 0 : g;
    float r = !(f > 0.5) && g != 0 || f == 1;
    float u = -f . -g;
    Ci = (c * (1 - f) + h * f) * (1 - d) + n * -d;
}
"""

SNIPPETS = {
    **{
        f"{kind}_shader": f"{kind} s(float Kd = 1)\n{{\n    {code}\n}}\n"
        for kind, code in SHADER_BODIES.items()
    },
    "class": CLASS_SHADER,
    "coshaders": COSHADERS,
    "structs": STRUCTS,
    "arrays": ARRAYS,
    "functions": FUNCTIONS,
    "statements": STATEMENTS,
    "lighting": LIGHTING,
    "expressions": EXPRESSIONS,
}


# --------------------------------------------------------------------------- shaders


@pytest.mark.parametrize("kind", A.SHADER_KINDS)
def test_each_shader_type(kind: str) -> None:
    (shader,) = parse_ok(SNIPPETS[f"{kind}_shader"]).items
    assert isinstance(shader, A.ShaderDef)
    assert (shader.kind, shader.name) == (kind, "s")
    assert dump(shader.params[0]) == "(decl (type float) (var Kd 1))"
    assert shader.body is not None and shader.body.stmts


def test_shader_dump() -> None:
    program = parse_ok("surface plastic(float Ks = .5, Kd = .5; color c = 1;) { Oi = Os; }")
    assert dump(program) == dedent("""
        (program
          (shader surface plastic
            (params
              (decl (type float) (var Ks 0.5) (var Kd 0.5))
              (decl (type color) (var c 1)))
            (block
              (expr (= Oi Os)))))
    """)


def test_dump_with_spans() -> None:
    text = "surface s() { x = a + b; }"
    (stmt,) = parse_ok(text).items[0].body.stmts  # type: ignore[union-attr]
    assert dump(stmt, with_spans=True) == "(expr@14:24 (=@14:23 x@14:15 (+@18:23 a@18:19 b@22:23)))"
    assert text[18:23] == "a + b"


def test_light_shader_params_and_illuminate() -> None:
    program = parse_ok(LIGHTING)
    spot = program.items[1]
    assert isinstance(spot, A.ShaderDef) and spot.kind == "light"
    names = [d.name for g in spot.params for d in g.declarators]
    assert names == "intensity from axis angle".split()
    assert dump(spot.params[1]) == (
        '(decl (type point) (var from (cast point "shader" (tuple 0 0 0))))'
    )


def test_class_shader_object() -> None:
    (cls,) = parse_ok(CLASS_SHADER).items
    assert isinstance(cls, A.ClassDef) and cls.name == "Layered"
    assert [dump(p) for p in cls.params] == [
        "(decl (type float) (var Kd 0.5))",
        '(decl (type string) (var layername "base"))',
    ]
    assert [dump(m) for m in cls.members] == [
        "(decl (type varying color) (var accum 0))",
        "(decl (type uniform float) (var count 0) (var total))",
        "(decl (type shader) (var m_layers []))",
    ]
    public = ["construct", "begin", "prelighting", "lighting", "opacity", "surface"]
    public += ["displacement", "light"]
    assert [m.name for m in cls.methods if m.public] == public
    assert [m.name for m in cls.methods if not m.public] == ["scale", "unity"]
    assert dump(cls.methods[6]) == dedent("""
        (function public (type void) displacement
          (formals
            (decl (type output point) (var P))
            (decl (type output normal) (var N)))
          (block
            (expr (+= P (* N Kd)))))
    """)


def test_shader_variables_and_method_calls() -> None:
    stmts = parse_ok(COSHADERS).items[0].body.stmts  # type: ignore[union-attr]
    shapes = [dump(s) for s in stmts]
    assert shapes[:8] == [
        "(decl (type shader) (var one (call getshader name)))",
        "(decl (type shader) (var all [] (call getshaders)))",
        "(decl (type float) (var n (call arraylength all)))",
        "(expr (->call one surface Ci Oi))",
        "(expr (->call (index all 0) lighting Ci Oi))",
        "(decl (type float) (var k (-> one Kd)))",
        "(decl (type color) (var c (-> (->call one scaled 2) tint)))",
        "(if (!= one null)\n  (expr (*= Ci (-> one Kd))))",
    ]


def test_structs() -> None:
    items = parse_ok(STRUCTS).items
    ray, hit, make, use = items
    assert dump(ray) == dedent("""
        (struct Ray
          (decl (type point) (var origin 0))
          (decl (type vector) (var dir))
          (decl (type float) (var t [2])))
    """)
    assert (
        dump(hit)
        == "(struct Hit\n  (decl (type Ray) (var ray))\n  (decl (type float) (var dist 1e+30)))"
    )
    assert isinstance(make, A.FunctionDef) and make.return_type.base == "Ray"
    assert [dump(s) for s in use.body.stmts[1:3]] == [  # type: ignore[union-attr]
        "(decl (type Hit) (var h))",
        "(expr (= (-> h ray) r))",
    ]
    assert dump(use.body.stmts[3]) == (  # type: ignore[union-attr]
        "(expr (= (index (-> (-> h ray) t) 1) (-> h dist)))"
    )


def test_arrays() -> None:
    (shader,) = parse_ok(ARRAYS).items
    assert [dump(g) for g in shader.params] == [  # type: ignore[union-attr]
        "(decl (type float) (var weights [3] (array 0.2 0.3 0.5)))",
        '(decl (type string) (var names [2] (array "a" "b")))',
    ]
    assert body_dump("float a[4]; float b[]; float c[] = {};") == dedent("""
        (decl (type float) (var a [4]))
        (decl (type float) (var b []))
        (decl (type float) (var c [] (array)))
    """)
    # resize/push/pop/arraylength are ordinary calls (the builtin table knows them)
    assert body_dump("resize(a, 3); push(a, 1); x = pop(a) + arraylength(a);") == dedent("""
        (expr (call resize a 3))
        (expr (call push a 1))
        (expr (= x (+ (call pop a) (call arraylength a))))
    """)


def test_parameters_storage_and_defaults() -> None:
    (shader,) = parse_ok(
        "surface s(output varying color c = 0; uniform float f = 1, g; extern float e;"
        ' varying point p = point "world" (0, 0, 0))\n{ }'
    ).items
    assert [dump(g) for g in shader.params] == [  # type: ignore[union-attr]
        "(decl (type output varying color) (var c 0))",
        "(decl (type uniform float) (var f 1) (var g))",
        "(decl (type extern float) (var e))",
        '(decl (type varying point) (var p (cast point "world" (tuple 0 0 0))))',
    ]
    typespec = shader.params[0].type  # type: ignore[union-attr]
    assert (typespec.base, typespec.detail, typespec.output, typespec.extern) == (
        "color",
        "varying",
        True,
        False,
    )


def test_parameter_groups_with_commas_and_semicolons() -> None:
    (shader,) = parse_ok("surface s(float Ks = 0.5, Kd = 0.5; color c = 1, float k = 2) { }").items
    assert [dump(g) for g in shader.params] == [  # type: ignore[union-attr]
        "(decl (type float) (var Ks 0.5) (var Kd 0.5))",
        "(decl (type color) (var c 1))",
        "(decl (type float) (var k 2))",
    ]
    assert to_rsl(shader) == "surface s(float Ks = 0.5, Kd = 0.5; color c = 1; float k = 2)\n{\n}\n"


def test_functions() -> None:
    setup, twice, shade, _ = parse_ok(FUNCTIONS).items
    assert isinstance(setup, A.FunctionDef) and setup.return_type.base == "void"
    assert [dump(g) for g in setup.formals] == [  # trailing `;` in the formal list
        "(decl (type output float) (var a))",
        "(decl (type output color) (var c))",
    ]
    assert dump(twice) == dedent("""
        (function (type float) twice
          (formals
            (decl (type float) (var x)))
          (block
            (return (* 2 x))))
    """)
    assert isinstance(shade, A.FunctionDef) and shade.body is not None
    assert [dump(g) for g in shade.formals] == [
        "(decl (type normal) (var N))",
        "(decl (type vector) (var V) (var I))",
        "(decl (type uniform float) (var Ka 1) (var Kd 0.5))",
    ]
    externs, uniform_extern, helper = shade.body.stmts[:3]
    assert dump(externs) == "(decl (type extern point) (var P))"
    assert dump(uniform_extern) == "(decl (type extern uniform float) (var time))"
    assert isinstance(helper, A.FunctionDef) and helper.name == "helper"
    nested = helper.body.stmts[0]  # type: ignore[union-attr]
    assert isinstance(nested, A.FunctionDef) and nested.name == "inner"
    assert body_dump("return;") == "(return)"


def test_statements() -> None:
    stmts = parse_ok(STATEMENTS).items[0].body.stmts  # type: ignore[union-attr]
    assert dump(stmts[0]) == "(decl (type float) (var a 0) (var b 1) (var c))"
    assert dump(stmts[1]) == dedent("""
        (block
          (decl (type float) (var inner 2))
          (block
            (expr (= a inner))))
    """)
    assert dump(stmts[2]) == "(empty)"
    assert dump(stmts[3]) == dedent("""
        (if (> a b)
          (expr (= a b))
          (if (< a b)
            (expr (= b a))
            (block
              (expr (= c 0)))))
    """)


def test_dangling_else_binds_to_the_inner_if() -> None:
    assert body_dump("if (a) if (b) c = 1; else c = 2;") == dedent("""
        (if a
          (if b
            (expr (= c 1))
            (expr (= c 2))))
    """)


def test_loops_break_continue() -> None:
    assert body_dump("while (a < n) { a += 1; continue; }") == dedent("""
        (while (< a n)
          (block
            (expr (+= a 1))
            (continue 1)))
    """)
    assert body_dump("for (i = 0; i < 3; i += 1) for (;;) break 2;") == dedent("""
        (for (= i 0) (< i 3) (+= i 1)
          (for () () ()
            (break 2)))
    """)
    assert body_dump("for (; i < 1;) continue 3;") == "(for () (< i 1) ()\n  (continue 3))"


def test_illuminance_forms() -> None:
    stmts = parse_ok(LIGHTING).items[0].body.stmts  # type: ignore[union-attr]
    heads = [dump(s).splitlines()[0] for s in stmts[1:5]]
    assert heads == [
        "(illuminance () P () ()",
        "(illuminance () P N (/ PI 2)",
        '(illuminance "specular" P () ()',
        '(illuminance "-diffuse" P N (/ PI 2)',
    ]


def test_gather_with_else() -> None:
    stmts = parse_ok(LIGHTING).items[0].body.stmts  # type: ignore[union-attr]
    assert dump(stmts[7]) == dedent("""
        (gather "illuminance" P N (/ PI 2) 16 (options "surface:Ci" hitc)
          (block
            (expr (+= hits 1)))
          (block
            (expr (+= C (call environment "sky.tex" N)))))
    """)
    assert dump(stmts[8]).splitlines()[0] == (
        '(gather "illuminance" P (call reflect I N) 0 1 (options)'
    )
    assert dump(stmts[8]).endswith("(expr (+= C 1))\n  ())")


def test_illuminate_and_solar() -> None:
    _, spot, sun = parse_ok(LIGHTING).items
    heads = [dump(s).splitlines()[0] for s in spot.body.stmts + sun.body.stmts]  # type: ignore
    assert heads == [
        "(illuminate from () ()",
        "(illuminate from axis angle",
        "(solar () ()",
        "(solar direction 0",
    ]


# --------------------------------------------------------------------------- expressions

PRECEDENCE = [
    # assignment (right associative) < ?: < || < && < == != < < > <= >= < + - < ^ < * /
    # < . < unary < cast < postfix
    ("a = b = c", "(= a (= b c))"),
    ("a += b -= c", "(+= a (-= b c))"),
    ("a *= b /= c", "(*= a (/= b c))"),
    ("a = b ? c : d", "(= a (?: b c d))"),
    ("a ? b : c ? d : e", "(?: a b (?: c d e))"),
    ("a ? b = c : d", "(?: a (= b c) d)"),
    ("a || b ? c : d", "(?: (|| a b) c d)"),
    ("a || b && c", "(|| a (&& b c))"),
    ("a && b || c", "(|| (&& a b) c)"),
    ("a && b == c", "(&& a (== b c))"),
    ("a == b != c", "(!= (== a b) c)"),
    ("a != b < c", "(!= a (< b c))"),
    ("a < b <= c", "(<= (< a b) c)"),
    ("a > b >= c", "(>= (> a b) c)"),
    ("a < b + c", "(< a (+ b c))"),
    ("a + b ^ c", "(+ a (^ b c))"),
    ("a ^ b + c", "(+ (^ a b) c)"),
    ("a ^ b * c", "(^ a (* b c))"),
    ("a * b ^ c", "(^ (* a b) c)"),
    ("a * b . c", "(* a (. b c))"),
    ("a . b * c", "(* (. a b) c)"),
    ("a . b . c", "(. (. a b) c)"),
    ("a - b - c", "(- (- a b) c)"),
    ("a - (b - c)", "(- a (- b c))"),
    ("a / b * c", "(* (/ a b) c)"),
    ("a ^ b ^ c", "(^ (^ a b) c)"),
    ("-a . b", "(. (- a) b)"),
    ("-a * -b", "(* (- a) (- b))"),
    ("!a || !b", "(|| (! a) (! b))"),
    ("- -a", "(- (- a))"),
    ("+a", "(+ a)"),
    ("-a[0]", "(- (index a 0))"),
    ("-s->x", "(- (-> s x))"),
    ("float a * b", "(* (cast float a) b)"),
    ("float -a", "(cast float (- a))"),
    ("-float a", "(- (cast float a))"),
    ("color (a + b) * c", "(* (cast color (+ a b)) c)"),
    ("(a, b, c)", "(tuple a b c)"),
    ("(a + 1, b . c, d ? e : f)", "(tuple (+ a 1) (. b c) (?: d e f))"),
    ("N . V", "(. N V)"),
    ("N ^ V", "(^ N V)"),
    ("normalize(L) . N", "(. (call normalize L) N)"),
    ("a[i + 1][j]", "(index (index a (+ i 1)) j)"),
    ("a[b[0]]", "(index a (index b 0))"),
    ("s->m(1)->n[2]", "(index (-> (->call s m 1) n) 2)"),
    ("f()", "(call f)"),
    ("f(a = 1, b)", "(call f (= a 1) b)"),
    ('"a\\"b\\n"', '"a\\"b\\n"'),
    ("1e999", "inf"),
    ("1e-3 + .5 + 2.", "(+ (+ 0.001 0.5) 2)"),
]


@pytest.mark.parametrize(("source", "shape"), PRECEDENCE)
def test_precedence_table(source: str, shape: str) -> None:
    assert expr_dump(source) == shape


CASTS = [
    ('point "shader" (s, t, 0)', '(cast point "shader" (tuple s t 0))'),
    ('color "hsv" (h, s, v)', '(cast color "hsv" (tuple h s v))'),
    ('vector "world" (0, 0, 1)', '(cast vector "world" (tuple 0 0 1))'),
    ('normal "object" N', '(cast normal "object" N)'),
    ("color (1, 0, 0)", "(cast color (tuple 1 0 0))"),
    ("point (0.1, 0.1, 0)", "(cast point (tuple 0.1 0.1 0))"),
    ("color 1", "(cast color 1)"),
    ("string name", "(cast string name)"),
    ("float texture(name, s, t)", "(cast float (call texture name s t))"),
    ("color texture(name[1], s, t)", "(cast color (call texture (index name 1) s t))"),
    ("texture(name[1], s, t)", "(call texture (index name 1) s t)"),
    ("color noise(P)", "(cast color (call noise P))"),
    ("float noise(P * 2)", "(cast float (call noise (* P 2)))"),
    ("vector noise(P) * 2", "(* (cast vector (call noise P)) 2)"),
]


@pytest.mark.parametrize(("source", "shape"), CASTS)
def test_casts_and_type_prefixed_calls(source: str, shape: str) -> None:
    assert expr_dump(source) == shape


def test_matrix_constructor_with_space() -> None:
    numbers = ", ".join(str(float(i == j)) for i in range(4) for j in range(4))
    shape = expr_dump(f'matrix "world" ({numbers})')
    assert shape == '(cast matrix "world" (tuple 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))'
    assert expr_dump("matrix 1") == "(cast matrix 1)"


@pytest.mark.parametrize("op", ["=", "+=", "-=", "*=", "/="])
def test_compound_assignments(op: str) -> None:
    assert (
        body_dump(f"a[0] {op} b; s->x {op} 1;") == f"(expr ({op} (index a 0) b))\n"
        f"(expr ({op} (-> s x) 1))"
    )


def test_expression_statement_starting_with_a_cast() -> None:
    assert body_dump('color "rgb" (1, 0, 0);') == '(expr (cast color "rgb" (tuple 1 0 0)))'
    assert body_dump("color (1, 0, 0) * 2;") == "(expr (* (cast color (tuple 1 0 0)) 2))"


# --------------------------------------------------------------------------- printer

PRINTED = [
    ("a - (b - c)", "a - (b - c)"),
    ("(a - b) - c", "a - b - c"),
    ("(a * b) + c", "a * b + c"),
    ("(a + b) * c", "(a + b) * c"),
    ("(a . b) * c", "a . b * c"),
    ("a * (b . c)", "a * b . c"),
    ("(a * b) . c", "(a * b) . c"),
    ("(a ^ b) + c", "a ^ b + c"),
    ("a * (b ^ c)", "a * (b ^ c)"),
    ("(a + b) ^ c", "(a + b) ^ c"),
    ("a ? (b ? c : d) : e", "a ? b ? c : d : e"),
    ("(a ? b : c) ? d : e", "(a ? b : c) ? d : e"),
    ("a ? b : (c ? d : e)", "a ? b : c ? d : e"),
    ("(a = b) + 1", "(a = b) + 1"),
    ("a = (b += c)", "a = b += c"),
    ("-(-a)", "- -a"),
    ("-(a + b)", "-(a + b)"),
    ("(-a)[0]", "(-a)[0]"),
    ("(color x)[0]", "(color x)[0]"),
    ("float (a + b)", "float (a + b)"),
    ("(float a) + b", "float a + b"),
    ("float (-a)", "float -a"),
    ('color "hsv" (h, s, v)', 'color "hsv" (h, s, v)'),
    ("point(0.1,0.1,0)", "point (0.1, 0.1, 0)"),
    ("(1).N", "1 . N"),
    ("N.(.5)", "N . .5"),
    ("a-(-1)", "a - -1"),
    ("(a || b) && c", "(a || b) && c"),
    ("!(a && b)", "!(a && b)"),
    ("texture(name[1],s,t)", "texture(name[1], s, t)"),
    ("s->m(1, (2, 3))->f", "s->m(1, (2, 3))->f"),
    ("{1, 2}", "{1, 2}"),
]


@pytest.mark.parametrize(("source", "printed"), PRINTED)
def test_printer_adds_only_needed_parentheses(source: str, printed: str) -> None:
    tree = expr(source)
    assert to_rsl(tree) == printed
    assert dump(expr(printed)) == dump(tree)


def _binary_ops() -> list[str]:
    return [op for level in BINARY_LEVELS for op in sorted(level)]


def _level(op: str) -> int:
    return next(i for i, ops in enumerate(BINARY_LEVELS) if op in ops)


def _bin(op: str, left: A.Expr, right: A.Expr) -> A.Binary:
    return A.Binary(Span(0, 0), op=op, left=left, right=right)


def _name(n: str) -> A.Name:
    return A.Name(Span(0, 0), name=n)


@pytest.mark.parametrize("outer", _binary_ops())
def test_printer_mirrors_every_pair_of_binary_levels(outer: str) -> None:
    """Every (inner, outer) operator pair in both operand positions: the printed text has
    parentheses exactly when the table needs them, and reparses to the same tree."""
    a, b, c = _name("a"), _name("b"), _name("c")
    for inner in _binary_ops():
        left_tree = _bin(outer, _bin(inner, a, b), c)
        right_tree = _bin(outer, a, _bin(inner, b, c))
        for tree, needs in (
            (left_tree, _level(inner) < _level(outer)),
            (right_tree, _level(inner) <= _level(outer)),
        ):
            text = to_rsl(tree)
            assert ("(" in text) == needs, text
            assert dump(expr(text)) == dump(tree), text


def test_printer_braces_an_inner_if_before_else() -> None:
    # if (a) { if (b) x = 1; } else x = 2;  -- built by hand: no parse gives this shape
    inner = A.If(Span(0, 0), _name("b"), A.ExprStmt(Span(0, 0), _name("x")))
    outer = A.If(Span(0, 0), _name("a"), inner, A.ExprStmt(Span(0, 0), _name("y")))
    printed = to_rsl(outer)
    assert printed == "if (a) {\n    if (b)\n        x;\n} else\n    y;"
    (reparsed,) = body(printed)
    assert isinstance(reparsed, A.If) and reparsed.other is not None


def test_printer_keeps_expression_statements_expressions() -> None:
    # `color x + y;` would read as a declaration, `{1};` as a block
    cast = A.Cast(Span(0, 0), type_name="color", operand=_name("x"))
    stmt = A.ExprStmt(Span(0, 0), _bin("+", cast, _name("y")))
    assert to_rsl(stmt) == "(color x + y);"
    array = A.ArrayLit(Span(0, 0), items=[_name("a")])
    assert to_rsl(A.ExprStmt(Span(0, 0), array)) == "({a});"
    assert_round_trip("surface s() { (color x + y); (float texture(t)); ({a}); }")


def test_printer_layout() -> None:
    source = (
        "surface s(float Ks=.5,Kd=.5;color c=1){float a=1;if(a>0){a=2;}else if(a<0)a=3;"
        "else{a=4;}illuminance(P,N,PI/2){Ci+=Cl;}}"
    )
    assert (
        to_rsl(parse_ok(source))
        == dedent("""
        surface s(float Ks = .5, Kd = .5; color c = 1)
        {
            float a = 1;
            if (a > 0) {
                a = 2;
            } else if (a < 0)
                a = 3;
            else {
                a = 4;
            }
            illuminance (P, N, PI / 2) {
                Ci += Cl;
            }
        }
    """)
        + "\n"
    )


def test_printer_long_parameter_list_goes_one_group_per_line() -> None:
    printed = to_rsl(parse_ok((SEED / "band.sl").read_text()))
    assert printed.startswith('surface Band(\n    color C1 = color "rgb" (1, 0, 0);\n')
    assert "    float Orient = 0;\n)\n{\n" in printed


def test_printer_class_and_struct() -> None:
    source = (
        "struct P2 { float x = 0, y; } class C(float k = 1) { float m; "
        "public void surface(output color Ci, Oi) { Ci = k; } }"
    )
    assert (
        to_rsl(parse_ok(source))
        == dedent("""
        struct P2
        {
            float x = 0, y;
        }

        class C(float k = 1)
        {
            float m;

            public void surface(output color Ci, Oi)
            {
                Ci = k;
            }
        }
    """)
        + "\n"
    )


# --------------------------------------------------------------------------- round trip


@pytest.mark.parametrize("path", SEED_SHADERS, ids=lambda p: p.name)
def test_round_trip_seed(path: Path) -> None:
    assert_round_trip(path.read_text())


@pytest.mark.parametrize("name", sorted(SNIPPETS))
def test_round_trip_snippet(name: str) -> None:
    assert_round_trip(SNIPPETS[name])


@pytest.mark.parametrize("source", [s for s, _ in PRECEDENCE + CASTS + PRINTED])
def test_round_trip_expression(source: str) -> None:
    assert_round_trip(f"surface t() {{ x = ({source}); }}")


# --------------------------------------------------------------------------- diagnostics


def test_error_missing_semicolon_at_end_of_line() -> None:
    text = "surface f()\n{\n    float a = 1\n    Ci = a;\n}\n"
    assert diagnostics(text) == dedent("""
        test.sl:3:16: error[E2005]: expected ';', found 'Ci' on the next line
         --> test.sl:3:16
          |
        3 |     float a = 1
          |                ^
          = help: add `;` at the end of this line

        1 error generated.
    """)


def test_error_seed_matrix_comment() -> None:
    path = SEED / "errors" / "matrix_comment.sl"
    assert diagnostics(path.read_text(), "matrix_comment.sl") == dedent("""
        matrix_comment.sl:5:27: error[E2005]: expected ';', found 'an'
         --> matrix_comment.sl:5:27
          |
        5 |     matrix ident = 1; set an identity matrix
          |                           ^^
          = help: two names in a row: if this line is a comment, start it with `//`; if it is a declaration, 'set' is not a type

        1 error generated.
    """)


def test_error_unterminated_string() -> None:
    text = 'surface f(string name = "unterminated)\n{\n    Ci = 1;\n}\n'
    assert diagnostics(text) == dedent("""
        test.sl:1:25: error[E2002]: unterminated string literal
         --> test.sl:1:25
          |
        1 | surface f(string name = "unterminated)
          |                         ^^^^^^^^^^^^^^
          = help: close the string with `"` on the same line

        test.sl:2:1: error[E2005]: expected ';' or ')', found '{'
         --> test.sl:2:1
          |
        2 | {
          | ^

        2 errors generated.
    """)


def test_error_unterminated_comment() -> None:
    text = "surface f()\n{\n    Ci = 1; /* never closed\n    Oi = 1;\n}"
    assert diagnostics(text) == dedent("""
        test.sl:3:13: error[E2003]: unterminated block comment
         --> test.sl:3:13
          |
        3 |     Ci = 1; /* never closed
          |             ^^
          = help: close the comment with `*/`

        test.sl:5:2: error[E2005]: expected '}', found end of file
         --> test.sl:5:2
          |
        5 | }
          |  ^

        2 errors generated.
    """)


def test_error_stray_character() -> None:
    text = "surface f()\n{\n    Ci = Cs;@\n}\n"
    assert diagnostics(text) == dedent("""
        test.sl:3:13: error[E2001]: unexpected character '@'
         --> test.sl:3:13
          |
        3 |     Ci = Cs;@
          |             ^

        1 error generated.
    """)


def test_error_keyword_as_variable_name() -> None:
    text = "surface f()\n{\n    float illuminate = 1;\n    Ci = 1;\n}\n"
    assert diagnostics(text) == dedent("""
        test.sl:3:11: error[E2010]: 'illuminate' is a reserved word and cannot be used as a name
         --> test.sl:3:11
          |
        3 |     float illuminate = 1;
          |           ^^^^^^^^^^

        1 error generated.
    """)


def test_error_unbalanced_parentheses() -> None:
    text = "surface f()\n{\n    Ci = (1 + (2 * 3);\n    Oi = 1);\n}\n"
    assert diagnostics(text) == dedent("""
        test.sl:3:22: error[E2005]: expected ')', found ';'
         --> test.sl:3:22
          |
        3 |     Ci = (1 + (2 * 3);
          |                      ^

        test.sl:4:11: error[E2005]: expected ';', found ')'
         --> test.sl:4:11
          |
        4 |     Oi = 1);
          |           ^

        2 errors generated.
    """)


def test_several_errors_in_one_file_are_all_reported() -> None:
    text = (
        dedent("""
        float g(float x) { return x * ; }

        surface f(float Kd = )
        {
            Ci = 1;
        }

        surface h()
        {
            color = 2;
            Ci = Cs +* 2;
            if (Kd { Oi = 1; }
        }
    """)
        + "\n"
    )
    assert diagnostics(text) == dedent("""
        test.sl:1:31: error[E2006]: expected an expression, found ';'
         --> test.sl:1:31
          |
        1 | float g(float x) { return x * ; }
          |                               ^

        test.sl:3:22: error[E2006]: expected an expression, found ')'
         --> test.sl:3:22
          |
        3 | surface f(float Kd = )
          |                      ^

        test.sl:10:11: error[E2005]: expected a variable name, found '='
          --> test.sl:10:11
           |
        10 |     color = 2;
           |           ^

        test.sl:11:14: error[E2006]: expected an expression, found '*'
          --> test.sl:11:14
           |
        11 |     Ci = Cs +* 2;
           |              ^

        test.sl:12:12: error[E2005]: expected ')', found '{'
          --> test.sl:12:12
           |
        12 |     if (Kd { Oi = 1; }
           |            ^

        5 errors generated.
    """)
    # recovery keeps what parsed: the definitions whose headers were whole
    program, _ = parse_text(text)
    assert [getattr(i, "name", None) for i in program.items] == ["g", "h"]


@pytest.mark.parametrize(
    ("text", "code"),
    [
        ("surfac f() { Ci = 1; }", "E2008"),
        ("surface f() { a + b = 1; }", "E2009"),
        ("surface f() { float a[0]; }", "E2011"),
        ("surface f() { float a[1.5]; }", "E2011"),
        ("surface f() { float a[n]; }", "E2011"),
        ("surface f() { while (1) break 0; }", "E2012"),
        ('surface f() { string s = "\\q"; }', "E2013"),
        ("surface f() { float x = 1.5abc; }", "E2004"),
        ("surface f() { x = ; }", "E2006"),
        ("surface f() { uniform = 1; }", "E2007"),
        ("light f() { solar (L) Cl = 1; }", "E2005"),
        ("light f() { illuminate () Cl = 1; }", "E2005"),
        ("surface f() { illuminance (a, b, c, d, e) Ci = 1; }", "E2005"),
        ("surface f() { gather (a, b, c, d) Ci = 1; }", "E2005"),
    ],
)
def test_error_codes(text: str, code: str) -> None:
    assert code in codes(text)


def test_error_illegal_solar_arity_text() -> None:
    assert diagnostics("light f() { solar (L) { Cl = 1; } }") == dedent("""
        test.sl:1:13: error[E2005]: expected solar([axis, angle]), found 1 arguments
         --> test.sl:1:13
          |
        1 | light f() { solar (L) { Cl = 1; } }
          |             ^^^^^^^^^

        1 error generated.
    """)


# --------------------------------------------------------------------------- robustness


def _check_robust(text: str) -> Reporter:
    """Lex, parse and render ``text``: nothing raises, every span lies inside the text and
    every node of the (possibly partial) tree has one."""
    program, reporter = parse_text(text)
    for diag in reporter.items:
        assert diag.span is not None
        assert 0 <= diag.span.start <= diag.span.end <= len(text)
    for node in A.walk(program):
        assert 0 <= node.span.start <= node.span.end <= len(text)
    rendered(text, reporter)
    return reporter


@pytest.mark.parametrize("path", SEED_SHADERS, ids=lambda p: p.name)
def test_truncations_at_every_7th_token(path: Path) -> None:
    """A prefix is valid exactly when it ends with a complete top-level definition."""
    text = path.read_text()
    program = parse_ok(text)
    item_ends = {item.span.end for item in program.items}
    tokens = tokenize(text, Reporter())
    for k in range(1, len(tokens) - 1, 7):
        cut = tokens[k - 1].span.end
        reporter = _check_robust(text[:cut])
        assert reporter.has_errors == (cut not in item_ends), (path.name, cut)


def _seed_tokens() -> list[str]:
    words: list[str] = []
    for path in SEED_SHADERS:
        words += [t.text for t in tokenize(path.read_text(), Reporter()) if t.kind != "eof"]
    return words


def test_random_bytes_and_shuffled_tokens() -> None:
    rng = random.Random(20240611)
    words = _seed_tokens()
    alphabet = "".join(chr(i) for i in range(256))
    for _ in range(100):  # random bytes, decoded as the source reader would
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(20, 200)))
        assert _check_robust(data.decode("latin-1")).has_errors
    for _ in range(100):  # shuffled seed tokens
        sample = rng.sample(words, rng.randrange(10, 120))
        assert _check_robust(" ".join(sample)).has_errors
    for _ in range(100):  # a seed shader with a few tokens dropped, doubled or replaced
        tokens = rng.choice(SEED_SHADERS).read_text().split()
        for _ in range(rng.randrange(1, 4)):
            i = rng.randrange(len(tokens))
            tokens[i] = rng.choice(["", tokens[i] * 2, rng.choice(words), rng.choice(alphabet)])
        _check_robust(" ".join(tokens))


@pytest.mark.parametrize(
    ("name", "source"),
    [
        ("parentheses", "x = " + "(" * 5000 + "1" + ")" * 5000 + ";"),
        ("unclosed parentheses", "x = " + "(" * 5000),
        ("calls", "x = " + "f(" * 5000 + "1" + ")" * 5000 + ";"),
        ("indexes", "x = " + "a[" * 5000 + "1" + "]" * 5000 + ";"),
        ("array literals", "x = " + "{" * 5000 + "1" + "}" * 5000 + ";"),
        ("casts", "x = " + "float " * 5000 + "1;"),
        ("unary minus", "x = " + "-" * 5000 + "1;"),
        ("ternaries", "x = " + "a ? b : " * 5000 + "1;"),
        ("assignments", "x = " + "a = " * 5000 + "1;"),
        ("blocks", "{" * 5000 + "}" * 5000),
        ("ifs", "if (a) " * 5000 + "x = 1;"),
        ("nested functions", "float f() {" * 5000 + "}" * 5000),
    ],
)
def test_deep_nesting_is_a_diagnostic_not_a_recursion_error(name: str, source: str) -> None:
    limit = sys.getrecursionlimit()
    text = f"surface s() {{ {source} }}"
    reporter = _check_robust(text)
    # reported once, not once per level past the limit
    assert rendered(text, reporter).count("nesting limit reached") == 1
    assert sys.getrecursionlimit() == limit


def test_nesting_limit_survives_error_recovery() -> None:
    # an error deep inside nested blocks must not let later code nest past the limit
    broken = "{" * 150 + "x = ;" + "}" * 150
    deep = "x = " + "(" * 250 + "1" + ")" * 250 + ";"
    reporter = _check_robust(f"surface s() {{ {broken} {broken} {deep} }}")
    assert [d.code for d in reporter.items] == ["E2006", "E2006", "E2005"]


def test_parse_near_the_callers_recursion_limit() -> None:
    # the parser raises the limit by what it needs, wherever the caller's stack stands
    def nested(depth: int) -> Reporter:
        if depth:
            return nested(depth - 1)
        return _check_robust("surface s() { x = " + "(" * 190 + "1" + ")" * 190 + "; }")

    frame, stack_depth = sys._getframe(), 0
    while frame is not None:
        frame, stack_depth = frame.f_back, stack_depth + 1
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(stack_depth + 320)
    try:
        reporter = nested(300)
    finally:
        sys.setrecursionlimit(limit)
    assert not reporter.items


# --------------------------------------------------------------------------- leniencies
# Issue 10 (docs/compat.md): forms RenderMan's compilers accepted parse, with a W-code.


def test_float_suffix_is_dropped_W2001() -> None:
    text = "surface f(float a = 0.5f) { Ci = 2.f + 1e-1F + .5L; }"
    program, reporter = parse_text(text)
    assert [d.code for d in reporter.items] == ["W2001"] * 4
    assert reporter.items[0].message == "C-style float suffix in '0.5f' ignored: the number " \
                                        "is 0.5"
    assert reporter.items[0].span == Span(text.index("0.5f"), text.index("0.5f") + 4)
    lits = [n.value for n in A.walk(program) if isinstance(n, A.FloatLit)]
    assert lits == [0.5, 2.0, 0.1, 0.5]
    # C has no `1f`, and longer tails stay malformed numbers
    assert "E2004" in codes("surface f() { float x = 1f; }")
    assert "E2004" in codes("surface f() { float x = 1.0ff; }")
    assert "E2004" in codes("surface f() { float x = 1.0f2; }")


def test_shader_type_words_as_variable_names_W2002() -> None:
    program, reporter = parse_text("surface f(float light = 1) { color surface = light;"
                                   " float volume = 2; Ci = surface * volume; }")
    assert [d.code for d in reporter.items] == ["W2002"] * 3
    assert reporter.items[0].args["word"] == "light"
    used = [n.name for n in A.walk(program) if isinstance(n, A.Name)]
    assert used == ["light", "Ci", "surface", "volume"]
    # other reserved words stay errors, and a shader-type word still starts a shader
    assert codes("surface f() { float while = 1; }") == ["E2010"]
    assert codes("surface f() { float output = 1; }") == ["E2010"]
    assert [type(i).__name__ for i in parse_ok("light l() { Cl = 1; }").items] == ["ShaderDef"]


def test_stray_semicolons_in_a_parameter_list_W2003() -> None:
    program, reporter = parse_text("surface f(float a = 1;; color c = 1;) { Ci = a * c; }\n"
                                   "float g(;) { return 1; }\n")
    assert [d.code for d in reporter.items] == ["W2003", "W2003"]
    shader = program.items[0]
    assert [g.declarators[0].name for g in shader.params] == ["a", "c"]
    parse_ok("surface f(float a = 1;) { Ci = a; }")  # one trailing ';' was always fine
    assert "E2007" in codes("surface f(float a = 1; ,) { Ci = a; }")


def _unary_chain(n: int) -> str:
    """A shader whose one expression is ``n`` unary minuses deep: one token per level,
    the deepest tree a number of tokens can make."""
    return "surface a() { Ci = " + "- " * n + "1; }\n"


@pytest.mark.parametrize("text", [
    *(_unary_chain(k) for k in (150, 190, 198)),  # (199: past the parser's nesting limit)
    *("surface a() { float x = 0; Ci = " + "x+" * k + "x; }\n" for k in (120, 124, 126, 128,
                                                                       250, 255, 260)),
    *("surface a() { float x = 0; Ci = " + "x+" * k + "- " * 198 + "x; }\n"
      for k in (20, 30, 40, 70)),
    "surface a() { float x[2]; Ci = x" + "[0]" * 1 + "; }\n",
    "surface a() { float x = 0; if (x == 0) Ci = 0;"
    + "".join(f" else if (x == {i}) Ci = {i};" for i in range(1, 260)) + " }\n"],
    ids=lambda t: str(len(t)))
def test_the_tree_depth_check_skips_only_subtrees_too_short_to_be_too_deep(text: str) -> None:
    """``parse`` walks only the subtrees with a span long enough to hold a node past the
    bound (``first_too_deep(..., pruned=True)``): the node it finds is the one a walk of
    the whole tree finds, at and around the bound."""
    from rsl_bridge.syntax import parser as P

    reporter = Reporter()
    program = P.Parser(tokenize(text, reporter), text, reporter).parse_program()
    assert not reporter.has_errors
    for limit in (P.MAX_TREE_DEPTH, 120, 40, 12):
        assert P.first_too_deep(program, limit, pruned=True) is P.first_too_deep(program, limit)
    for path in SEED_SHADERS:
        src = path.read_text()
        tree = P.Parser(tokenize(src, Reporter()), src, Reporter()).parse_program()
        for limit in (P.MAX_TREE_DEPTH, 30, 12, 6):
            assert P.first_too_deep(tree, limit, pruned=True) is P.first_too_deep(tree, limit)


_LEX_SNIPPETS = ['printf("%f\\n", x);', '"a\\tb\\\\c\\"d"', '"bad \\q"', '"cont\\\nx"',
                 '"open', "/* open", "a /*c*/ b // d\n.5 1. 1e3 1e 1.5e 0.5f 1.5.3 x.y",
                 "a->b += c /= d /*/ e */ f", "\r", "é", "1é", "$", "a /= b / c /* x */",
                 "x.5f", "a.5q", ".5e", "a. 5", "1.e3f"]


@pytest.mark.parametrize("path", SEED_SHADERS, ids=lambda p: p.name)
def test_the_clean_lexer_gives_the_checked_lexers_tokens(path: Path) -> None:
    """``tokenize`` (lexer._tokenize_clean's findall, the per-token lexer from the first
    place that needs a diagnostic) gives the per-token lexer's tokens and diagnostics
    exactly, for each seed shader with each snippet spliced in at a few places."""
    from rsl_bridge.syntax import lexer as L

    text = path.read_text()
    rng = random.Random(path.name)
    texts = [text] + [text[:k] + " " + s + " " + text[k:] for s in _LEX_SNIPPETS
                      for k in (rng.randrange(len(text) + 1), len(text))]
    for t in texts:
        checked, fast = Reporter(), Reporter()
        assert tokenize(t, fast) == L._tokenize_checked(t, checked), t
        assert fast.items == checked.items
        if checked.items:
            assert L._tokenize_clean(t)[1] is not None
    assert L._tokenize_clean(text)[1] is None  # (the seed shaders need no diagnostic)
