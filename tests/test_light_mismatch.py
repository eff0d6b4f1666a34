"""A Blender light whose RSL shader does not fit its type (a ``shadowspot`` on a Point
light) is warning W4005, and the light keeps its type's own shader (bpy, in a child
process as the add-on tests run)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
SCRIPT = """
import json, sys
sys.path.insert(0, sys.argv[1])
import bpy
from rsl_bridge.blender import lights
from rsl_bridge.diagnostics import Reporter
scene = bpy.context.scene
for o in list(scene.objects):
    bpy.data.objects.remove(o)
for name, kind, shader in (("bulb", "POINT", "shadowspot"), ("cone", "SPOT", "shadowspot"),
                           ("sun", "SUN", "spotlight")):
    obj = bpy.data.objects.new(name, bpy.data.lights.new(name, kind))
    obj["rsl_shader"] = shader
    scene.collection.objects.link(obj)
rep = Reporter()
rig, _ = lights.rig_from_scene(scene, [], reporter=rep)
print(json.dumps({"rig": [[li.name, li.shader] for li in rig.lights],
                  "warnings": [[d.code, d.message, d.help_text] for d in rep.items]}))
"""


@pytest.mark.bpy
def test_a_shader_that_does_not_fit_the_light_type_is_a_warning() -> None:
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(ROOT)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    rig = dict(map(tuple, out["rig"]))
    assert rig["bulb"] == "pointlight" and rig["cone"] == "shadowspot"
    assert rig["sun"] == "distantlight"
    msgs = {m.split("'")[1]: (code, m, h) for code, m, h in out["warnings"]}
    assert set(msgs) == {"bulb", "sun"}
    code, message, help_text = msgs["bulb"]
    assert code == "W4005" and "'shadowspot' does not fit a Blender POINT light" in message
    assert "lit as pointlight" in message and "SPOT" in help_text
