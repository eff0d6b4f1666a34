"""A marched noise volume as an OSL volume shader for physical mode (ir/fogmap.py's
:class:`MarchedMedium`): at each point Cycles samples along a ray, extinction
``f(P)`` and emission ``f(P) B``, ``f`` the RSL volume's own extinction function.

Contract: :func:`write_medium_osl` writes ``shader <volume>_medium(params..., output
closure color Cout)`` with ``Cout = f(P) * absorption() + f(P) B * emission()``
(``stdcycles.h``'s absorption(): its weight is the extinction per unit length; a
volume's emission() weight the radiance emitted per unit length; docs/cycles.md
"Volumes"). Its parameters are the volume shader's (sockets of the same names, the
values given). Imports no bpy.
"""

from __future__ import annotations

from ..diagnostics import Reporter
from ..ir import nodes as N
from ..ir.fogmap import MarchedMedium
from ..kinds import DEFAULT_MODE
from ..sema.types import COLOR, FLOAT, POINT


def medium_shader(volume: N.Shader, medium: MarchedMedium) -> N.Shader:
    """The IR the medium's OSL is written from: sigma = f(P); Ci = sigma B; Oi = sigma."""
    p_var, ci, oi = (N.Var("P", POINT, "global"), N.Var("Ci", COLOR, "global"),
                     N.Var("Oi", COLOR, "global"))
    sigma = N.Var("rsl_sigma", FLOAT, "local")
    call = N.CallUser(FLOAT, True, medium.function, [N.Ref(POINT, True, p_var)])
    as_color = N.Convert(COLOR, True, N.Ref(FLOAT, True, sigma))
    body = N.Block(0, volume.source, [
        N.Declare(0, volume.source, sigma, call),
        N.Assign(0, volume.source, N.Ref(COLOR, True, ci),
                 N.Binary(COLOR, True, "*", as_color, N.Const(COLOR, False, medium.background))),
        N.Assign(0, volume.source, N.Ref(COLOR, True, oi), as_color)])
    return N.Shader("surface", f"{volume.name}_medium", params=list(volume.params), body=body,
                    functions=list(volume.functions),
                    globals={"P": p_var, "Ci": ci, "Oi": oi}, globals_read={"P"},
                    globals_written={"Ci", "Oi"}, builtins=set(volume.builtins),
                    source=volume.source)


def write_medium_osl(volume: N.Shader, medium: MarchedMedium, reporter: Reporter,
                     overrides: dict[str, object] | None = None) -> str | None:
    from .assemble import write_osl

    text = write_osl(medium_shader(volume, medium), [], DEFAULT_MODE, reporter,
                     volume.source.rsplit("/", 1)[-1] or volume.name, overrides=overrides,
                     medium=True)
    return None if text is None else '#include "stdcycles.h"\n' + text
