"""A Blender lamp whose node tree runs an RSL light shader (osl/lamp.py), so physical
mode's closures, Cycles' shadows and its global illumination see the RSL light (bpy).

Contract
- :func:`install` gives ``lamp`` (a POINT light's data) the node tree of ``plan``: a
  Script node named ``RSL <light>`` (internal text ``<light>_lamp.osl``) linked to the
  Light Output's Surface, power ``LAMP_POWER`` and shadows as the plan says; an earlier
  Script node it put there is replaced.
- :func:`lamp_plan` translates a rig light (an RSL light shader file) to its plan;
  ``None`` and the reasons when the file does not translate.
- :func:`apply_to_object` (the add-on's "Drive Lamp" operator) does both for a light
  object from its RSL panel (blender/lights.light_from_object): a Point light only (a
  spot or area lamp would shape the RSL light a second time; W4014), and it returns the
  messages to report: what the lamp drops (W4003) or why nothing was done.
"""

from __future__ import annotations

import bpy

from ..diagnostics import Reporter
from ..osl.lamp import LAMP_POWER, Lamp, lamp_for
from ..pipeline import light_shaders
from ..rig import Light, Rig
from .render import compile_script_node, new_script_node

NODE_PREFIX = "RSL "


def lamp_plan(light: Light) -> tuple[Lamp | None, list[str]]:
    """The lamp for ``light`` (an RSL light shader file), or None and why not."""
    rep = Reporter()
    bound = light_shaders(Rig([light]), rep)
    if not bound or rep.has_errors:
        return None, [d.message for d in rep.errors] or ["the light shader did not bind"]
    plan = lamp_for(bound[0], rep)
    if rep.has_errors:
        return None, [d.message for d in rep.errors]
    return plan, []


def install(lamp: bpy.types.Light, plan: Lamp) -> None:
    """Put ``plan``'s Script node in ``lamp``'s node tree (see the module docstring)."""
    assert plan.osl is not None
    lamp.use_nodes = True
    tree = lamp.node_tree
    for node in [n for n in tree.nodes if n.name.startswith(NODE_PREFIX)]:
        tree.nodes.remove(node)
    text = bpy.data.texts.get(f"{plan.name}_lamp.osl") or bpy.data.texts.new(
        f"{plan.name}_lamp.osl")
    text.from_string(plan.osl)
    out = next((n for n in tree.nodes if n.type == "OUTPUT_LIGHT"), None)
    if out is None:
        out = tree.nodes.new("ShaderNodeOutputLight")
    node = new_script_node(tree, text, f"{NODE_PREFIX}{plan.name}")
    compile_script_node(node)
    tree.links.new(node.outputs[0], out.inputs["Surface"])
    lamp.energy = LAMP_POWER
    lamp.shadow_soft_size = 0.0
    lamp.use_shadow = plan.shadows


def apply_to_object(obj: bpy.types.Object, search: list[str]) -> tuple[bool, list[str]]:
    """Drive ``obj``'s lamp by its RSL light shader; (done, messages to report)."""
    from .lights import light_from_object

    light, _binding = light_from_object(obj, obj.name, search)
    if not light.shader.endswith(".sl"):
        return False, [f"light '{obj.name}' has no RSL light shader file (a standard "
                       "light is Blender's own lamp already)"]
    if obj.data.type != "POINT":
        rep = Reporter()
        d = rep.report("W4014", light=obj.name, kind=obj.data.type.title())
        return False, [d.message]
    plan, errors = lamp_plan(light)
    if plan is None:
        return False, errors
    warnings = [Reporter().report("W4003", light=obj.name, dropped=d).message
                for d in plan.drops]
    if plan.osl is None:
        return False, warnings
    install(obj.data, plan)
    return True, warnings
