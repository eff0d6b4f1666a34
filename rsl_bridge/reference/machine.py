"""The reference evaluator: runs an IR shader over N shading points at once, in numpy.

Contract
- Input: an IR ``nodes.Shader`` (surface, displacement or imager), the rig's ``LightShader``
  list (``pipeline.light_shaders``), the RSL globals per point (``inputs``: ``P``,
  ``N``, ``Ng``, ``I``, ``E``, ``s``, ``t``, ``u``, ``v``, ``du``, ``dv``, ``dPdu``,
  ``dPdv``, ``Cs``, ``Os``, ``time``, and ``triangle`` for shadow rays; ``(N,)`` /
  ``(N, 3)`` arrays, uniform ones may be scalars / ``(3,)``), parameter overrides.
  An imager shader's inputs are its raster ``P``, ``Ci``, ``Oi`` and ``alpha`` per pixel
  (``imager.py``). Output (:func:`evaluate`): ``Ci`` and ``Oi`` as ``(N, 3)`` arrays
  (and ``P``, ``N`` for a displacement shader, ``alpha`` ``(N,)`` for an imager; see
  ``OUTPUTS``), finite, in the requested dtype.
- Semantics are those of the exact-mode OSL the writer emits (``osl/writer.py``): RSL
  globals (``I = P - E``, ``N``/``Ng`` in the surface's own orientation, ``Cs`` = the
  object colour (white), ``Os = 1``, ``Ci = 0``, ``Oi = 1``, ``time = 0.5`` as Cycles
  sets it for a still, uninitialised locals = 0), ``ambient()`` = the sum of the rig's
  ambient lights run once with ``Ps = P`` at the start, ``illuminance`` = a loop over
  the rig's non-ambient lights whose category matches (``ir.lights.reaching``), each
  light's IR run with ``Ps`` = the loop's position (``lighting.py``).
- Varying control flow runs with execution masks (``values.py``): ``if``, loops,
  ``break``/``continue`` (with levels), ``return`` and ``?:`` assign only the active
  lanes; uniform conditions take the branch without masking. User functions get a new
  frame; output parameters are written back to the caller's lvalues (by reference, as
  OSL does); a function sees the shader's variables it does not declare (RSL
  ``extern``). A ``for`` loop's step (``Loop.step`` or ``Loop.step_block``) runs after
  the body and after ``continue``.
- Runtime faults follow OSL: division by zero gives 0 (W5001), an array index or
  component out of range is clamped (W5003), built-ins clamp their domains (W5002);
  each warning carries the RSL line of the statement and is reported once per line.
  Everything runs under ``np.errstate(all="ignore")``; outputs are sanitised.
- What cannot run is reported as E5002 before anything runs (``analysis.py``); a loop
  that does not end within ``Options.max_iterations`` iterations is E5003.

- Derivatives (``Du``, ``Dv``, ``Deriv``, ``area``, ``calculatenormal``, two-value
  ``filterstep``): a shader that takes one runs on derivative lanes (``derivs.py``),
  seeded from the inputs ``DxP``, ``DyP``, ``Dxuvst``, ``Dyuvst`` (Cycles' screen
  derivatives of P and of u, v, s, t; zero when not given), in float64.

Non-goals: texture/shadow maps, ``trace``, message passing, co-shaders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..diagnostics import CompileError, Diagnostic, Reporter
from ..ir import nodes as N
from ..ir.lights import LightShader
from ..sema.types import Type
from . import analysis, chunks, derivs
from . import mathlib as ml
from .builtins_np import REFERENCE, apply_space, color_to_rgb, dot, sdiv
from .lanes import binary
from .lighting import LightingMixin
from .memo import Memo
from .spaces import SceneInfo
from .state import MISSING, Frame, LoopState
from .values import (
    Mask,
    Value,
    VaryingString,
    coerce,
    const,
    fl,
    fl_m,
    full,
    m_and,
    m_andnot,
    truth,
    where_mask,
    zero,
)

TRIPLE_GLOBALS = ("P", "N", "Ng", "I", "E", "dPdu", "dPdv", "Cs", "Os", "dPdtime")
FLOAT_GLOBALS = ("s", "t", "u", "v", "du", "dv", "time", "dtime", "alpha")
#: What an imager shader reads from the image (``imager.py``) besides its raster ``P``.
IMAGE_GLOBALS = ("Ci", "Oi")
#: The outputs of :func:`evaluate`, by shader kind (``Ci``, ``Oi`` for the others).
OUTPUTS: dict[str, tuple[str, ...]] = {"displacement": ("P", "N", "Ci", "Oi"),
                                       "imager": ("Ci", "Oi", "alpha")}
#: Values of globals the inputs do not give (the writer's GLOBAL_INIT; Cycles' time).
DEFAULTS: dict[str, Any] = {"Cs": (1.0, 1.0, 1.0), "Os": (1.0, 1.0, 1.0), "Ci": (0.0,) * 3,
                            "Oi": (1.0, 1.0, 1.0), "Ol": (1.0, 1.0, 1.0), "time": 0.5,
                            "ncomps": 3.0, "alpha": 1.0}


class EvalError(CompileError):
    """The shader cannot be evaluated; ``diagnostics`` says why (E5xxx)."""


@dataclass
class Options:
    """Evaluator settings: ``max_iterations`` per loop (E5003 beyond), ``cache_lights``:
    reuse a light's result for the same ``Ps`` within one run (diffuse() and specular()
    of one shader run each light once); ``light_derivatives``: False gives every value
    in a light shader's body a zero derivative, as a Cycles lamp's shader has in physical
    mode (docs/cycles.md, "Light shaders in physical mode": a cookie there is read
    unfiltered), where exact mode runs the light inside the surface's shader with the
    surface's ray differentials; ``chunk``: lanes per chunk of a run that ``chunks.py``
    splits, a run of more than twice as many (0: never split)."""

    max_iterations: int = 100_000
    cache_lights: bool = True
    light_derivatives: bool = True
    chunk: int = 16384


class Machine(LightingMixin):
    """One evaluation of one shader over ``n`` lanes (see the module docstring)."""

    def __init__(self, shader: N.Shader, lights: list[LightShader], n: int,
                 dtype: type = np.float64, scene: SceneInfo | None = None,
                 reporter: Reporter | None = None, options: Options | None = None,
                 shared: dict | None = None) -> None:
        self.sh = shader
        self.lights = list(lights)
        #: static facts about the shaders, shared by the machines of one chunked run
        self.shared = shared if shared is not None else {}
        if "groups" not in self.shared:
            self.shared["groups"] = derivs.GROUPS if derivs.needs_derivatives(
                [shader] + [u.shader for u in self.lights]) else 1
        self.groups = self.shared["groups"]
        self.n = int(n) * self.groups
        self.out_dtype = np.dtype(dtype).type
        self.dtype = np.float64 if self.groups > 1 else self.out_dtype
        self.uv_derivs: tuple = (0.0, 0.0, 0.0, 0.0)
        #: lanes whose outputs held inf or NaN before they were set to 0 (after a run)
        self.nonfinite = np.zeros(int(n), bool)
        self.spaces = scene or SceneInfo()
        self.rep = reporter if reporter is not None else Reporter()
        self.options = options or Options()
        self.shader_name = shader.name
        statics = self.shared.setdefault("static", {})
        if id(shader) not in statics:
            statics[id(shader)] = analysis.static_exprs(shader)
        self.static = statics[id(shader)]
        self.cache: dict[int, Value] = {}
        self.memo = Memo()  # pure functions of values (memo.py)
        self.g: dict[str, Value] = {}
        self.frame = Frame()
        self.top = self.frame
        self.shader_frame = self.top  # the shader's own parameters (lights' surface())
        self.mask: Mask = None
        self.stmt: N.Stmt | None = None
        self._warned: set[tuple] = set()
        self.array_masks: dict[int, Mask] = {}  # resizable array -> mask at its declaration
        self._ev = {cls: getattr(self, "e_" + cls.__name__) for cls in (
            N.Const, N.Ref, N.Convert, N.Unary, N.Binary, N.Select, N.Construct, N.SpaceTo,
            N.ColorFrom, N.Call, N.CallUser, N.Index, N.ArrayLit)}
        self._ex = {cls: getattr(self, "s_" + cls.__name__) for cls in (
            N.Block, N.Declare, N.Assign, N.Eval, N.If, N.Loop, N.Break, N.Continue, N.Return,
            N.Illuminance, N.Illuminate, N.Solar, N.Gather, N.RunLight)}
        self.init_lighting()

    # ----------------------------------------------------------------- running
    def check(self) -> None:
        """Report (E5002) and raise EvalError for what cannot be evaluated."""
        found = analysis.unsupported_constructs(self.sh)
        for u in self.lights:
            found += analysis.unsupported_constructs(u.shader, top=False)
        errors: list[Diagnostic] = []
        for construct, line, file in dict.fromkeys(found):
            d = self.rep.report("E5002", construct=construct)
            d.where = (file or self.sh.source or "<shader>", line or 1, 1)
            errors.append(d)
        if errors:
            raise EvalError(errors)

    def run(self, inputs: dict[str, Any], params: dict[str, Any] | None = None
            ) -> dict[str, np.ndarray]:
        """Evaluate the shader once; see :func:`evaluate`."""
        if not self.shared.get("checked"):
            self.check()
            self.shared["checked"] = True
        with np.errstate(all="ignore"):
            self.setup_globals(inputs)
            self.setup_params(params or {})
            self.ambient_P = self.g["P"]
            try:
                self.exec_block(self.sh.body, None)
            except VaryingString as exc:
                d = self.rep.report("E5002", construct=f"a string that differs between "
                                    f"shading points ({exc})")
                self.locate(d)
                raise EvalError([d]) from None
            return self.outputs()

    def outputs(self) -> dict[str, np.ndarray]:
        out = {}
        n = self.n // self.groups
        self.nonfinite = np.zeros(n, bool)
        for name in OUTPUTS.get(self.sh.kind, ("Ci", "Oi")):
            shape = (self.n,) if name == "alpha" else (self.n, 3)
            v = np.asarray(self.g.get(name, 0.0), dtype=self.dtype)
            v = np.ascontiguousarray(np.broadcast_to(v, shape)[:n].astype(self.out_dtype))
            ok = np.isfinite(v)
            lanes = ok if v.ndim == 1 else ok[:, 0] & ok[:, 1] & ok[:, 2]
            if not lanes.all():  # values.finite(), in place on the new array
                if v.ndim == 2:
                    self.nonfinite |= ~lanes
                np.copyto(v, 0.0, where=~ok)
            out[name] = v
        return out

    def setup_globals(self, inputs: dict[str, Any]) -> None:
        if self.groups > 1:
            n = self.n // self.groups
            self.uv_derivs = derivs.uv_seeds(inputs, n)
            inputs = derivs.seed_inputs(inputs, n)
        g = self.g
        d = self.dtype
        for name, value in DEFAULTS.items():
            g[name] = const(value, _T3 if isinstance(value, tuple) else _TF, d)
        g["E"] = np.asarray(self.spaces.eye, d)
        for name in TRIPLE_GLOBALS + FLOAT_GLOBALS + IMAGE_GLOBALS:
            if name in inputs and inputs[name] is not None:
                g[name] = coerce(inputs[name], _TF if name in FLOAT_GLOBALS else _T3, self.n, d)
        for name in TRIPLE_GLOBALS:
            g.setdefault(name, np.zeros(3, d))
        for name in FLOAT_GLOBALS:
            g.setdefault(name, 0.0)
        if inputs.get("I") is None:
            g["I"] = g["P"] - g["E"]
        self.eye = g["E"]
        tri = inputs.get("triangle")
        self.triangles = None if tri is None else np.asarray(tri).reshape(-1)

    def setup_params(self, params: dict[str, Any]) -> None:
        names = {p.var.name for p in self.sh.params}
        unknown = sorted(set(params) - names)
        if unknown:
            raise ValueError(f"shader '{self.sh.name}' has no parameter "
                             f"{', '.join(repr(u) for u in unknown)} (it has "
                             f"{', '.join(sorted(names)) or 'none'})")
        if self.groups > 1:
            params = derivs.seed_inputs(params, self.n // self.groups)
        for p in self.sh.params:
            var = p.var
            self.mask, self.stmt = None, N.Stmt(p.line, self.sh.source)
            if var.name in params:
                try:
                    value = coerce(params[var.name], var.ty, self.n, self.dtype)
                except ValueError as exc:
                    raise ValueError(f"parameter '{var.name}' of '{self.sh.name}': {exc}") \
                        from None
                value = self.param_space(p.default, value)
            elif p.default is not None:
                value = self.eval(p.default)
            else:
                value = zero(var.ty, self.dtype)
            self.top.locals[id(var)] = value

    def param_space(self, default: N.Expr | None, value: Value) -> Value:
        """A given value of a parameter whose default names a space is in that space, as
        the writer's socket fixups treat it (``point "shader" (...)`` defaults)."""
        if isinstance(default, N.SpaceTo) and isinstance(default.space, N.Const):
            return self.cast(apply_space(self, default.ty.base, default.space.value,
                                         "current", value))
        if isinstance(default, N.ColorFrom) and isinstance(default.space, N.Const):
            return self.cast(color_to_rgb(default.space.value, value))
        return value

    # ----------------------------------------------------------------- diagnostics
    def locate(self, d: Diagnostic) -> None:
        st = self.stmt
        if st is not None:
            d.where = (st.file or self.sh.source or "<shader>", st.line or 1, 1)

    def warn(self, code: str, **args: Any) -> None:
        """A runtime warning at the current statement, once per (code, line, args)."""
        st = self.stmt
        key = (code, st.file if st else "", st.line if st else 0, tuple(sorted(args.items())))
        if key in self._warned:
            return
        self._warned.add(key)
        self.locate(self.rep.report(code, **args))

    # ----------------------------------------------------------------- values
    def cast(self, v: Value) -> Value:
        if isinstance(v, np.ndarray):
            if v.dtype.kind == "b":
                return v.astype(self.dtype)
            if v.ndim == 0:
                return float(v)
            return v if v.dtype == self.dtype else v.astype(self.dtype)
        if isinstance(v, np.floating | np.integer | np.bool_ | bool | int):
            return float(v)
        return v

    def tri(self, v: Value) -> np.ndarray:
        """A float as a triple of the machine's dtype."""
        if isinstance(v, np.ndarray) and v.ndim == 1:
            return np.repeat(v[:, None], 3, axis=1)
        return np.full(3, float(v), self.dtype)

    def global_value(self, name: str) -> Value:
        v = self.g.get(name, MISSING)
        return np.zeros(3, self.dtype) if v is MISSING else v

    def next_seq(self) -> Value:
        """random()'s call counter: ``seq += 1`` on the active lanes (the prelude)."""
        seq = self.g.get("rsl_seq", 0.0)
        new = seq + 1.0
        if self.mask is not None:
            new = where_mask(self.mask, new, seq, _TF, self.dtype)
        self.g["rsl_seq"] = new
        return new

    # ----------------------------------------------------------------- expressions
    def eval(self, e: N.Expr) -> Value:
        key = id(e)
        if key in self.static:
            cache = self.cache
            v = cache.get(key, MISSING)
            if v is MISSING:
                v = cache[key] = self._ev[e.__class__](e)
            return v
        return self._ev[e.__class__](e)

    def e_Const(self, e: N.Const) -> Value:
        return const(e.value, e.ty, self.dtype)

    def e_Ref(self, e: N.Ref) -> Value:
        var = e.var
        if var.kind == "global":
            v = self.g.get(var.name, MISSING)
        else:
            v = self.frame.locals.get(id(var), MISSING)
            if v is MISSING:
                v = self.top.locals.get(id(var), MISSING)
        return zero(var.ty, self.dtype) if v is MISSING else v

    def e_Convert(self, e: N.Convert) -> Value:
        v = self.eval(e.value)
        src, dst = e.value.ty, e.ty
        if src.is_float and dst.is_triple:
            return self.tri(v)
        if src.is_float and dst.base == "matrix":
            return fl_m(v) * np.eye(4, dtype=self.dtype)
        return v

    def e_Unary(self, e: N.Unary) -> Value:
        v = self.eval(e.value)
        if e.op == "!":
            t = truth(v)
            return (~t).astype(self.dtype) if isinstance(t, np.ndarray) else float(not t)
        return -v

    def e_Binary(self, e: N.Binary) -> Value:
        op = e.op
        if op in ("&&", "||"):
            return self.logic(e)
        left, right = _unconverted(e) if op in _ARITH else (e.left, e.right)
        a, b = self.eval(left), self.eval(right)
        lt, rt = left.ty, right.ty
        if op == ".":
            return dot(a, b)
        if op == "^":
            return np.cross(a, b)
        if op in ("==", "!="):
            return self.equal(a, b, lt, op == "!=")
        if op in ("<", ">", "<=", ">="):
            r = {"<": np.less, ">": np.greater, "<=": np.less_equal,
                 ">=": np.greater_equal}[op](a, b)
            return r.astype(self.dtype) if isinstance(r, np.ndarray) else float(r)
        mat = lt.base == "matrix" or rt.base == "matrix"
        if mat:
            a, b = (fl_m(a) if lt.is_float else a), (fl_m(b) if rt.is_float else b)
        else:
            a, b = (fl(a) if lt.is_float and rt.is_triple else a), \
                   (fl(b) if rt.is_float and lt.is_triple else b)
        if op in _ARITH:
            if lt.base == rt.base == "matrix":
                return np.matmul(a, b) if op == "*" else _ARITH[op](a, b)
            return binary(_ARITH[op], a, b)
        if rt.base == "matrix":  # m1 / m2 = m1 * inverse(m2)
            left = a if lt.base == "matrix" else a * np.eye(4, dtype=self.dtype)
            return self.cast(ml.mdiv(left, b))
        return self.divide(a, b)

    def divide(self, a: Value, b: Value) -> Value:
        zero_b = b == 0
        if isinstance(zero_b, np.ndarray) and zero_b.ndim >= 1:
            lanes = zero_b if zero_b.ndim == 1 else zero_b.any(axis=tuple(range(1, zero_b.ndim)))
            if lanes.shape == (self.n,) and (lanes if self.mask is None else
                                             lanes & self.mask).any():
                self.warn("W5001")
            elif lanes.shape != (self.n,) and lanes.any():
                self.warn("W5001")
        elif bool(np.any(zero_b)):
            self.warn("W5001")
        return self.cast(sdiv(a, b))

    def equal(self, a: Value, b: Value, ty: Any, negate: bool) -> Value:
        if isinstance(a, str) or isinstance(b, str):
            return float((a == b) != negate)
        eq = np.equal(a, b)
        if ty.is_triple:
            eq = eq.all(axis=-1)
        elif ty.base == "matrix":
            eq = eq.all(axis=(-2, -1))
        if negate:
            eq = ~eq
        return eq.astype(self.dtype) if isinstance(eq, np.ndarray) and eq.ndim else float(eq)

    def logic(self, e: N.Binary) -> Value:
        """``&&`` / ``||`` with per-lane short-circuit (the right side runs only where
        the left does not decide)."""
        a = truth(self.eval(e.left))
        want = e.op == "&&"
        if not isinstance(a, np.ndarray):
            if a != want:
                return float(a)
            b = truth(self.eval(e.right))
            return b.astype(self.dtype) if isinstance(b, np.ndarray) else float(b)
        saved = self.mask
        need = a if want else ~a
        sub = m_and(saved, need)
        if sub is not None and not sub.any():
            return a.astype(self.dtype)
        self.mask = sub
        try:
            b = truth(self.eval(e.right))
        finally:
            self.mask = saved
        r = (a & b) if want else (a | b)
        return r.astype(self.dtype) if isinstance(r, np.ndarray) else float(r)

    def e_Select(self, e: N.Select) -> Value:
        c = truth(self.eval(e.cond))
        if not isinstance(c, np.ndarray):
            return self.eval(e.then if c else e.other)
        if c.all():
            return self.eval(e.then)
        if not c.any():
            return self.eval(e.other)
        saved = self.mask
        try:
            self.mask = m_and(saved, c)
            a = self.eval(e.then)
            self.mask = m_and(saved, ~c)
            b = self.eval(e.other)
        finally:
            self.mask = saved
        return where_mask(c, a, b, e.ty, self.dtype)

    def e_Construct(self, e: N.Construct) -> Value:
        items = [self.eval(i) for i in e.items]
        if not any(isinstance(x, np.ndarray) and x.ndim for x in items):
            arr = np.array([float(x) for x in items], dtype=self.dtype)
            return arr.reshape(4, 4) if arr.size == 16 else arr
        arr = np.empty((self.n, len(items)), self.dtype)
        for i, x in enumerate(items):
            arr[:, i] = x
        return arr.reshape(self.n, 4, 4) if len(items) == 16 else arr

    def e_SpaceTo(self, e: N.SpaceTo) -> Value:
        space = self.eval(e.space)
        return self.cast(apply_space(self, e.ty.base, space, "current", self.eval(e.value)))

    def e_ColorFrom(self, e: N.ColorFrom) -> Value:
        return self.cast(color_to_rgb(self.eval(e.space), self.eval(e.value)))

    def e_ArrayLit(self, e: N.ArrayLit) -> Value:
        return [self.eval(i) for i in e.items]

    def e_Call(self, e: N.Call) -> Value:
        args = [self.eval(a) for a in e.args]
        fn = REFERENCE[e.name].kernel
        assert fn is not None, e.name  # check() rejected the call before anything ran
        return self.cast(fn(self, e, args))

    def e_CallUser(self, e: N.CallUser) -> Value:
        fn = e.func
        mask, stmt, caller = self.mask, self.stmt, self.frame
        values = [self.eval(a) for a in e.args]
        frame = Frame(fn.ret)
        for p, v in zip(fn.params, values, strict=False):
            frame.locals[id(p)] = v
        self.frame = frame
        try:
            self.exec_block(fn.body, mask)
        finally:
            self.frame, self.mask, self.stmt = caller, mask, stmt
        for p, a in zip(fn.params, e.args, strict=False):
            if p.output:
                self.store(a, frame.locals.get(id(p), zero(p.ty, self.dtype)), mask)
        if frame.retval is MISSING:
            return None if fn.ret.base == "void" else zero(fn.ret, self.dtype)
        return frame.retval

    def e_Index(self, e: N.Index) -> Value:
        base = self.eval(e.base)
        bt = e.base.ty
        count = len(base) if bt.is_array else 3
        k = self.index_of(self.eval(e.index), count, e.base)
        if bt.is_array:
            if isinstance(k, int):
                return base[k]
            el = bt.element
            shape = (self.n, 3) if el.is_triple else (self.n, 4, 4) if el.base == "matrix" \
                else (self.n,)
            stack = np.stack([np.broadcast_to(np.asarray(x, self.dtype), shape) for x in base])
            idx = k.reshape((1, self.n) + (1,) * (len(shape) - 1))
            return np.take_along_axis(stack, idx, axis=0)[0]
        if isinstance(k, int):
            return float(base[k]) if base.ndim == 1 else base[:, k]
        full_base = np.broadcast_to(base, (self.n, 3))
        return np.take_along_axis(full_base, k[:, None], axis=1)[:, 0]

    def index_of(self, idx: Value, count: int, base: N.Expr) -> Any:
        """A float index as int (uniform) or int array, truncated and clamped (W5003)."""
        if isinstance(idx, np.ndarray) and idx.ndim:
            k = np.trunc(idx)
            bad = (k < 0) | (k >= count)
            if (bad if self.mask is None else bad & self.mask).any():
                first = float(k[bad if self.mask is None else bad & self.mask][0])
                self.warn("W5003", index=int(first), name=_root_name(base), length=count)
            return np.clip(k, 0, count - 1).astype(np.int64)
        k = int(math.trunc(float(idx)))
        if not 0 <= k < count:
            self.warn("W5003", index=k, name=_root_name(base), length=count)
            k = min(max(k, 0), count - 1)
        return k

    # ----------------------------------------------------------------- stores
    def store(self, target: N.Expr, value: Value, mask: Any = MISSING) -> None:
        """``target = value`` on the active lanes (``target``: Ref or Index chain)."""
        if mask is MISSING:
            mask = self.mask
        if isinstance(target, N.Ref):
            self.set_var(target.var, value, mask)
            return
        if not isinstance(target, N.Index):
            return  # not an lvalue (the type checker rejects these)
        old = self.eval(target.base)
        new = self.set_index(target.base, old, self.eval(target.index), value, mask)
        self.store(target.base, new, None)

    def set_var(self, var: N.Var, value: Value, mask: Mask) -> None:
        if var.kind == "global":
            table: dict = self.g
            key: Any = var.name
        else:
            key = id(var)
            table = self.frame.locals
            if key not in table and key in self.top.locals:
                table = self.top.locals
        if mask is not None:
            old = table.get(key, MISSING)
            if old is MISSING:
                old = zero(var.ty, self.dtype)
            value = where_mask(mask, value, old, var.ty, self.dtype)
        table[key] = value

    def set_index(self, base: N.Expr, old: Value, idx: Value, value: Value, mask: Mask) -> Value:
        bt = base.ty
        count = len(old) if bt.is_array else 3
        k = self.index_of(idx, count, base)
        if bt.is_array:
            new = list(old)
            if isinstance(k, int):
                new[k] = where_mask(mask, value, old[k], bt.element, self.dtype)
                return new
            for j in range(count):
                sel = k == j if mask is None else (k == j) & mask
                if sel.any():
                    new[j] = where_mask(sel, value, old[j], bt.element, self.dtype)
            return new
        updated = self.cast(ml.setcomp(old, k, value))
        return where_mask(mask, updated, old, bt, self.dtype)

    # ----------------------------------------------------------------- statements
    def restrict(self, base: Mask) -> Mask:
        """``base`` without the lanes that returned, broke or continued."""
        f = self.frame
        off = f.ret
        for lp in f.loops:
            for m in (lp.brk, lp.cont):
                if m is not None:
                    off = m if off is None else off | m
        return m_andnot(base, off, self.n)

    def exec_block(self, b: N.Block, mask: Mask) -> None:
        f = self.frame
        ver = f.version
        act = mask
        ex = self._ex
        for s in b.stmts:
            if f.version != ver:
                ver = f.version
                act = self.restrict(mask)
                if act is not None and not act.any():
                    return
            ex[s.__class__](s, act)

    def s_Block(self, s: N.Block, act: Mask) -> None:
        self.exec_block(s, act)

    def s_Declare(self, s: N.Declare, act: Mask) -> None:
        self.mask, self.stmt = act, s
        var = s.var
        value = self.eval(s.init) if s.init is not None else zero(var.ty, self.dtype)
        if var.ty.array == 0:  # a resizable array: the lanes that hold it (arrays.py)
            self.array_masks[id(var)] = act
        table = self.frame.locals
        key = id(var)
        if act is not None and key in table:
            value = where_mask(act, value, table[key], var.ty, self.dtype)
        table[key] = value

    def s_Assign(self, s: N.Assign, act: Mask) -> None:
        self.mask, self.stmt = act, s
        self.store(s.target, self.eval(s.value), act)

    def s_Eval(self, s: N.Eval, act: Mask) -> None:
        self.mask, self.stmt = act, s
        self.eval(s.expr)

    def s_If(self, s: N.If, act: Mask) -> None:
        self.mask, self.stmt = act, s
        c = truth(self.eval(s.cond))
        if not isinstance(c, np.ndarray):
            if c:
                self.exec_block(s.then, act)
            elif s.other is not None:
                self.exec_block(s.other, act)
            return
        then_mask = m_and(act, c)
        if then_mask is None or then_mask.any():
            self.exec_block(s.then, then_mask)
        if s.other is not None:
            other_mask = m_and(act, ~c)
            if other_mask is None or other_mask.any():
                self.exec_block(s.other, other_mask)

    def s_Loop(self, s: N.Loop, act: Mask) -> None:
        f = self.frame
        loop = LoopState()
        f.loops.append(loop)
        f.version += 1
        step_block: N.Block | None = getattr(s, "step_block", None)
        alive = act
        count = 0
        try:
            while True:
                cur = self.restrict(alive)
                if cur is not None and not cur.any():
                    break
                if s.cond is not None:
                    self.mask, self.stmt = cur, s
                    c = truth(self.eval(s.cond))
                    if not isinstance(c, np.ndarray):
                        if not c:
                            break
                    else:
                        alive, cur = m_and(alive, c), m_and(cur, c)
                        if cur is not None and not cur.any():
                            break
                self.exec_block(s.body, cur)
                if loop.cont is not None:
                    loop.cont = None
                    f.version += 1
                cur = self.restrict(alive)
                if cur is None or cur.any():
                    if step_block is not None:
                        self.exec_block(step_block, cur)
                    elif s.step is not None:
                        self.mask, self.stmt = cur, s
                        self.eval(s.step)
                count += 1
                if count >= self.options.max_iterations:
                    self.stmt = s
                    d = self.rep.report("E5003", count=count)
                    self.locate(d)
                    raise EvalError([d])
        finally:
            f.loops.pop()
            f.version += 1

    def s_Gather(self, s: N.Gather, act: Mask) -> None:
        from . import tracing  # ray tracing against the scene mesh

        tracing.run_gather(self, s, act)

    def s_Break(self, s: N.Break, act: Mask) -> None:
        loops = self.frame.loops
        done = full(act, self.n)
        for lp in loops[-min(s.level, len(loops)):] if loops else []:
            lp.brk = done if lp.brk is None else lp.brk | done
        self.frame.version += 1

    def s_Continue(self, s: N.Continue, act: Mask) -> None:
        loops = self.frame.loops
        if not loops:
            return
        level = min(s.level, len(loops))
        done = full(act, self.n)
        for lp in loops[len(loops) - level + 1:]:
            lp.brk = done if lp.brk is None else lp.brk | done
        target = loops[len(loops) - level]
        target.cont = done if target.cont is None else target.cont | done
        self.frame.version += 1

    def s_Return(self, s: N.Return, act: Mask) -> None:
        self.mask, self.stmt = act, s
        f = self.frame
        if s.value is not None:
            value = self.eval(s.value)
            if act is None:
                f.retval = value
            else:
                old = zero(f.ret_ty, self.dtype) if f.retval is MISSING else f.retval
                f.retval = where_mask(act, value, old, f.ret_ty, self.dtype)
        done = full(act, self.n)
        f.ret = done if f.ret is None else f.ret | done
        f.version += 1


_TF = Type("float")
_ARITH = {"+": np.add, "-": np.subtract, "*": np.multiply}
_T3 = Type("color")


def _float_to_triple(e: N.Expr) -> bool:
    return isinstance(e, N.Convert) and e.value.ty.is_float and e.ty.is_triple


def _unconverted(e: N.Binary) -> tuple[N.Expr, N.Expr]:
    """The operands of ``+``, ``-``, ``*`` with a float promoted to a triple (``Convert``)
    taken as the float itself when the other operand is a triple: a float lined up with
    a triple gives the same values as its three equal components, without the copy."""
    left, right = e.left, e.right
    if _float_to_triple(left) and right.ty.is_triple and not _float_to_triple(right):
        return left.value, right
    if _float_to_triple(right) and left.ty.is_triple and not _float_to_triple(left):
        return left, right.value
    return left, right


def _root_name(e: N.Expr) -> str:
    while isinstance(e, N.Index):
        e = e.base
    return e.var.name if isinstance(e, N.Ref) else "<value>"


def evaluate(shader_ir: N.Shader, lights: list[LightShader], inputs: dict[str, Any],
             dtype: type = np.float64, params: dict[str, Any] | None = None, *,
             scene: SceneInfo | None = None, reporter: Reporter | None = None,
             options: Options | None = None,
             nonfinite: list | None = None) -> dict[str, np.ndarray]:
    """Run ``shader_ir`` at every point of ``inputs`` under ``lights``.

    ``inputs``: RSL globals as flat per-point arrays (``(N,)`` floats, ``(N, 3)``
    triples; see the module docstring), e.g. from ``images.flatten``. ``params``:
    parameter values by RSL name (a parameter whose default is ``point "shader" (...)``
    takes its value in that space, as the Blender socket does). ``scene``: camera, image
    size and geometry for the camera/screen/raster/NDC spaces and shadow rays.
    Returns ``{"Ci", "Oi"}`` (``(N, 3)``; plus ``"P"``, ``"N"`` for a displacement
    shader, ``"alpha"`` ``(N,)`` for an imager). Raises EvalError (diagnostics E5xxx) when the shader cannot run; warnings go
    to ``reporter``. Raises ValueError for inputs or params of the wrong shape or name.
    ``nonfinite``: a list that gets the ``(N,)`` mask of the points whose outputs held
    inf or NaN (set to 0 in the result), e.g. float32 overflow. A large run goes in
    chunks of ``options.chunk`` points where that gives the same result (``chunks.py``).
    """
    n = _lane_count(inputs)
    split = chunks.evaluate_chunked(Machine, shader_ir, lights, inputs, n, dtype, params,
                                    scene, options or Options())
    if split is not None:
        out, bad = split
    else:
        m = Machine(shader_ir, lights, n, dtype, scene, reporter, options)
        out, bad = m.run(inputs, params), m.nonfinite
    if nonfinite is not None:
        nonfinite.append(bad)
    return out


def _lane_count(inputs: dict[str, Any]) -> int:
    for name in ("P", "N", "Ng", "I", "s", "t", "u", "v"):
        v = inputs.get(name)
        if isinstance(v, np.ndarray) and v.ndim >= 1:
            if name in TRIPLE_GLOBALS and (v.ndim != 2 or v.shape[1] != 3):
                raise ValueError(f"input '{name}' must have shape (N, 3), not {v.shape}")
            return int(v.shape[0])
    return 1
