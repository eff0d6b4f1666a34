"""The lowered RISpec definitions of diffuse()/specular()/phong(), lowered once per process
and copied into each shader that calls them (rsl_bridge/ir/stdcache.py).

A copy must be what lowering the definition for that shader gives: the tests translate
shaders that differ in mode, rig, renderer profile and globals one after another in this
process (so later ones reuse the definitions lowered for earlier ones) and compare every
OSL text and diagnostic with the same translation in a fresh process, and with the
definitions lowered afresh (``stdcache.ENABLED = False``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rsl_bridge.api import Options, translate_text
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.ir import nodes as N
from rsl_bridge.ir import stdcache
from rsl_bridge.ir.lower import Lowerer
from rsl_bridge.pipeline import definitions
from rsl_bridge.sema.types import Type

ROOT = Path(__file__).resolve().parents[1]

LIT = """
surface lit(float Ks = 0.5; float roughness = 0.1)
{
    normal Nf = faceforward(normalize(N), I);
    vector V = -normalize(I);
    Ci = Cs * (diffuse(Nf) + Ks * specular(Nf, V, roughness) + phong(Nf, V, 20));
}
"""
# two shaders of one file call diffuse(): the second reads globals (L) before its call
TWO = """
surface first() { Ci = diffuse(normalize(N)); }
surface second(float C = 1)
{
    color nondiff = C;
    illuminance(P) { nondiff += Cl * 0; }
    Ci = nondiff * diffuse(normalize(N));
}
"""
RIG = """
[[light]]
name = "sun"
shader = "distantlight"
[light.params]
intensity = 2.0
[[light]]
name = "fill"
shader = "pointlight"
[light.params]
lightcolor = [1.0, 0.5, 0.25]
"""


def _cases(rig: str) -> list[tuple[str, str, dict, str | None, str | None]]:
    """(source, mode, options, rig file, shader name) of each translation."""
    return [(LIT, "exact", {}, None, None), (LIT, "physical", {}, None, None),
            (LIT, "exact", {}, rig, None), (LIT, "exact", {"profile": "bmrt"}, rig, None),
            (TWO, "exact", {}, rig, "second"), (TWO, "physical", {}, None, "first")]


def _translate(case: tuple) -> tuple[str | None, list[str]]:
    text, mode, extra, rig, shader = case
    tr = translate_text(text, "case.sl", Options(mode=mode, **extra), lights=rig,
                        shader=shader)
    return tr.osl, [f"{d.code} {d.message}" for d in tr.diagnostics]


_FRESH = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from tests.test_stdcache import _cases, _translate
case = _cases(sys.argv[2])[int(sys.argv[3])]
print(json.dumps(_translate(case)))
"""


@pytest.fixture
def rig(tmp_path: Path) -> str:
    path = tmp_path / "rig.toml"
    path.write_text(RIG, encoding="utf-8")
    return str(path)


def test_reused_definitions_equal_a_fresh_process(rig: str) -> None:
    cases = _cases(rig)
    here = [_translate(c) for c in cases]  # one after another: the definitions reused
    assert all(osl is not None for osl, _ in here)
    assert "rsl_std_diffuse" in here[0][0] and "sun" in here[2][0]
    for k in range(len(cases)):
        proc = subprocess.run([sys.executable, "-c", _FRESH, str(ROOT), rig, str(k)],
                              capture_output=True, text=True, timeout=120, cwd=ROOT)
        assert proc.returncode == 0, proc.stderr
        osl, diags = json.loads(proc.stdout)
        assert (osl, diags) == tuple(here[k]), f"case {k} differs from a fresh process"


def test_reused_definitions_equal_fresh_lowering(rig: str) -> None:
    cases = _cases(rig)
    reused = [_translate(c) for c in cases + cases[::-1]]
    stdcache.ENABLED = False
    try:
        fresh = [_translate(c) for c in cases + cases[::-1]]
    finally:
        stdcache.ENABLED = True
    assert reused == fresh
    # the profile reaches specular()'s call: bmrt's text differs from RISpec's
    assert reused[2][0] != reused[3][0]


def _lowerer(kind: str = "surface") -> Lowerer:
    lw = Lowerer(Reporter(), None, definitions(), None)
    lw.shader = N.Shader(kind, "s")
    lw.coshaders = []
    return lw


def test_a_copy_is_new_and_binds_the_shaders_globals() -> None:
    fsym = definitions().functions["diffuse"]
    lw = _lowerer()
    mine = lw.globals["P"] = N.Var("P", Type("point"), "global", True)
    one = stdcache.reuse(lw, fsym, fsym.node)
    two = stdcache.reuse(_lowerer(), fsym, fsym.node)
    assert one is not None and two is not None and one is not two
    assert one.body is not two.body and one.params[0] is not two.params[0]
    assert lw.globals["P"] is mine and {"L", "Cl"} <= set(lw.globals)
    refs = [x.var for st in one.body.stmts for x in _refs(st)]
    assert mine in refs  # `extern point P` is the shader's own P


def test_a_global_of_another_varyingness_lowers_afresh() -> None:
    fsym = definitions().functions["diffuse"]
    lw = _lowerer()
    lw.globals["P"] = N.Var("P", Type("point"), "global", False)  # uniform: unlike
    assert stdcache.reuse(lw, fsym, fsym.node) is None
    fn = lw.function(fsym, fsym.node)  # lowered by lw itself
    assert fn is not None and lw.globals["P"].varying is False


def _refs(st: N.Stmt) -> list[N.Ref]:
    from rsl_bridge.ir.walk import exprs_of, walk_expr, walk_stmts

    return [x for s in walk_stmts(st) for e in exprs_of(s) for x in walk_expr(e)
            if isinstance(x, N.Ref)]


def test_the_first_copy_is_walked_and_later_ones_built_alike() -> None:
    """A template's first copy is made by walking it (``walk.copy_tree``: compiling its
    builder costs more than a one-translation process gains), the later ones by its
    builder (``ir/stencil.py``); the translations are the same text."""
    saved = dict(stdcache._TEMPLATES)
    stdcache._TEMPLATES.clear()
    try:
        texts = [translate_text(LIT, "lit.sl").osl for _ in range(3)]
        templates = [t for t in stdcache._TEMPLATES.values() if t.usable]
        assert {t.fsym.name for t in templates} >= {"diffuse", "specular", "phong"}
        assert all(t.body is not None and t.copies == 2 for t in templates)
    finally:
        stdcache._TEMPLATES.clear()
        stdcache._TEMPLATES.update(saved)
    assert texts[0] is not None and texts[0] == texts[1] == texts[2]
