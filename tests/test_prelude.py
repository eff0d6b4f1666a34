"""Tests for the OSL prelude (osl_templates/rsl_prelude.osl.h, rsl_bridge/osl/prelude.py).

- loader contracts (no bpy): parsing, validation, dependency order, determinism;
- compile checks with Cycles' own OSL compiler (bpy): all helpers together, and
  each helper alone with only its emitted requirements (proves `requires` lists);
- a small Cycles render (bpy, in a subprocess so that the bundled OpenImageIO
  never meets another one) checking values of a few helpers.
"""

from __future__ import annotations

import colorsys
import importlib.util
import json
import math
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rsl_bridge.osl import prelude
from rsl_bridge.osl.prelude import Prelude, PreludeError, UnknownHelperError

# ---------------------------------------------------------------------------
# One caller per helper: OSL statements for the body of the test shader, which
# declares `float acc`, `color cacc` and `float rsl_rand_seq`. Every overload is
# called, so that oslc type-checks all of them. Each snippet is its own scope.
CALLERS: dict[str, str] = {
    "rsl_raster_size": """
        point r = rsl_raster_size();
        acc += r[0] + r[1];""",
    "rsl_clip_planes": """
        float cn, cf;
        rsl_clip_planes(cn, cf);
        acc += cn + cf * u;""",
    "rsl_translate": """
        matrix m = rsl_translate(matrix(1), vector(u, 2, 3));
        acc += m[3][0];""",
    "rsl_scale": """
        matrix m = rsl_scale(matrix(1), point(u, 2, 3));
        acc += m[0][0];""",
    "rsl_rotate_matrix": """
        matrix m = rsl_rotate_matrix(matrix(1), u, vector(0, 0, 1));
        acc += m[0][1];""",
    "rsl_incone": "acc += rsl_incone(I, N, 0.5) + rsl_incone(vector(0), N, M_PI);",
    "rsl_dPduv": """
        vector a = rsl_dPduv(P, point(u, v, 0), 0);
        vector b = rsl_dPduv(P, point(u, v, 0), 1);
        acc += a[0] + b[1];""",
    "rsl_Du": """
        float a = rsl_Du(u, u, v); color b = rsl_Du(color(u), u, v);
        point c = rsl_Du(P, u, v); vector d = rsl_Du(I, u, v);
        acc += a + b[0] + c[0] + d[0];""",
    "rsl_Dv": """
        float a = rsl_Dv(v, u, v); color b = rsl_Dv(color(v), u, v);
        point c = rsl_Dv(P, u, v); vector d = rsl_Dv(I, u, v);
        acc += a + b[0] + c[0] + d[0];""",
    "rsl_unshadowed": "acc += rsl_unshadowed(P, N, 0) + rsl_unshadowed(P, N, 2);",
    "rsl_texture_check": 'acc += strlen(rsl_texture_check("no such file.tx"));',
    "rsl_texture_check_channel": 'acc += strlen(rsl_texture_check_channel("none.tx", 4));',
    "rsl_shadow": "acc += rsl_shadow(P, P, vector(0, 0, -1), 0) + rsl_shadow(P, P, N, 1);",
    "rsl_textureinfo_resolution": """
        float r[2] = {0, 0};
        acc += rsl_textureinfo_resolution("no such file.tx", r) + r[0];""",
    "rsl_textureinfo_channels": """
        float n = 0;
        acc += rsl_textureinfo_channels("no such file.tx", n) + n;""",
    "rsl_occlusion": "acc += rsl_occlusion(P, N, 16, 0) + rsl_occlusion(P, N, 1, 2);",
    "rsl_trace_eps": "acc += rsl_trace_eps(P);",
    "rsl_hit_color": "cacc += rsl_hit_color(P, N, 0) + rsl_hit_color(P, -N, 2);",
    "rsl_transmission": "cacc += rsl_transmission(P, P + N);",
    "rsl_visibility": "acc += rsl_visibility(P, P + N);",
    "rsl_indirectdiffuse": "cacc += rsl_indirectdiffuse(P, N, 4, 0);",
    "rsl_cone_dir": """
        vector d = rsl_cone_dir(N, 0.5, 2, 0, 1);
        acc += d[0] + d[2];""",
    "rsl_gather_trace": "acc += rsl_gather_trace(P, N, 0) + rsl_gather_trace(P, N, 1);",
    "rsl_rayinfo_depth": "acc += rsl_rayinfo_depth();",
    "rsl_rayinfo_type": "acc += strlen(rsl_rayinfo_type());",
    "rsl_rayinfo_set": """
        float d = 0; string k = "";
        acc += rsl_rayinfo_set(d, 2) + rsl_rayinfo_set(k, "camera") + d;""",
    "rsl_hemisphere_dir": """
        vector d = rsl_hemisphere_dir(N, 0.25, 0.75);
        acc += d[0] + d[2];""",
    "rsl_faceforward": """
        vector a = rsl_faceforward(vector(0, 0, 1), I, Ng);
        normal b = rsl_faceforward(N, I, Ng);
        acc += a[2] + b[2];""",
    "rsl_specularbrdf": "cacc += rsl_specularbrdf(vector(0, 0, 1), N, -I, 0.2);",
    "rsl_setxcomp": """
        point p = P; vector w = I; normal n = N;
        rsl_setxcomp(p, 1); rsl_setxcomp(w, 2); rsl_setxcomp(n, 3);
        acc += p[0] + w[0] + n[0];""",
    "rsl_setycomp": """
        point p = P; vector w = I; normal n = N;
        rsl_setycomp(p, 1); rsl_setycomp(w, 2); rsl_setycomp(n, 3);
        acc += p[1] + w[1] + n[1];""",
    "rsl_setzcomp": """
        point p = P; vector w = I; normal n = N;
        rsl_setzcomp(p, 1); rsl_setzcomp(w, 2); rsl_setzcomp(n, 3);
        acc += p[2] + w[2] + n[2];""",
    "rsl_comp": """
        matrix m = matrix(2);
        acc += rsl_comp(color(1, 2, 3), 1) + rsl_comp(P, 0) + rsl_comp(I, 1)
             + rsl_comp(N, 2) + rsl_comp(m, 1, 1);""",
    "rsl_setcomp": """
        color c = 0; point p = P; vector w = I; normal n = N; matrix m = 1;
        rsl_setcomp(c, 0, 1); rsl_setcomp(p, 1, 2); rsl_setcomp(w, 2, 3);
        rsl_setcomp(n, 0, 4); rsl_setcomp(m, 3, 2, 5);
        acc += c[0] + p[1] + w[2] + n[0] + m[3][2];""",
    "rsl_filterstep": "acc += rsl_filterstep(0.5, u) + rsl_filterstep(0.5, u, u + 0.1);",
    "rsl_filterstep_width": (
        "acc += rsl_filterstep_width(0.5, u, 2.0) + rsl_filterstep_width(0.5, u, u + 0.1, 2.0);"
    ),
    "rsl_spline_basis": 'acc += strlen(rsl_spline_basis("b-spline"));',
    "rsl_spline": """
        float kf[4] = {0, 1, 4, 9};
        color kc[5] = {color(0), color(1), color(2), color(3), color(4)};
        point kp[4] = {point(0), point(1), point(2), point(3)};
        vector kv[4] = {vector(0), vector(1), vector(2), vector(3)};
        acc += rsl_spline("bezier", u, kf) + rsl_spline(u, kf);
        cacc += rsl_spline("b-spline", u, kc) + rsl_spline(u, kc);
        point a = rsl_spline("hermite", u, kp);
        point b = rsl_spline(u, kp);
        vector c = rsl_spline("linear", u, kv);
        vector d = rsl_spline(u, kv);
        acc += a[0] + b[0] + c[0] + d[0];""",
    "rsl_rgb_to_hsv": "cacc += rsl_rgb_to_hsv(color(u, 0.5, 0.2));",
    "rsl_hsv_to_rgb": "cacc += rsl_hsv_to_rgb(color(u, 0.5, 0.2));",
    "rsl_rgb_to_hsl": "cacc += rsl_rgb_to_hsl(color(u, 0.5, 0.2));",
    "rsl_hsl_to_rgb": "cacc += rsl_hsl_to_rgb(color(u, 0.5, 0.2));",
    "rsl_rgb_to_yiq": "cacc += rsl_rgb_to_yiq(color(u, 0.5, 0.2));",
    "rsl_yiq_to_rgb": "cacc += rsl_yiq_to_rgb(color(u, 0.5, 0.2));",
    "rsl_rgb_to_xyz": "cacc += rsl_rgb_to_xyz(color(u, 0.5, 0.2));",
    "rsl_xyz_to_rgb": "cacc += rsl_xyz_to_rgb(color(u, 0.5, 0.2));",
    "rsl_xyz_to_xyY": "cacc += rsl_xyz_to_xyY(color(u, 0.5, 0.2));",
    "rsl_xyY_to_xyz": "cacc += rsl_xyY_to_xyz(color(u, 0.5, 0.2));",
    "rsl_color_to_rgb": 'cacc += rsl_color_to_rgb("hsl", color(u, 0.5, 0.2));',
    "rsl_color_from_rgb": 'cacc += rsl_color_from_rgb("xyY", color(u, 0.5, 0.2));',
    "rsl_ctransform": """
        cacc += rsl_ctransform("hsv", "YIQ", color(u, 0.5, 0.5))
              + rsl_ctransform("xyz", color(u, 0.5, 0.5));""",
    "rsl_calculatenormal": """
        normal a = rsl_calculatenormal(P + 0.1 * u * N, Ng);
        normal b = rsl_calculatenormal(P);
        acc += a[2] + b[2];""",
    "rsl_area": "acc += rsl_area(P);",
    "rsl_Deriv": """
        point dp = rsl_Deriv(P, u);
        vector dw = rsl_Deriv(I, u);
        acc += rsl_Deriv(u * u, u) + dp[0] + dw[1];
        cacc += rsl_Deriv(color(u), u);""",
    "rsl_depth": "acc += rsl_depth(P);",
    "rsl_random_float": "acc += rsl_random_float(P, rsl_rand_seq);",
    "rsl_random_color": "cacc += rsl_random_color(P, rsl_rand_seq);",
    "rsl_random_point": """
        point r = rsl_random_point(P, rsl_rand_seq);
        acc += r[0];""",
    "rsl_space_shader": "acc += strlen(rsl_space_shader());",
    "rsl_space": 'acc += strlen(rsl_space("shader"));',
    "rsl_raster_height": "acc += rsl_raster_height();",
    "rsl_transform_point": """
        point a = rsl_transform_point("shader", "raster", P);
        point b = rsl_transform_point("NDC", P);
        acc += a[1] + b[1];""",
    "rsl_transform_vector": """
        vector a = rsl_transform_vector("world", "raster", I);
        vector b = rsl_transform_vector("NDC", I);
        acc += a[1] + b[1];""",
    "rsl_transform_normal": """
        normal a = rsl_transform_normal("raster", "current", N);
        normal b = rsl_transform_normal("NDC", N);
        acc += a[1] + b[1];""",
    "rsl_space_matrix": """
        matrix m = rsl_space_matrix("raster", "current");
        point q = transform(m, P);
        acc += q[0];""",
}


def make_shader(names: list[str]) -> str:
    """A complete OSL file: the prelude for `names` and a shader calling each once."""
    body = "\n".join(
        "    {\n" + textwrap.indent(textwrap.dedent(CALLERS[n]).strip(), "        ") + "\n    }"
        for n in names
    )
    return (
        prelude.emit(names)
        + "\nshader t(output closure color Cout = 0)\n{\n"
        + "    float acc = 0;\n    color cacc = 0;\n    float rsl_rand_seq = 0;\n"
        + body
        + "\n    Cout = emission() * (cacc + color(acc));\n}\n"
    )


# ---------------------------------------------------------------------------
# Loader contracts (no bpy)

EXPECTED_PUBLIC = {
    "rsl_faceforward", "rsl_specularbrdf", "rsl_setxcomp", "rsl_setycomp",
    "rsl_setzcomp", "rsl_setcomp", "rsl_comp", "rsl_filterstep", "rsl_filterstep_width",
    "rsl_spline", "rsl_ctransform", "rsl_incone", "rsl_dPduv", "rsl_Du", "rsl_Dv",
    "rsl_unshadowed",
    "rsl_calculatenormal", "rsl_area", "rsl_Deriv", "rsl_depth", "rsl_random_float",
    "rsl_random_color", "rsl_random_point", "rsl_transform_point", "rsl_transform_vector",
    "rsl_transform_normal", "rsl_space_shader", "rsl_space", "rsl_space_matrix",
}  # fmt: skip


def test_available_has_the_rsl_builtins() -> None:
    names = prelude.available()
    assert EXPECTED_PUBLIC <= names
    assert all(n.startswith("rsl_") for n in names)


def test_every_helper_has_a_caller() -> None:
    assert set(CALLERS) == prelude.available()


def test_emit_order_and_uniqueness() -> None:
    out = prelude.emit(["rsl_ctransform", "rsl_hsl_to_rgb"])
    markers = re.findall(r"^// @helper (\w+)", out, re.M)
    assert len(markers) == len(set(markers))
    assert markers[-1] == "rsl_ctransform"
    assert markers.index("rsl_hsv_to_rgb") < markers.index("rsl_hsl_to_rgb")
    pre = prelude.default_prelude()
    for i, name in enumerate(markers):
        assert set(pre.helper(name).requires) <= set(markers[:i])
    assert set(markers) == set(pre.closure(["rsl_ctransform"]))


def test_emit_is_deterministic_and_minimal() -> None:
    a = prelude.emit(["rsl_transform_point", "rsl_area", "rsl_area"])
    b = prelude.emit(iter(["rsl_area", "rsl_transform_point"]))
    assert a == b
    assert set(re.findall(r"^// @helper (\w+)", a, re.M)) == {
        "rsl_area", "rsl_transform_point", "rsl_space", "rsl_space_shader", "rsl_raster_height",
    }  # fmt: skip
    assert "rsl_ctransform" not in a
    assert prelude.emit([]) == ""
    assert a.endswith("}\n")


def test_header_is_not_emitted() -> None:
    everything = prelude.emit(prelude.available())
    assert "FORMAT (read by" not in everything
    assert everything.startswith("// @helper ")


def test_unknown_helper() -> None:
    with pytest.raises(UnknownHelperError, match="rsl_nope") as info:
        prelude.emit(["rsl_area", "rsl_nope"])
    assert isinstance(info.value, KeyError)


def test_requires_match_calls_statically() -> None:
    """Every rsl_ helper called in a block is in that block's requirement closure."""
    pre = prelude.default_prelude()
    names = pre.available()
    for name, h in pre.helpers.items():
        body = h.text.split("\n", 1)[1]
        called = {c for c in re.findall(r"\b(rsl_\w+)\s*\(", body) if c in names} - {name}
        closure = set(pre.closure([name])) - {name}
        assert called <= closure, f"{name} calls {called - closure} without requiring it"


def test_parser_accepts_brackets_and_commas() -> None:
    pre = Prelude.from_text(
        "header text\n"
        "// @helper rsl_a\nfloat rsl_a() { return 1; }\n\n\n"
        "// @helper rsl_b [requires: rsl_a]\nfloat rsl_b() { return rsl_a(); }\n"
        "//@helper rsl_c requires: rsl_b, rsl_a\nfloat rsl_c() { return rsl_b(); }\n"
    )
    assert pre.helper("rsl_c").requires == ("rsl_b", "rsl_a")
    assert pre.closure(["rsl_c"]) == ["rsl_a", "rsl_b", "rsl_c"]
    assert pre.emit(["rsl_a"]) == "// @helper rsl_a\nfloat rsl_a() { return 1; }\n"
    assert pre.helper("rsl_b").line == 6


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("// @helper rsl_a\nfloat rsl_a() {}\n// @helper rsl_a\nfloat rsl_a() {}\n", "already"),
        ("// @helper rsl_a requires: rsl_x\nfloat rsl_a() {}\n", "unknown helper"),
        (
            "// @helper rsl_a requires: rsl_b\nfloat rsl_a() {}\n"
            "// @helper rsl_b requires: rsl_a\nfloat rsl_b() {}\n",
            "cycle",
        ),
        ("// @helper rsl_a requires rsl_b\nfloat rsl_a() {}\n", "malformed"),
        ("// @helper foo\nfloat foo() {}\n", "must start with"),
        ("// @helper rsl_a\nfloat rsl_b() {}\n", "does not define"),
    ],
)
def test_parser_rejects(text: str, message: str) -> None:
    with pytest.raises(PreludeError, match=message):
        Prelude.from_text(text)


def test_from_files_needs_a_file(tmp_path: Path) -> None:
    with pytest.raises(PreludeError):
        Prelude.from_files([])
    f = tmp_path / "rsl_prelude_x.osl.h"
    f.write_text("// @helper rsl_q\nfloat rsl_q() { return 0; }\n", encoding="utf-8")
    assert Prelude.from_files([f]).available() == {"rsl_q"}


# ---------------------------------------------------------------------------
# Compile checks with Cycles' OSL compiler, in one subprocess (bpy imported there)

HAVE_BPY = importlib.util.find_spec("bpy") is not None
needs_bpy = pytest.mark.skipif(not HAVE_BPY, reason="bpy (Cycles) not installed")

COMPILE_SCRIPT = r"""
import json, os, sys
import bpy  # must come before _cycles
# The wheel's own oslquery/OpenImageIO folder (docs/cycles.md); not needed
# to compile, but any later use of cycles.osl in this process relies on it.
sys.path.insert(0, bpy.utils.resource_path("LOCAL") + "/python/lib/python3.11/site-packages")
import _cycles

results = {}
for src in sys.argv[1:]:
    log = src + ".log"
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    sys.stdout.flush(); sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    os.dup2(fd, 1); os.dup2(fd, 2)
    try:
        ok = bool(_cycles.osl_compile(src, src[:-4] + ".oso"))
    finally:
        os.dup2(saved[0], 1); os.dup2(saved[1], 2); os.close(fd)
    with open(log) as f:
        results[src] = [ok, f.read()]
print("RESULTS" + json.dumps(results))
"""


def compile_osl_sources(sources: dict[str, str], folder: Path) -> dict[str, tuple[bool, str]]:
    """Compile OSL texts with Cycles' `_cycles.osl_compile` in a fresh Python process.

    Args:
        sources: key -> OSL source text.
        folder: where the .osl, .oso and compiler logs are written.

    Returns:
        key -> (compiled?, compiler output with file:line messages).
    """
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for i, (key, text) in enumerate(sources.items()):
        path = folder / f"s{i}.osl"
        path.write_text(text, encoding="utf-8")
        paths[key] = str(path)
    script = folder / "compile.py"
    script.write_text(COMPILE_SCRIPT, encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, str(script), *paths.values()],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULTS")]
    assert proc.returncode == 0 and lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    raw = json.loads(lines[-1][len("RESULTS") :])
    return {key: (bool(raw[p][0]), str(raw[p][1])) for key, p in paths.items()}


ALL = "<all helpers>"
BROKEN = "<missing requirement>"


@pytest.fixture(scope="module")
def compiled(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[bool, str]]:
    """Compile results for: all helpers together, each helper alone, and a broken file."""
    if not HAVE_BPY:
        pytest.skip("bpy (Cycles) not installed")
    pre = prelude.default_prelude()
    names = sorted(pre.available(), key=lambda n: pre.helper(n).order)
    sources = {ALL: make_shader(names)}
    sources.update({n: make_shader([n]) for n in names})
    # guards the harness: dropping a required block must make the compile fail
    sources[BROKEN] = make_shader(["rsl_ctransform"]).replace(pre.helper("rsl_rgb_to_hsv").text, "")
    return compile_osl_sources(sources, tmp_path_factory.mktemp("prelude_compile"))


@pytest.mark.bpy
@needs_bpy
def test_all_helpers_compile_together(compiled) -> None:
    ok, log = compiled[ALL]
    assert ok, log


@pytest.mark.bpy
@needs_bpy
@pytest.mark.parametrize("name", sorted(prelude.available()))
def test_each_helper_compiles_alone(compiled, name: str) -> None:
    ok, log = compiled[name]
    assert ok, f"{name}:\n{log}"


@pytest.mark.bpy
@needs_bpy
def test_missing_requirement_fails_to_compile(compiled) -> None:
    ok, log = compiled[BROKEN]
    assert not ok
    assert "rsl_rgb_to_hsv" in log


# ---------------------------------------------------------------------------
# Values from a real Cycles render (8x4 pixels; each pixel evaluates one case)

W, H = 8, 4
C = (0.2, 0.4, 0.8)
C2 = (0.9, 0.3, 0.1)
YIQ = ((0.299, 0.587, 0.114), (0.596, -0.275, -0.321), (0.212, -0.523, 0.311))
XYZ = (
    (0.4123908, 0.3575843, 0.1804808),
    (0.2126390, 0.7151687, 0.0721923),
    (0.0193308, 0.1191948, 0.9505322),
)


def _mul(m: tuple[tuple[float, ...], ...], c: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(sum(m[i][j] * c[j] for j in range(3)) for i in range(3))


def _xyY(c: tuple[float, ...]) -> tuple[float, ...]:
    x = _mul(XYZ, c)
    return (x[0] / sum(x), x[1] / sum(x), x[1])


# case index -> (OSL colour expression, or a "{...}" block that sets `val`;
#                expected colour, or None where a separate test checks it)
CASES: list[tuple[str, tuple[float, float, float] | None]] = [
    # OSL's native mod, 3-argument distance and matrix division are RSL's mod, ptlined
    # and m1 / m2 (osl/builtins.py maps them natively): checked here
    ("color(mod(-0.25, 1), mod(-3.5, 2), mod(5.5, 2))", (0.75, 0.5, 1.5)),
    (
        "color(distance(point(0), point(1,0,0), point(2,1,0)),"
        " distance(point(0), point(1,0,0), point(0.5,2,0)),"
        " distance(point(1), point(1), point(1,4,5)))",
        (math.sqrt(2.0), 2.0, 5.0),
    ),
    ('rsl_ctransform("hsv", color(0.2, 0.4, 0.8))', colorsys.rgb_to_hsv(*C)),
    ('rsl_ctransform("hsv", color(0.9, 0.3, 0.1))', colorsys.rgb_to_hsv(*C2)),
    ('rsl_ctransform("hsv", "rgb", color(0.3, 0.5, 0.7))', colorsys.hsv_to_rgb(0.3, 0.5, 0.7)),
    ('rsl_ctransform("rgb", "hsl", color(0.9, 0.3, 0.1))', None),  # vs colorsys hls below
    ('rsl_ctransform("hsl", "rgb", color(0.3, 0.5, 0.7))', colorsys.hls_to_rgb(0.3, 0.7, 0.5)),
    ('rsl_ctransform("YIQ", color(0.2, 0.4, 0.8))', _mul(YIQ, C)),
    ('rsl_ctransform("xyz", color(0.2, 0.4, 0.8))', _mul(XYZ, C)),
    ('rsl_ctransform("xyY", color(0.2, 0.4, 0.8))', _xyY(C)),
    ('rsl_ctransform("xyY", "hsv", rsl_ctransform("hsv", "xyY", color(0.3, 0.5, 0.7)))', (0.3, 0.5, 0.7)),
    ('rsl_ctransform("YIQ", "rgb", rsl_ctransform("YIQ", color(0.2, 0.4, 0.8)))', C),
    (
        'color(rsl_spline("b-spline", 0.5, kf), rsl_spline(0.5, kf), rsl_spline("linear", 0.5, kf))',
        (124.0 / 48.0, 2.25, 2.5),
    ),
    ('rsl_transform_point("current", "raster", P)', None),  # (col+0.5, row_from_top+0.5, .)
    ('rsl_transform_point("NDC", P)', None),
    (
        "color(rsl_depth(P),"
        ' distance(rsl_transform_point("raster", "current", rsl_transform_point("raster", P)), P),'
        ' distance(rsl_transform_point("NDC", "world", rsl_transform_point("world", "NDC", P)), P))',
        ((5.0 - 0.1) / (100.0 - 0.1), 0.0, 0.0),
    ),
    (
        "{ vector a = rsl_faceforward(vector(0,0,1), vector(1,0,0), vector(0,0,1));"
        " vector b = rsl_faceforward(vector(0,0,1), vector(0,0,-1), vector(0,0,1));"
        " vector c = rsl_faceforward(vector(0,0,1), vector(0,0,1), vector(0,0,1));"
        " val = color(a[2], b[2], c[2]); }",
        (0.0, 1.0, -1.0),
    ),
    ("color(rsl_random_float(P, seq), rsl_random_float(P, seq), seq)", None),
    ("{ matrix e = (m1 / m2) * m2; val = color(e[0][1], e[1][2], e[3][0]); }", (2.0, 3.0, 1.0)),
    ("color(rsl_comp(cc, 0), rsl_comp(cc, 1), rsl_comp(m1, 3, 2))", (1.0, 7.0, 3.0)),
    ("color(rsl_calculatenormal(P))", (0.0, 0.0, 1.0)),
    ("color(rsl_Deriv(3 * P[0] + 1, P[0]), rsl_Deriv(P[0] * P[0], P[0]) - 2 * P[0], rsl_Deriv(P[0], P[2]))", (3.0, 0.0, 0.0)),
    ("color(rsl_filterstep(P[0] - 100, P[0]), rsl_filterstep(P[0] + 100, P[0]), rsl_filterstep(P[0], P[0]))", (1.0, 0.0, 0.5)),
    (
        '{ point a = transform(rsl_space_matrix("raster", "current"), rsl_transform_point("raster", P));'
        ' vector b = rsl_transform_vector("world", "raster", vector(0, 1, 0));'
        ' normal c = rsl_transform_normal("world", "NDC", normal(0, 1, 0));'
        " val = color(distance(a, P), sign(b[1]), sign(c[1])); }",
        (0.0, -1.0, -1.0),
    ),
    ("color(rsl_area(P) > 0, rsl_raster_height(), rsl_spline_basis(\"b-spline\") == \"bspline\")", (1.0, float(H), 1.0)),
]  # fmt: skip

RENDER_SCRIPT = r"""
import json, sys
import bpy
sys.path.insert(0, bpy.utils.resource_path("LOCAL") + "/python/lib/python3.11/site-packages")
import cycles.osl

osl_src, out_exr, W, H = sys.argv[-4], sys.argv[-3], int(sys.argv[-2]), int(sys.argv[-1])
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.shading_system = True
scene.cycles.samples = 1
scene.cycles.use_denoising = False
scene.cycles.use_adaptive_sampling = False
scene.cycles.filter_width = 0.01
scene.render.resolution_x, scene.render.resolution_y = W, H
scene.render.resolution_percentage = 100
scene.view_settings.view_transform = "Standard"
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
cam.data.clip_start, cam.data.clip_end = 0.1, 100.0
cam.location = (0.0, 0.0, 5.0)
scene.collection.objects.link(cam)
scene.camera = cam
bpy.ops.mesh.primitive_plane_add(size=20)
plane = bpy.context.active_object
mat = bpy.data.materials.new("m")
nt = mat.node_tree
nt.nodes.clear()
out = nt.nodes.new("ShaderNodeOutputMaterial")
node = nt.nodes.new("ShaderNodeScript")
text = bpy.data.texts.new("probe.osl")
text.from_string(open(osl_src).read())
node.mode = "INTERNAL"
node.script = text
msgs = []
cycles.osl.update_script_node(node, lambda kind, msg: msgs.append(msg))
if "Cout" not in node.outputs:
    print("COMPILE-FAILED", msgs)
    sys.exit(3)
nt.links.new(node.outputs["Cout"], out.inputs["Surface"])
plane.data.materials.append(mat)
scene.render.filepath = out_exr
bpy.ops.render.render(write_still=True)
img = bpy.data.images.load(out_exr)
px = list(img.pixels[:])  # bottom row first, RGBA
rows = [[px[((H - 1 - r) * W + c) * 4:((H - 1 - r) * W + c) * 4 + 3] for c in range(W)] for r in range(H)]
print("PIXELS" + json.dumps(rows))
"""


def _probe_shader() -> str:
    body = "\n".join(
        f"    {'if' if k == 0 else 'else if'} (k == {k}) "
        + (expr if expr.startswith("{") else f"val = {expr};")
        for k, (expr, _) in enumerate(CASES)
    )
    return (
        prelude.emit(prelude.available())
        + textwrap.dedent(
            """
        shader probe(output closure color Cout = 0)
        {
            point rc = transform("raster", P);   // Cycles raster: origin bottom-left
            int k = (int)floor(rc[0]) + @W@ * (@H@ - 1 - (int)floor(rc[1]));  // row 0 = top
            float kf[4] = {0, 1, 4, 9};
            float seq = 0;
            matrix m1 = matrix(1,2,0,0, 0,1,3,0, 4,0,1,0, 1,2,3,1);
            matrix m2 = matrix(2,0,0,0, 0,3,0,0, 0,0,4,0, 5,6,7,1);
            color cc = color(1, 2, 3);
            rsl_setcomp(cc, 1, 7);
            color val = color(-999);
        """.replace("@W@", str(W)).replace("@H@", str(H))
        )
        + body
        + "\n    Cout = emission() * val;\n}\n"
    )


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> list[list[list[float]]]:
    """Pixel colours (row 0 = top) of the probe shader rendered by Cycles (subprocess)."""
    if not HAVE_BPY:
        pytest.skip("bpy (Cycles) not installed")
    folder = tmp_path_factory.mktemp("prelude_render")
    src = folder / "probe.osl"
    src.write_text(_probe_shader(), encoding="utf-8")
    script = folder / "render.py"
    script.write_text(RENDER_SCRIPT, encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, str(script), str(src), str(folder / "out.exr"), str(W), str(H)],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("PIXELS")]
    assert proc.returncode == 0 and lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(lines[-1][len("PIXELS") :])


def _pixel(rows: list[list[list[float]]], k: int) -> list[float]:
    return rows[k // W][k % W]


@pytest.mark.bpy
@needs_bpy
@pytest.mark.parametrize("k", [k for k, (_, want) in enumerate(CASES) if want is not None])
def test_render_values(rendered, k: int) -> None:
    expr, want = CASES[k]
    assert want is not None
    assert _pixel(rendered, k) == pytest.approx(list(want), abs=2e-4), expr


@pytest.mark.bpy
@needs_bpy
def test_render_hsl_matches_colorsys(rendered) -> None:
    hue, light, sat = colorsys.rgb_to_hls(*C2)
    assert _pixel(rendered, 5) == pytest.approx([hue, sat, light], abs=2e-4)


@pytest.mark.bpy
@needs_bpy
def test_render_rsl_raster_and_ndc_are_top_left(rendered) -> None:
    k_raster, k_ndc = 13, 14
    for k in (k_raster, k_ndc):  # the case pixels' own coordinates
        row, col = divmod(k, W)
        scale = (1.0, 1.0) if k == k_raster else (1.0 / W, 1.0 / H)
        got = _pixel(rendered, k)
        assert got[0] == pytest.approx((col + 0.5) * scale[0], abs=1e-3)
        assert got[1] == pytest.approx((row + 0.5) * scale[1], abs=1e-3)


@pytest.mark.bpy
@needs_bpy
def test_render_random_is_uniform_and_sequenced(rendered) -> None:
    r1, r2, seq = _pixel(rendered, 17)
    assert 0.0 <= r1 < 1.0 and 0.0 <= r2 < 1.0 and r1 != r2
    assert seq == 2.0


@pytest.mark.parametrize("text", [
    "float rsl_a(float x)", "rsl_a (", "rsl_a\n(", "foo(rsl_a ( ", "(rsl_a(",  # found
    "xrsl_a(", "rsl_ab(", "2rsl_a(", "_rsl_a(", "\u00e9rsl_a(", "rsl_a", "rsl_a x (",
    "rsl_arsl_a(",  # not a whole word, or no parenthesis
])
def test_a_helper_block_defines_its_name_as_the_word_pattern_says(text: str) -> None:
    """The check that a block defines its helper (str.find, no regex per name) agrees
    with the word pattern ``\\bNAME\\s*\\(`` it stands for."""
    from rsl_bridge.osl.prelude import _calls_or_defines

    words = set(re.findall(r"\b([A-Za-z_]\w*)\s*\(", text))
    assert _calls_or_defines(text, "rsl_a") == ("rsl_a" in words)
