"""Lighting in the reference evaluator: illuminance loops, light shaders, ambient(), shadows.

Contract (what ``osl/writer.py`` emits in exact mode, step for step)
- ``illuminance([category,] position [, axis, angle]) body`` is a loop over the rig's
  lights that are not ambient (a light shader without ``illuminate``/``solar``) and whose
  ``__category`` matches (``ir.lights.reaching``). For each light: its IR runs with
  ``Ps`` = ``position``, ``L = 0``, ``Cl = 0``, its parameters = the rig's values and
  every other global 0 (``E`` = the eye); ``illuminate(pos[, axis, angle])`` sets
  ``L = Ps - pos`` and, where ``rsl_incone(L, axis, angle)`` holds, runs its body and
  marks the lane lit; ``solar(axis, angle)`` sets ``L = axis`` (the angle is not used,
  as in the writer) and marks it lit. At the surface, on the lit lanes: ``L = -L``;
  a light with ``casts_shadows`` multiplies ``Cl`` by 1 or 0 from a shadow ray toward
  it (up to ``length(L)``, unbounded for solar lights) cast against the scene geometry
  (``SceneInfo.mesh``; the ray skips the triangle it starts on, as Cycles' ``trace``
  skips its own primitive); then the illuminance cone test ``rsl_incone(L, axis,
  angle)`` (the prelude's ``rsl_incone``), then the body, with ``L``, ``Cl`` (and ``Ol`` =
  1) set. ``break``/``continue`` in the body act on this light loop.
- A sampled light (``ir.lights``: ``arealight``) is visited ``sample_count`` times in
  turn, its ``__sample`` = 0, 1, ...: each visit is one stratified point of the light,
  with its own shadow ray (the writer's loop over (light, point) pairs).
- ``lightsource("name", var)`` sets ``var`` to the current light's parameter when its
  shader has one (and returns 1; else 0 and ``var`` is unchanged).
- ``ambient()`` = the sum of ``Cl`` of the rig's ambient lights, run once with ``Ps`` =
  the shader's ``P`` at its start (0 inside a light shader).
- A light's result is cached per ``(light, Ps)`` for one run when the light does not
  call ``random()`` (``Options.cache_lights``): ``diffuse()`` and ``specular()`` of one
  shader then run each light once.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..ir import nodes as N
from ..ir.lights import SAMPLE_PARAM, LightShader, reaching, sample_count
from ..sema.types import Type
from . import analysis
from .builtins_np import dot, length, normalize
from .lanes import binary
from .state import Frame, LoopState
from .values import Mask, Value, coerce, fl, full, m_and, where_mask

_CHUNK = 1 << 21  # ray x triangle pairs per shadow-ray batch


def incone(L: Value, axis: Value, angle: Value) -> Any:
    """The writer's ``rsl_incone``: 1 if ``angle >= PI``; 0 if ``|L| |axis| <= 0``; else
    ``L . axis >= cos(angle) |L| |axis| - 1e-6 |L| |axis|``. A bool or bool array."""
    if not isinstance(angle, np.ndarray) and angle >= math.pi:
        return True
    ln = length(L) * length(axis)
    ok = dot(L, axis) >= (np.cos(angle) - 1e-6) * ln
    ok = ok & (ln > 0)
    if isinstance(angle, np.ndarray):
        ok = ok | (angle >= math.pi)
    return ok


def _and(a: Mask, b: Any, n: int) -> Mask:
    """Mask ``a`` (None = all) and a condition (bool, bool array or mask)."""
    if isinstance(b, np.bool_):
        b = bool(b)
    if b is None or b is True:
        return a
    if b is False:
        return np.zeros(n, bool)
    return m_and(a, b)


def _none(m: Mask) -> bool:
    return m is not None and not m.any()


class LightingMixin:
    """The lighting half of ``machine.Machine`` (it provides eval, exec_block, ...)."""

    def init_lighting(self) -> None:
        self.current_light: LightShader | None = None
        self.in_light = False
        self.lit: Mask = None
        self.ambient_P: Value = None
        self._ambient: Value = None
        self.triangles: np.ndarray | None = None
        self.eye: Value = np.asarray(self.spaces.eye, self.dtype)
        self._light_cache: dict[tuple[int, int, int], tuple] = {}
        self._light_static: dict[int, set[int]] = self.shared.setdefault("light_static", {})
        self._light_caches: dict[tuple[int, int], dict[int, Value]] = {}
        self._light_pure: dict[int, bool] = self.shared.setdefault("light_pure", {})
        self._light_values: dict[int, dict[str, Value]] = {}
        self._shadow_warned: set[int] = set()
        self.emitting: str | None = None  # inside a light's "illuminate" or "solar"

    # ----------------------------------------------------------------- light shaders
    def light_values(self, u: LightShader) -> dict[str, Value]:
        got = self._light_values.get(u.index)
        if got is None:
            got = {}
            for p in u.shader.params:
                got[p.var.name] = coerce(u.values[p.var.name], p.var.ty, self.n, self.dtype)
            self._light_values[u.index] = got
        return got

    def run_light(self, u: LightShader, ps: Value, mask: Mask, sample: int = 0
                  ) -> tuple[Mask, Value, Value]:
        """(lit lanes, L from the light to Ps, Cl) of light ``u`` (its point ``sample``
        when it is sampled) at ``ps``."""
        sid = id(u.shader)
        if sid not in self._light_static:
            self._light_static[sid] = analysis.static_exprs(u.shader)
            self._light_pure[sid] = not analysis.calls_random(u.shader)
        cacheable = self.options.cache_lights and self._light_pure[sid]
        key = (u.index, sample, id(ps))
        if cacheable:
            hit = self._light_cache.get(key)
            if hit is not None and hit[0] is ps:
                return hit[1], hit[2], hit[3]
            mask = None
        saved = (self.g, self.frame, self.top, self.mask, self.stmt, self.static, self.cache,
                 self.lit, self.in_light, self.current_light)
        d = self.dtype
        self.g = {"Ps": ps, "L": np.zeros(3, d), "Cl": np.zeros(3, d), "Ol": np.ones(3, d),
                  "E": self.eye}
        frame = Frame()
        values = self.light_values(u)
        for p in u.shader.params:
            frame.locals[id(p.var)] = (float(sample) if p.var.name == SAMPLE_PARAM
                                       else values[p.var.name])
        self.frame = self.top = frame
        self.static = self._light_static[sid]
        self.cache = self._light_caches.setdefault((u.index, sample), {})
        self.lit = np.zeros(self.n, bool)
        self.in_light, self.current_light = True, None
        try:
            self.exec_block(u.shader.body, mask)
            result = (self.lit, self.g["L"], self.g["Cl"])
        finally:
            (self.g, self.frame, self.top, self.mask, self.stmt, self.static, self.cache,
             self.lit, self.in_light, self.current_light) = saved
        if cacheable:
            self._light_cache[key] = (ps, *result)
        return result

    def s_Illuminate(self, s: N.Illuminate, act: Mask) -> None:
        self.mask, self.stmt = act, s
        pos = self.eval(s.position)
        L = binary(np.subtract, self.g["Ps"], pos)
        self.g["L"] = L if act is None else where_mask(act, L, self.g["L"], _T3, self.dtype)
        cond: Any = True
        if s.axis is not None:
            angle = self.eval(s.angle) if s.angle is not None else math.pi
            cond = incone(L, self.eval(s.axis), angle)
        body = _and(act, cond, self.n)
        if _none(body):
            return
        self.emitting = "illuminate"
        try:
            self.exec_block(s.body, body)
        finally:
            self.emitting = None
        self.mark_lit(body)

    def s_Solar(self, s: N.Solar, act: Mask) -> None:
        self.mask, self.stmt = act, s
        axis = self.eval(s.axis)
        self.g["L"] = axis if act is None else where_mask(act, axis, self.g["L"], _T3,
                                                          self.dtype)
        self.emitting = "solar"
        try:
            self.exec_block(s.body, act)
        finally:
            self.emitting = None
        self.mark_lit(act)

    def mark_lit(self, body: Mask) -> None:
        """``rsl_lit = 1`` after the body, on the lanes that did not ``return``."""
        done = self.restrict(body)
        if done is None:
            self.lit = None
        elif self.lit is not None:
            self.lit = self.lit | done

    # ----------------------------------------------------------------- illuminance
    def s_Illuminance(self, s: N.Illuminance, act: Mask) -> None:
        self.mask, self.stmt = act, s
        reach = reaching(s, self.lights)
        if not reach:
            return
        pos = self.eval(s.position)
        axis = self.eval(s.axis) if s.axis is not None else None
        angle = (self.eval(s.angle) if s.angle is not None else math.pi) if axis is not None \
            else math.pi
        f = self.frame
        loop = LoopState()
        f.loops.append(loop)
        f.version += 1
        saved = (self.g.get("L"), self.g.get("Cl"), self.current_light)
        try:
            for u, j in [(v, j) for v in reach for j in range(sample_count(v))]:
                cur = self.restrict(act)
                if _none(cur):
                    break
                lit, L, Cl = self.run_light(u, pos, cur, j)
                self.mask, self.stmt = cur, s
                m = _and(cur, lit, self.n)
                if _none(m):
                    continue
                L = self.memo.get("negative", np.negative, L)
                if u.light.casts_shadows:
                    Cl = Cl * fl(self.unshadowed(u, pos, L, m))
                if axis is not None:
                    m = _and(m, self.memo.get("incone", incone, L, axis, angle), self.n)
                    if _none(m):
                        continue
                self.g["L"], self.g["Cl"], self.current_light = L, Cl, u
                self.exec_block(s.body, m)
                if loop.cont is not None:
                    loop.cont = None
                    f.version += 1
        finally:
            f.loops.pop()
            f.version += 1
            L0, Cl0, self.current_light = saved
            for name, v in (("L", L0), ("Cl", Cl0)):
                if v is None:
                    self.g.pop(name, None)
                else:
                    self.g[name] = v

    def s_RunLight(self, s: N.RunLight, act: Mask) -> None:
        """A light handle's ``light(L, Cl)`` (``ir/nodes.py``): the light run at ``P``
        as an illuminance loop at ``P`` runs it (shadow ray included); ``L`` toward the
        light and ``Cl`` where it lights ``P``, else 0 (an ambient light: ``Cl``, L 0)."""
        self.mask, self.stmt = act, s
        u = next((v for v in self.lights if v.light.name == s.light), None)
        zero = np.zeros(3, self.dtype)
        L: Value = zero
        Cl: Value = zero
        if u is not None:
            pos = self.g["P"]
            lit, L, Cl = self.run_light(u, pos, act)
            self.mask, self.stmt = act, s
            if u.ambient:
                L = zero
            else:
                m = _and(act, lit, self.n)
                L = -L
                if u.light.casts_shadows and not _none(m):
                    Cl = Cl * fl(self.unshadowed(u, pos, L, m))
                lanes = full(lit, self.n)
                L = where_mask(lanes, L, zero, _T3, self.dtype)
                Cl = where_mask(lanes, Cl, zero, _T3, self.dtype)
        self.store(s.L, L)
        self.store(s.Cl, Cl)

    def lightsource(self, name: Any, target: N.Expr) -> float:
        u = self.current_light
        if u is None or not isinstance(name, str) or name not in u.values:
            return 0.0
        pty = next(p.var.ty for p in u.shader.params if p.var.name == name)
        value = self.light_values(u)[name]
        want = target.ty
        if pty != want:
            if pty.is_float and want.is_triple:
                value = self.tri(value)
            elif not (pty.is_pointlike and want.is_pointlike):
                return 0.0
        self.store(target, value)
        return 1.0

    def ambient(self) -> Value:
        if self.in_light:
            return np.zeros(3, self.dtype)
        if self._ambient is None:
            total: Value = np.zeros(3, self.dtype)
            for u in self.lights:
                if u.ambient:
                    _lit, _L, Cl = self.run_light(u, self.ambient_P, None)
                    total = total + Cl
            self._ambient = total
        return self._ambient

    # ----------------------------------------------------------------- shadows
    def unshadowed(self, u: LightShader, ps: Value, L: Value, mask: Mask) -> Value:
        """1 where nothing blocks ``ps`` -> light (the writer's rsl_unshadowed), else 0."""
        mesh = self.spaces.mesh
        if mesh is None:
            if u.index not in self._shadow_warned:
                self._shadow_warned.add(u.index)
                self.warn("W5005", light=u.light.name)
            return 1.0
        lanes = np.nonzero(full(mask, self.n))[0]
        origins = np.broadcast_to(np.asarray(ps, np.float64), (self.n, 3))[lanes]
        dirs = np.broadcast_to(np.asarray(L, np.float64), (self.n, 3))[lanes]
        maxd = np.full(len(lanes), np.inf) if u.solar else np.linalg.norm(dirs, axis=1)
        own = (np.full(len(lanes), -1) if self.triangles is None
               else self.triangles[lanes])
        out = np.ones(self.n, self.dtype)
        out[lanes[occluded(origins, normalize(dirs), maxd, own, mesh)]] = 0.0
        return out

    def occlusion(self, p: Value, n: Value, samples: float, maxdist: float) -> Value:
        """PRMan's occlusion(): the fraction of the k x k stratified hemisphere rays
        (k = ceil(sqrt(samples))) that hit the scene mesh within ``maxdist`` (0: no limit).
        No geometry: W5005 once, and 0."""
        mesh = self.spaces.mesh
        if mesh is None:
            self.warn("W5005", light="(occlusion())")
            return 0.0
        k = max(1, math.ceil(math.sqrt(max(float(samples), 0.0))))
        nl = self.n
        lanes = np.nonzero(full(self.mask, nl))[0]
        P = np.broadcast_to(np.asarray(p, np.float64), (nl, 3))[lanes]
        Nn = normalize(np.broadcast_to(np.asarray(n, np.float64), (nl, 3))[lanes])
        own = np.full(len(lanes), -1) if self.triangles is None else self.triangles[lanes]
        maxd = np.full(len(lanes), maxdist if maxdist > 0 else np.inf)
        hits = np.zeros(len(lanes))
        for d in hemisphere_dirs(Nn, k):
            hits += occluded(P, normalize(d), maxd, own, mesh)
        out = np.zeros(nl, self.dtype)
        out[lanes] = hits / (k * k)
        return out

    def shadow(self, p: Value) -> Value:
        """RSL ``shadow(name, p)`` in a light's illuminate/solar body: 1 where a ray from
        ``p`` toward the light (``Ps - L``; along ``-L`` for solar) is blocked, else 0
        (the prelude's ``rsl_shadow``). No geometry: W5005 once, and 0."""
        mesh = self.spaces.mesh
        if mesh is None:
            self.warn("W5005", light="(a light calling shadow())")
            return 0.0
        n, f = self.n, np.float64
        lanes = np.nonzero(full(self.mask, n))[0]
        P = np.broadcast_to(np.asarray(p, f), (n, 3))[lanes]
        L = np.broadcast_to(np.asarray(self.g["L"], f), (n, 3))[lanes]
        if self.emitting == "solar":
            dirs, maxd = -L, np.full(len(lanes), np.inf)
        else:
            Ps = np.broadcast_to(np.asarray(self.g["Ps"], f), (n, 3))[lanes]
            dirs = (Ps - L) - P
            maxd = np.linalg.norm(dirs, axis=1)
        own = np.full(len(lanes), -1) if self.triangles is None else self.triangles[lanes]
        out = np.zeros(n, self.dtype)
        out[lanes[occluded(P, normalize(dirs), maxd, own, mesh)]] = 1.0  # as unshadowed()
        return out


def hemisphere_dirs(n: np.ndarray, k: int) -> list[np.ndarray]:
    """The k x k cosine-weighted directions round unit normals ``n`` (R, 3) at the centres
    of a stratified grid: the prelude's rsl_hemisphere_dir, grid point by grid point."""
    a = np.where(np.abs(n[:, :1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    T = normalize(np.cross(n, a))
    B = np.cross(n, T)
    out = []
    for i in range(k):
        for j in range(k):
            u1, u2 = (i + 0.5) / k, (j + 0.5) / k
            r, phi = math.sqrt(u1), 2 * math.pi * u2
            out.append(r * math.cos(phi) * T + r * math.sin(phi) * B
                       + math.sqrt(max(0.0, 1 - u1)) * n)
    return out


def ray_distances(origins: np.ndarray, dirs: np.ndarray, maxdist: np.ndarray,
                  own: np.ndarray, mesh: Any) -> Iterator[tuple[int, np.ndarray]]:
    """Rays (unit ``dirs``) against ``mesh``'s triangles (Moller-Trumbore), in batches:
    (index of the batch's first ray, t per ray x triangle), t = inf where the ray misses,
    where 0 < t < maxdist fails (t > 1e-7 of the scene's size), or on the ray's own
    triangle ``own`` (-1: none). The one intersection of occluded() and tracing.first_hit."""
    tris = mesh.triangles()
    verts = mesh.positions[mesh.corner_verts[tris]]
    v0, e1, e2 = verts[:, 0], verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0]
    count = len(tris)
    ids = np.arange(count)
    step = max(1, _CHUNK // max(count, 1))
    scale = float(np.abs(verts).max()) if count else 1.0
    eps = 1e-7 * max(scale, 1.0)
    for a in range(0, len(origins), step):
        o, d = origins[a:a + step], dirs[a:a + step]
        pvec = np.cross(d[:, None, :], e2[None])
        det = np.einsum("tk,rtk->rt", e1, pvec)
        inv = 1.0 / np.where(np.abs(det) > 1e-14, det, np.inf)
        tvec = o[:, None, :] - v0[None]
        b1 = np.einsum("rtk,rtk->rt", tvec, pvec) * inv
        qvec = np.cross(tvec, e1[None])
        b2 = np.einsum("rk,rtk->rt", d, qvec) * inv
        t = np.einsum("tk,rtk->rt", e2, qvec) * inv
        ok = (b1 >= 0) & (b2 >= 0) & (b1 + b2 <= 1) & (t > eps) & (t < maxdist[a:a + step, None])
        ok &= ids[None, :] != own[a:a + step, None]
        yield a, np.where(ok, t, np.inf)


def occluded(origins: np.ndarray, dirs: np.ndarray, maxdist: np.ndarray, own: np.ndarray,
             mesh: Any) -> np.ndarray:
    """Any-hit of rays (unit ``dirs``) against ``mesh``'s triangles with 0 < t < maxdist,
    skipping each ray's own triangle ``own`` (-1: none). A bool per ray."""
    hit = np.zeros(len(origins), bool)
    for a, t in ray_distances(origins, dirs, maxdist, own, mesh):
        hit[a:a + len(t)] = np.isfinite(t).any(axis=1)
    return hit


_T3 = Type("vector")
