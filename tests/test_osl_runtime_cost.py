"""What Cycles' OSL runtime optimiser leaves of a translation (docs/cycles.md, "What a
shader costs per render"), counted by OSL's own statistics (``OSL_OPTIONS=
statistics:level=1``: one "Optimized N ops to M" line per render, the instructions that
OSL's JIT compiles again on every render). Each check renders the writer's form and the
form it replaced in one bpy session, on the sphere with its UV map linked, and compares:
points for the UV inputs (a vector input gave the UV Map link a conversion layer), and
``transparent()`` behind ``if (Oi != color(1))`` (dropped where Oi folds to 1, kept where
it does not)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from blender_session import run_session

from rsl_bridge.api import translate_file, translate_text

ROOT = Path(__file__).resolve().parents[1]

RENDER = r"""
import json, sys
import bpy
from rsl_bridge.blender import render
from rsl_bridge.rig import Rig
render.setup_osl_path()
scene = render.open_scene("sphere", Rig.from_toml(sys.argv[1]), 8)
render.set_passes(scene, False)
obj = render.shaded_object(scene)
linked = []
for k, path in enumerate(sys.argv[2:]):
    mat, node = render.make_script_material(f"probe{k}", open(path).read())
    linked.append(render.link_uv_maps(mat, node, [obj]))
    render.assign_material(obj, mat)
    bpy.ops.render.render(write_still=False, scene=scene.name)
print("RESULT" + json.dumps({"linked": linked}))
"""
_OPS = re.compile(r"Optimized \d+ ops to (\d+)")
GUARDED = re.compile(r"\n(\s*)if \((\S+) != color\(1\)\)\n\s*Cout \+= ")


def jit_ops(variants: list[str], rig_toml: str, tmp_path: Path) -> tuple[list[int], dict]:
    """The ops left after OSL's optimiser in one render of each of ``variants`` (OSL
    texts, rendered in turn in one bpy session), and the session's result."""
    paths = []
    for k, text in enumerate(variants):
        paths.append(tmp_path / f"probe{k}.osl")
        paths[-1].write_text(text)
    (tmp_path / "rig.toml").write_text(rig_toml)
    env = dict(os.environ, OSL_OPTIONS="statistics:level=1")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    result, proc = run_session(RENDER, tmp_path / "rig.toml", *paths, cwd=tmp_path, env=env)
    ops = [int(n) for n in _OPS.findall(proc.stdout + proc.stderr)]
    assert len(ops) == len(variants), ops
    return ops, result


def unguarded(osl: str) -> str:
    """The writer's output with ``transparent()`` added without the guard (the form it
    replaced)."""
    out, n = GUARDED.subn(lambda m: f"\n{m.group(1)}Cout += ", osl)
    assert n == 1, osl[-400:]
    return out


@pytest.mark.bpy
def test_uv_points_and_the_transparency_guard_leave_fewer_ops(tmp_path: Path) -> None:
    tr = translate_file(ROOT / "tests" / "seed" / "band.sl")
    osl = tr.osl
    assert "point rsl_uv_in" in osl and "if (g.Oi != color(1))" in osl
    as_vectors = osl.replace("point rsl_uv_in", "vector rsl_uv_in").replace(
        "rsl_uv = rsl_uv_in;", "rsl_uv = point(rsl_uv_in);")
    ops, result = jit_ops([osl, as_vectors, unguarded(osl)], tr.rig.to_toml(), tmp_path)
    assert all(result["linked"]), result  # the UV map is linked in every render
    now, vectors, no_guard = ops
    assert vectors - now >= 3, ops  # the conversion layer's ops
    assert no_guard > now, ops  # the zero-weight transparent() closure's


@pytest.mark.bpy
def test_a_translucent_shader_keeps_its_transparent_closure(tmp_path: Path) -> None:
    tr = translate_text("surface half() { Oi = 0.25 + 0.5 * s; Ci = Oi * Cs; }\n",
                        "half.sl")
    assert tr.ok and tr.osl is not None
    ops, _ = jit_ops([tr.osl, unguarded(tr.osl)], tr.rig.to_toml(), tmp_path)
    assert ops[0] >= ops[1], ops  # the guard adds its test; the closure stays
