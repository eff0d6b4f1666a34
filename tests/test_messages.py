"""attribute(), option() and rendererinfo() (RISpec 3.2 section 15.8) with the answers of
rsl_bridge/messages.py: hand-known values in the reference evaluator, the same answers
from Cycles (the Blender object's name, the render's size, the clipping planes), and the
diagnostics for queries that have no answer or a computed name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge import messages as M
from rsl_bridge.api import compile_osl, translate_text
from rsl_bridge.reference.images import evaluate_scene
from rsl_bridge.reference.machine import EvalError

ROOT = Path(__file__).parent.parent

# Each channel encodes answers: red the object's name (1 "plane", 0.5 "sphere", 0.25 any
# other, 0 none), green the Format and Clipping answers, blue the renderer's.
NAMES = """\
surface names()
{
    string nm = "", rn = "", vs = "";
    float fmt[2] = {0, 0}, cl[2] = {0, 0};
    float got = attribute("identifier:name", nm);
    float k = nm == "plane" ? 1 : (nm == "sphere" ? 0.5 : 0.25);
    float f = option("Format", fmt) + option("Clipping", cl);
    float r = rendererinfo("renderer", rn) + rendererinfo("versionstring", vs);
    Ci = color(got * k, f * 0.1 + fmt[0] / 400 + fmt[1] / 800 + cl[0] * 10 + cl[1] * 1e-4,
               r * 0.1 + (rn == "rsl_bridge/Cycles" ? 0.3 : 0) + (vs == "0.1.0" ? 0.4 : 0));
    Oi = 1;
}
"""


def _expected(name_factor: float, size: int) -> np.ndarray:
    green = 0.2 + size / 400 + size / 800 + 0.01 * 10 + 1000 * 1e-4
    return np.array([name_factor, green, 0.2 + 0.3 + 0.4])


def _ref(text: str, scene: str = "plane", size: int = 20) -> dict[str, np.ndarray]:
    tr = translate_text(text, "q.sl")
    assert tr.shader is not None
    return evaluate_scene(tr, scene, size)


@pytest.mark.parametrize(("scene", "factor"), [("plane", 1.0), ("sphere", 0.5)])
def test_reference_answers_from_its_scene(scene: str, factor: float) -> None:
    img = _ref(NAMES, scene, 40)
    hit = img["hit"]
    assert np.allclose(img["Ci"][hit], _expected(factor, 40), atol=1e-12)


def test_unknown_queries_return_0_and_leave_the_output() -> None:
    img = _ref("surface q()\n{\n    float v = 0.25, w[3] = {0.5, 0.5, 0.5};\n"
               "    float a = attribute(\"nosuch\", v);\n"
               "    float b = attribute(\"identifier:name\", v);  // a string answer\n"
               "    float c = option(\"Format\", w) + option(\"Clipping\", v);\n"
               "    Ci = color(a + b + v, c * 0.1 + w[2], w[0] / 100);\n    Oi = 1;\n}\n")
    hit = img["hit"]
    # Format fills 3 values (20, 20, 1): c = 1; Clipping into a float has no answer
    assert np.allclose(img["Ci"][hit], (0.25, 0.1 + 1.0, 0.2), atol=1e-12)


def test_writer_warns_of_unanswered_queries_at_their_line() -> None:
    tr = translate_text("surface q()\n{\n    float v = 0;\n"
                        "    float a = option(\"ShadingRate\", v);\n    Ci = a;\n}\n", "q.sl")
    assert tr.ok
    (w,) = [d for d in tr.diagnostics if d.code == "W4002"]
    assert w.where == ("q.sl", 4, 1) and "ShadingRate" in w.message
    assert "float a = 0;" in tr.osl  # the call is its answer, 0


def test_a_computed_name_is_rejected_by_both_sides() -> None:
    text = ("surface q(string which = \"Format\")\n{\n    float v[3];\n"
            "    float a = option(concat(which, \"\"), v);\n    Ci = a;\n}\n")
    tr = translate_text(text, "q.sl")
    assert not tr.ok and [d.code for d in tr.diagnostics if d.is_error] == ["E4001"]
    with pytest.raises(EvalError) as info:
        evaluate_scene(tr, "plane", 8)  # the IR the writer rejected
    assert [d.code for d in info.value.diagnostics] == ["E5002"]


def test_every_answer_is_documented() -> None:
    for (fn, name), answer in M.QUERIES.items():
        assert fn in M.QUERY_FUNCTIONS and name and answer.doc
    assert M.VERSION_STRING == ".".join(str(x) for x in M.VERSION[:3])
    import rsl_bridge

    assert rsl_bridge.__version__ == M.VERSION_STRING


@pytest.mark.bpy
@pytest.mark.parametrize("scene", ["plane", "sphere"])
def test_cycles_answers_match_the_reference(scene: str, tmp_path: Path) -> None:
    from rsl_bridge.compare import compare

    src = tmp_path / "names.sl"
    src.write_text(NAMES)
    cmp = compare(src, scene, "exact", 1, 40, out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    hit = cmp.reference.max(axis=-1) > 0
    factor = 1.0 if scene == "plane" else 0.5
    assert np.allclose(cmp.cycles[hit], _expected(factor, 40), atol=2e-4)


@pytest.mark.bpy
def test_attribute_name_is_the_blender_objects(tmp_path: Path) -> None:
    """On a .blend file Cycles answers the object's own name (sample_blends/sphere.blend:
    the object 'sphere')."""
    from rsl_bridge.blender.client import render_subprocess

    tr = translate_text(NAMES, "names.sl")
    assert tr.ok
    got = render_subprocess(tr.osl, str(ROOT / "sample_blends" / "sphere.blend"), None,
                            resolution=24, samples=1, out_dir=tmp_path, passes=False)
    img = np.asarray(got["combined"])[..., :3]
    hit = img.max(axis=-1) > 0
    assert hit.sum() > 50
    assert np.allclose(img[hit][:, 0], 0.5, atol=1e-6)  # "sphere"
    assert np.allclose(img[hit][:, 2], 0.9, atol=1e-6)  # renderer and version strings


MESSAGES = ROOT / "tests" / "shaders" / "messages"


def _tinted_rig(tmp_path: Path) -> Path:
    rig = tmp_path / "rig.toml"
    rig.write_text(f'[[light]]\nname = "key"\nshader = "{MESSAGES / "tinted.sl"}"\n')
    return rig


def test_a_light_reads_the_surface_parameter_with_surface(tmp_path: Path) -> None:
    """tinted.sl asks surface("lighttint") (tintable.sl has it: (1, 0.5, 0.25)) and
    surface("lightscale") (no surface has it: the light uses 0.5)."""
    from rsl_bridge.api import Options, translate_file

    rig = _tinted_rig(tmp_path)
    tinted = evaluate_scene(translate_file(MESSAGES / "tintable.sl", Options(), rig),
                            "plane", 16)
    plain = evaluate_scene(translate_file(ROOT / "tests" / "shaders" / "matte.sl",
                                          Options(), rig), "plane", 16)
    hit = tinted["hit"]
    ci = tinted["Ci"][hit]
    assert np.allclose(ci[:, 1] / ci[:, 0], 0.5) and np.allclose(ci[:, 2] / ci[:, 0], 0.25)
    grey = plain["Ci"][hit]
    assert np.allclose(grey[:, 0], grey[:, 2]) and grey[:, 0].max() > 0.1  # no lighttint
    # the light at 40 / d^2 * 0.5 (lightscale unanswered), Kd 1: Ci = 20 cos / d^2
    assert 0.1 < ci[:, 0].max() < 1.5


def test_a_light_shader_alone_asks_no_surface() -> None:
    from rsl_bridge.api import translate_file

    tr = translate_file(MESSAGES / "tinted.sl")
    assert tr.ok and compile_osl(tr).ok
    assert "rsl_has_lighttint_color" in tr.osl


@pytest.mark.bpy
@pytest.mark.parametrize("surface", ["tintable.sl", "../matte.sl"])
def test_surface_messages_render_as_the_reference(surface: str, tmp_path: Path) -> None:
    from rsl_bridge.compare import compare

    cmp = compare(MESSAGES / surface, "plane", "exact", 1, 32, lights=_tinted_rig(tmp_path),
                  out_dir=tmp_path)
    assert cmp.report["passes"], cmp.report
    assert cmp.reference.max() > 0.1
