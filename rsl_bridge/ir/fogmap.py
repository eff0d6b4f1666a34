"""An atmosphere as a Cycles volume in physical mode (docs/cycles.md "Volumes"): the
homogeneous medium that gives the picture an exponential-fog volume shader describes.

Contract
- :func:`homogeneous_fog` recognises the exponential fog of RISpec 3.2 appendix A and
  its kin, in the volume's IR: a float local ``d = 1 - exp(-length(I) / D)`` (or
  ``exp(-length(I) * k)``, ``k = 1 / D``), then ``Ci = mix(Ci, B, d)`` and optionally
  ``Oi = mix(Oi, color(1), d)``, with ``D`` (or ``k``) and ``B`` constants or parameters
  of constant value (the given ``values`` first, then the defaults). That is
  ``Ci' = Ci T + B (1 - T)`` with ``T = exp(-sigma |I|)``, ``sigma = 1 / D``: exactly a
  homogeneous medium of absorption ``sigma`` and emission ``sigma B`` along the eye ray
  (the radiance it emits over the ray is ``B (1 - T)``). The result is a
  :class:`VolumeMap`; anything else is the reason it cannot be mapped (E4018).
- The render side (blender/scenes.add_volume) builds the medium as a large box around
  the scene whose volume shader is Volume Absorption (density sigma, black) + Emission
  (colour B, strength sigma), seen by camera rays only (shadow, diffuse, glossy,
  transmission and scatter rays pass through: RSL's atmosphere acts on the eye ray, not
  on the light reaching the surface). Measured error: tests/test_volume_physical.py.
- :func:`marched_medium` recognises a noise (heterogeneous) volume marched in RSL: the
  shader's one function ``float f(point p)`` (its extinction at a point) is called in
  a loop of the body, which ends ``d = 1 - exp(-tau)`` (``tau`` a local: the optical
  depth the loop summed) and the same ``Ci``/``Oi`` mixes. The contract is that the
  loop sums ``f`` along the eye ray; the medium is then extinction ``f(P)`` and
  emission ``f(P) B`` at each point, an OSL volume Script node
  (``osl/medium.py``) that Cycles integrates with its own steps. The error of both the
  contract and the stepping is measured against the reference, which runs the RSL loop.

Imports only IR nodes and light folding; runs no front end.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from . import nodes as N
from .lights import coerce, fold


@dataclass(frozen=True)
class VolumeMap:
    """A homogeneous medium: absorption (per unit length) and emitted colour."""

    shader: str
    sigma: float
    background: tuple[float, float, float]
    # a heterogeneous medium instead: the OSL volume shader (osl/medium.py); sigma unused
    osl: str | None = None

    @property
    def emission(self) -> tuple[float, float, float]:
        return tuple(self.sigma * c for c in self.background)  # type: ignore[return-value]


def homogeneous_fog(volume: N.Shader, values: dict[str, Any] | None = None
                    ) -> VolumeMap | str:
    """The medium of ``volume`` (see the module docstring), or why there is none."""
    stmts = list(volume.body.stmts)
    if len(stmts) not in (2, 3) or not isinstance(stmts[0], N.Declare):
        return ("its body is not the exponential fog's (d = 1 - exp(-length(I) / D); "
                "Ci = mix(Ci, B, d); Oi = mix(Oi, 1, d))")
    values = values or {}
    d_var = stmts[0].var
    sigma = _extinction(stmts[0].init, volume, values)
    if isinstance(sigma, str):
        return sigma
    ci = _mix_of(stmts[1], "Ci", d_var)
    if ci is None:
        return "its second statement is not Ci = mix(Ci, B, d)"
    background = _constant(ci, volume, values)
    if not (isinstance(background, tuple) and len(background) == 3):
        return "the colour Ci is mixed toward is not a constant"
    if len(stmts) == 3:
        oi = _mix_of(stmts[2], "Oi", d_var)
        if oi is None or _constant(oi, volume, values) != (1.0, 1.0, 1.0):
            return "its third statement is not Oi = mix(Oi, color(1), d)"
    return VolumeMap(volume.name, sigma, tuple(float(c) for c in background))  # type: ignore


@dataclass(frozen=True)
class MarchedMedium:
    """A heterogeneous medium: the extinction function and the emitted colour."""

    shader: str
    function: N.Function
    background: tuple[float, float, float]


def marched_medium(volume: N.Shader, values: dict[str, Any] | None = None
                   ) -> MarchedMedium | str:
    """The medium of a marched noise volume (see the module docstring), or why not."""
    values = values or {}
    stmts = list(volume.body.stmts)
    own = [fn for fn in volume.functions if not fn.stdlib]
    if len(own) != 1 or own[0].ret.base != "float" or len(own[0].params) != 1 \
            or not own[0].params[0].ty.is_pointlike:
        return "it has no single extinction function float f(point p)"
    fn = own[0]
    tail = [i for i, st in enumerate(stmts) if isinstance(st, N.Declare)
            and _is_one_minus_exp_of_local(st.init)]
    if not tail:
        return "it does not end with d = 1 - exp(-tau)"
    i = tail[-1]
    rest = stmts[i + 1:]
    if len(rest) not in (1, 2):
        return "d = 1 - exp(-tau) is not followed by the Ci (and Oi) mixes"
    ci = _mix_of(rest[0], "Ci", stmts[i].var)
    background = _constant(ci, volume, values) if ci is not None else None
    if not (isinstance(background, tuple) and len(background) == 3):
        return "its Ci is not mixed toward a constant colour by d"
    if len(rest) == 2:
        oi = _mix_of(rest[1], "Oi", stmts[i].var)
        if oi is None or _constant(oi, volume, values) != (1.0, 1.0, 1.0):
            return "its last statement is not Oi = mix(Oi, color(1), d)"
    from .walk import walk_expr, walk_stmts

    loops = [st for st in walk_stmts(volume.body) if isinstance(st, N.Loop)]
    called = any(isinstance(x, N.CallUser) and x.func is fn for loop in loops
                 for s in walk_stmts(loop.body) for e in _exprs(s) for x in walk_expr(e))
    if not called:
        return f"{fn.name}() is not called in a loop of the body (the march)"
    return MarchedMedium(volume.name, fn, tuple(float(c) for c in background))  # type: ignore


def _exprs(st: N.Stmt) -> list[N.Expr]:
    from .walk import exprs_of

    return exprs_of(st)


def _is_one_minus_exp_of_local(e: N.Expr | None) -> bool:
    if not (isinstance(e, N.Binary) and e.op == "-" and isinstance(e.left, N.Const)
            and e.left.value == 1.0 and isinstance(e.right, N.Call)
            and e.right.name == "exp"):
        return False
    arg = e.right.args[0]
    return (isinstance(arg, N.Unary) and arg.op == "-" and isinstance(arg.value, N.Ref)
            and arg.value.var.kind == "local")


def _extinction(e: N.Expr | None, sh: N.Shader, values: dict[str, Any]) -> float | str:
    """sigma of ``1 - exp(-length(I) / D)`` or ``1 - exp(-length(I) * k)``."""
    bad = "d is not 1 - exp(-length(I) / D) with a constant D"
    if not (isinstance(e, N.Binary) and e.op == "-" and _constant(e.left, sh, values) == 1.0
            and isinstance(e.right, N.Call) and e.right.name == "exp"):
        return bad
    arg = e.right.args[0]
    if not (isinstance(arg, N.Binary) and arg.op in ("/", "*")):
        return bad
    num = arg.left
    if not (isinstance(num, N.Unary) and num.op == "-" and _is_length_of_i(num.value)):
        return bad
    k = _constant(arg.right, sh, values)
    if not isinstance(k, float) or k <= 0:
        return bad + " > 0"
    return 1.0 / k if arg.op == "/" else k


def _is_length_of_i(e: N.Expr) -> bool:
    return (isinstance(e, N.Call) and e.name == "length" and len(e.args) == 1
            and isinstance(e.args[0], N.Ref) and e.args[0].var.kind == "global"
            and e.args[0].var.name == "I")


def _mix_of(st: N.Stmt, glob: str, d_var: N.Var) -> N.Expr | None:
    """``y`` of ``glob = mix(glob, y, d)``."""
    if not (isinstance(st, N.Assign) and isinstance(st.target, N.Ref)
            and st.target.var.name == glob and st.target.var.kind == "global"):
        return None
    v = st.value
    if not (isinstance(v, N.Call) and v.name == "mix" and len(v.args) == 3):
        return None
    x, y, a = v.args
    if not (isinstance(x, N.Ref) and x.var is st.target.var and isinstance(a, N.Ref)
            and a.var is d_var):
        return None
    return y


def _constant(e: N.Expr, sh: N.Shader, values: dict[str, Any]) -> Any:
    while isinstance(e, N.Convert) and not e.ty.is_triple:
        e = e.value
    if isinstance(e, N.Ref) and e.var.kind == "param":
        for p in sh.params:
            if p.var is e.var:
                if p.var.name in values:
                    return coerce(values[p.var.name], p.var.ty)
                got = fold(p.default) if p.default is not None else None
                return tuple(got) if isinstance(got, list) else got
        return None
    got = fold(e)
    return tuple(got) if isinstance(got, list) else got
