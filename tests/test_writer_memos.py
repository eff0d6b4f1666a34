"""The OSL writer's remembered answers (issue 16): each is keyed on everything its text
depends on, so reusing one never changes the output.

- ``writer._DECLS``: a declaration's text per (type's base, array length, name);
- ``assemble._INITS``: the globals' set-up lines per (globals used, shader kind);
- ``Writer.var_name``: per Var, apart for light functions, forgotten when
  ``local_params`` is set.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

from rsl_bridge.api import Options, translate_file, translate_text
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.osl import assemble, writer
from rsl_bridge.osl.writer import Writer
from rsl_bridge.sema.types import Type

TESTS = Path(__file__).parent
SHADERS = [*sorted((TESTS / "seed").glob("*.sl")), *sorted((TESTS / "shaders").glob("*.sl"))]


def _clear() -> None:
    writer._DECLS.clear()
    assemble._INITS.clear()


def _all(paths: list[Path]) -> dict[str, str | None]:
    return {f"{p.name} {mode}": translate_file(p, Options(mode=mode)).osl
            for p in paths for mode in ("exact", "physical")}


def test_reused_text_equals_text_written_afresh() -> None:
    """Every shader written after all the others (the memos full of their entries, in the
    other order) gives the same OSL as written with empty memos, and as a fresh process."""
    _clear()
    fresh = {}
    for p in SHADERS:  # each with the memos emptied first
        _clear()
        fresh.update(_all([p]))
    reused = _all(list(reversed(SHADERS)))
    assert reused == fresh
    code = ("import json, sys; from pathlib import Path; "
            "from rsl_bridge.api import Options, translate_file; "
            f"print(json.dumps(translate_file(Path({str(SHADERS[0])!r})).osl))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert json.loads(out) == translate_file(SHADERS[0]).osl


def test_decl_key_holds_the_array_length_and_the_name() -> None:
    w = Writer(translate_text("surface s() { Ci = 1; }").shader, [], "exact", Reporter(), "x")
    assert w.decl(Type("float"), "a") == "float a"
    assert w.decl(Type("float", 3), "a") == "float a[3]"  # same base and name
    assert w.decl(Type("float", 4), "a") == "float a[4]"
    assert w.decl(Type("color", 3), "a") == "color a[3]"
    assert w.decl(Type("float", 3), "b") == "float b[3]"


def test_global_init_key_holds_the_names_the_kind_and_the_mode() -> None:
    """The same globals in a surface and a displacement shader (only a surface takes a
    bump normal), in exact and physical mode (physical mode measures a secondary ray's
    I from its origin), and another set of globals: global_init's lines each time."""
    _clear()
    for names, kind, mode in [({"N", "P"}, "surface", "exact"),
                              ({"N", "P"}, "displacement", "exact"),
                              ({"N", "P", "s"}, "surface", "exact"),
                              ({"N", "P"}, "light", "exact"),
                              ({"I", "P"}, "surface", "exact"),
                              ({"I", "P"}, "surface", "physical")]:
        want = tuple("    " + x if x else "" for x in assemble.global_init(names, kind, mode))
        assert assemble.indented_global_init(names, kind, mode) == want, (names, kind, mode)
    assert (assemble.indented_global_init({"N"}, "surface")
            != assemble.indented_global_init({"N"}, "displacement"))
    assert (assemble.indented_global_init({"I"}, "surface", "exact")
            != assemble.indented_global_init({"I"}, "surface", "physical"))


def test_shaders_of_each_kind_write_as_afresh() -> None:
    """The same globals in shaders of three kinds: each gives the OSL it gives with
    empty memos."""
    src = {"surface": "surface s() { Ci = color(u, v, 0); }",
           "displacement": "displacement d() { P += N * u; N = calculatenormal(P); }",
           "light": "light l() { solar(vector(0, 0, 1), 0) { Cl = color(u); } }"}
    fresh = {}
    for kind, text in src.items():
        _clear()
        fresh[kind] = translate_text(text).osl
    for kind, text in reversed(list(src.items())):  # reusing the others' entries
        assert translate_text(text).osl == fresh[kind], kind
    for kind in src:
        struct = fresh[kind].split("struct RslGlobals {")[1].split("};")[0]
        assert "    point P;" in struct and "float u;" in struct, (kind, struct)


def test_var_name_memo_follows_local_params_and_light_functions() -> None:
    sh = translate_text("surface s(float Kd = 1) { Ci = Kd; }").shader
    w = Writer(sh, [], "exact", Reporter(), "x")
    kd = sh.params[0].var
    assert w.var_name(kd) == "Kd"
    w.local_params = {id(kd)}  # the body assigns it: its local copy from now on
    assert w.var_name(kd) == "Kd_local"
    light = sh  # (only whether a light function is being written matters here)
    with w.section(light=light):  # a light function has its own parameters
        assert w.var_name(kd) == "Kd"
    assert w.var_name(kd) == "Kd_local"
    glob = next(v for v in sh.globals.values() if v.name == "Ci")
    assert w.var_name(glob) == "g.Ci"
    with w.section(light=light):
        assert w.var_name(glob) == "g_Ci"


def test_writing_leaves_nothing_for_the_cycle_collector() -> None:
    """The writer and what it made are freed by reference counting when write_osl
    returns (a reference cycle through the writer would leave every written line to
    the cycle collector: time and memory in each translation)."""
    import gc

    import rsl_bridge.api as api

    args: list = []
    real = api.write_osl

    def spy(*a, **k):
        args.append((a, k))
        return real(*a, **k)

    api.write_osl = spy
    try:
        for path in (TESTS / "seed" / "plastic.sl", TESTS / "shaders" / "gather_hits.sl"):
            assert translate_file(path).osl is not None
    finally:
        api.write_osl = real
    for a, k in args:
        gc.collect()
        gc.disable()
        try:
            assert assemble.write_osl(a[0], a[1], a[2], Reporter(), *a[4:], **k)
            assert gc.collect() == 0
        finally:
            gc.enable()


def test_the_builtins_definitions_capture_nothing() -> None:
    """The writer takes it that a RISpec definition of a built-in (ir/stdlib.sl, a
    top-level function calling no other) captures no variable, and skips
    ``walk.captured_vars`` for it: every definition of the file, called from a shader,
    captures none."""
    from rsl_bridge.ir.walk import captured_vars

    text = (Path(__file__).parent.parent / "rsl_bridge" / "ir" / "stdlib.sl").read_text()
    defined = set(re.findall(r"^\w+\s+(\w+)\s*\(", text, re.MULTILINE))
    calls = {"diffuse": "diffuse(Nf)", "specular": "specular(Nf, -normalize(I), 0.1)",
             "phong": "phong(Nf, -normalize(I), 20)"}
    assert defined == set(calls), "a new definition in stdlib.sl: call it here too"
    sh = translate_text("surface s() { normal Nf = faceforward(normalize(N), I); "
                        f"Ci = {' + '.join(calls.values())}; }}").shader
    fns = [fn for fn in sh.functions if fn.stdlib]
    assert {fn.name for fn in fns} == defined
    for fn in fns:
        assert not fn.callees and captured_vars(fn) == [], fn.name
