"""The generic baseline: OSL that models nothing about the scene, for the benchmarks.

``bench/model_only.py`` measures what specialising the translation to the shader and the
rig saves against this: every prelude helper, every standard light type, and the rig as
arrays of ``GENERIC_SIZE`` slots that the light loops walk at run time (a type code per
slot picks the light function). ``assemble.write_osl(..., generic=True)`` uses it; no
user-facing command does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..ir import nodes as N
from ..ir.lights import LightShader
from ..sema.types import Type
from .lightloop import light_function_name
from .names import safe

GENERIC_SIZE = 8
GENERIC_KINDS = {1: "ambientlight", 2: "pointlight", 3: "distantlight", 4: "spotlight"}


@dataclass
class GenericRig:
    """``size`` slots, the standard light shader of each type code, and the (type code,
    values) of each rig light."""

    size: int
    kinds: dict[int, N.Shader]
    slots: list[tuple[int, dict[str, object]]]

    def fields(self) -> list[tuple[str, Type]]:
        seen: dict[str, Type] = {}
        for sh in self.kinds.values():
            for p in sh.params:
                seen.setdefault(p.var.name, p.var.ty)
        return list(seen.items())

    def struct_lines(self, w: Any) -> list[str]:
        out = ["struct RslLights {", f"    float type[{self.size}];"]
        for name, ty in self.fields():
            out.append(f"    {w.type_name(ty)} {safe(name)}[{self.size}];")
        return [*out, "};", ""]

    def param_lines(self, w: Any) -> list[str]:
        pad = self.size - len(self.slots)
        types = [float(code) for code, _ in self.slots] + [0.0] * pad
        out = [f"    float rsl_light_type[{self.size}] = "
               f"{{{', '.join(w.literal(t, Type('float')) for t in types)}}},"]
        for name, ty in self.fields():
            empty = 0.0 if ty.is_float else (0.0,) * 3
            values = [w.literal(vals.get(name, empty), ty) for _code, vals in self.slots]
            values += [w.literal(empty, ty)] * pad
            out.append(f"    {w.type_name(ty)} rsl_light_{name}[{self.size}] = "
                       f"{{{', '.join(values)}}},")
        return out

    def write_setup(self, w: Any) -> None:
        """The slot arrays into ``lights``, then the ambient lights into g.rsl_ambient."""
        w.line("RslLights lights;")
        w.line(f"for (int i = 0; i < {self.size}; i++) {{")
        w.line("    lights.type[i] = rsl_light_type[i];")
        for name, _ in self.fields():
            w.line(f"    lights.{safe(name)}[i] = rsl_light_{name}[i];")
        w.line("}")
        amb = self.kinds[1]
        args = ", ".join(["g.P", *[f"lights.{safe(p.var.name)}[i]" for p in amb.params],
                          "L", "Cl"])
        w.line(f"for (int i = 0; i < {self.size}; i++) {{")
        w.line("    vector L = 0;")
        w.line("    color Cl = 0;")
        w.line(f"    if (lights.type[i] == 1) {{ {light_function_name(amb)}({args}); "
               "g.rsl_ambient += Cl; }")
        w.line("}")

    def write_loop(self, w: Any, s: N.Illuminance) -> None:
        """An illuminance loop over every slot, dispatching on the type code."""
        w.loop_count += 1
        li = f"rsl_li{w.loop_count}"
        w.open_light_loop(li, self.size, s)
        w.line(f"int rsl_type = (int)lights.type[{li}];")
        for code, sh in self.kinds.items():
            if code == 1:
                continue  # ambient lights never reach illuminance
            args = ", ".join(["rsl_Ps", *[f"lights.{safe(p.var.name)}[{li}]"
                                          for p in sh.params], "L", "Cl"])
            w.line(f"if (rsl_type == {code}) rsl_lit = {light_function_name(sh)}({args});")
        w.line("if (rsl_lit) {")
        w.at.indent += 1
        w.line("L = -L;")
        w.cone_and_body(s, None)


def make_generic(lights: list[LightShader], standard: dict[str, N.Shader]) -> GenericRig:
    kinds = {code: standard[name] for code, name in GENERIC_KINDS.items()}
    codes = {name: code for code, name in GENERIC_KINDS.items()}
    slots = [(codes.get(u.light.shader, 0), dict(u.values)) for u in lights]
    return GenericRig(GENERIC_SIZE, kinds, slots[:GENERIC_SIZE])
