"""Ray tracing in the reference evaluator: trace(), transmission(), visibility(),
indirectdiffuse(), rayinfo(), raydepth()/raylevel() and the gather statement's rays,
against the scene mesh (``SceneInfo.mesh``), with the semantics of the OSL prelude's
``rsl_prelude_trace.osl.h`` (docs/design.md, "Ray tracing").

Contract
- A ray leaves ``p`` and skips the triangle it starts on (as Cycles' trace skips its own
  primitive) and hits closer than 1e-7 of the scene's size; ``maxdist`` 0 is unbounded.
- The colour a ray sees is the hit object's colour: the scene's ``Cs`` (the built-in
  scenes are one white object: ``HIT_COLOR``); 0 when it escapes. The shader of the
  surface hit is not run, as in Cycles.
- ``transmission(a, b)``: colour 1 when nothing lies within ``|b - a| - eps`` of ``a``
  toward ``b`` (eps = 1e-4 (1 + |a|), the prelude's), else 0; points closer than 2 eps: 1.
- ``indirectdiffuse(P, N, samples)``: the mean hit colour over the k x k stratified
  cosine-weighted directions of ``occlusion()`` (``lighting.hemisphere_dirs``).
- Rays of the camera only: ``rayinfo("depth")`` and ``raydepth()`` are 0, ``"type"`` is
  "camera".
- No geometry (``mesh`` None): W5005 once, and every ray escapes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .builtins_np import normalize
from .values import full

HIT_COLOR = (1.0, 1.0, 1.0)  # the built-in scenes' object colour (Blender's default)


def first_hit(origins: np.ndarray, dirs: np.ndarray, maxdist: np.ndarray, own: np.ndarray,
              mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """The nearest hit of rays (unit ``dirs``) against ``mesh``'s triangles with
    0 < t < maxdist, skipping each ray's own triangle ``own`` (-1: none): (t, triangle)
    per ray, t = inf and triangle -1 where nothing is hit."""
    from .lighting import ray_distances

    best = np.full(len(origins), np.inf)
    which = np.full(len(origins), -1)
    for a, t in ray_distances(origins, dirs, maxdist, own, mesh):
        k = np.argmin(t, axis=1)
        tk = t[np.arange(len(t)), k]
        best[a:a + len(t)] = tk
        which[a:a + len(t)] = np.where(np.isfinite(tk), k, -1)
    return best, which


class Rays:
    """The active lanes of one call: their origins, own triangles and the mesh."""

    def __init__(self, m: Any, p: Any) -> None:
        self.m = m
        self.mesh = m.spaces.mesh
        self.lanes = np.nonzero(full(m.mask, m.n))[0]
        self.P = self.rows(p)
        self.own = (np.full(len(self.lanes), -1) if m.triangles is None
                    else m.triangles[self.lanes])

    def rows(self, v: Any) -> np.ndarray:
        return np.broadcast_to(np.asarray(v, np.float64), (self.m.n, 3))[self.lanes]

    def cast(self, dirs: np.ndarray, maxdist: float | np.ndarray = 0.0
             ) -> tuple[np.ndarray, np.ndarray]:
        """(t, triangle) of rays from the lanes' origins along ``dirs`` (unit rows)."""
        if self.mesh is None:
            self.m.warn("W5005", light="(a ray-traced built-in)")
            return np.full(len(self.lanes), np.inf), np.full(len(self.lanes), -1)
        md = np.broadcast_to(np.asarray(maxdist, np.float64), (len(self.lanes),))
        md = np.where(md > 0, md, np.inf)
        return first_hit(self.P, dirs, md, self.own, self.mesh)

    def spread(self, rows: np.ndarray, fill: float = 0.0) -> np.ndarray:
        """Rows of the active lanes back into (n, ...) lanes, ``fill`` elsewhere."""
        out = np.full((self.m.n, *rows.shape[1:]), fill, self.m.dtype)
        out[self.lanes] = rows
        return out


def hit_color(hit: np.ndarray) -> np.ndarray:
    """(R, 3) colour seen by rays that hit (bool per ray)."""
    return np.where(hit[:, None], np.asarray(HIT_COLOR)[None, :], 0.0)


def trace(m: Any, p: Any, r: Any, maxdist: float) -> np.ndarray:
    rays = Rays(m, p)
    t, _ = rays.cast(normalize(rays.rows(r)), maxdist)
    return rays.spread(hit_color(np.isfinite(t)))


def transmission(m: Any, a: Any, b: Any) -> np.ndarray:
    rays = Rays(m, a)
    d = rays.rows(b) - rays.P
    length = np.linalg.norm(d, axis=1)
    eps = 1e-4 * (1 + np.linalg.norm(rays.P, axis=1))
    near = length <= 2 * eps
    unit = d / np.where(length > 0, length, 1.0)[:, None]
    t, _ = rays.cast(unit, np.where(near, 1e-30, length - eps))
    clear = near | ~np.isfinite(t)
    return rays.spread(np.repeat(clear[:, None].astype(float), 3, axis=1))


def indirectdiffuse(m: Any, p: Any, n: Any, samples: float, maxdist: float) -> np.ndarray:
    from .lighting import hemisphere_dirs

    rays = Rays(m, p)
    k = max(1, math.ceil(math.sqrt(max(float(samples), 0.0))))
    total = np.zeros((len(rays.lanes), 3))
    for d in hemisphere_dirs(normalize(rays.rows(n)), k):
        t, _ = rays.cast(normalize(d), maxdist)
        total += hit_color(np.isfinite(t))
    return rays.spread(total / (k * k))


def cone_dirs(axis: np.ndarray, angle: float, k: int) -> list[np.ndarray]:
    """The k x k directions of the prelude's rsl_cone_dir round unit rows ``axis``."""
    a = np.where(np.abs(axis[:, :1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    T = normalize(np.cross(axis, a))
    B = np.cross(axis, T)
    ca = math.cos(min(max(angle, 0.0), math.pi))
    out = []
    for i in range(k):
        for j in range(k):
            u1, u2 = (i + 0.5) / k, (j + 0.5) / k
            ct = 1 - u1 * (1 - ca)
            st, phi = math.sqrt(max(0.0, 1 - ct * ct)), 2 * math.pi * u2
            out.append(st * math.cos(phi) * T + st * math.sin(phi) * B + ct * axis)
    return out


#: rayinfo() answers for the camera rays the reference shades
RAYINFO = {"depth": ("float", 0.0), "type": ("string", "camera")}


def hit_normals(mesh: Any, tri: np.ndarray, hitp: np.ndarray, dirs: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """(N, Ng) at hit points ``hitp`` of triangles ``tri`` (>= 0), turned against
    ``dirs``: the geometric normal, and the vertex normals mixed by barycentrics on a
    smooth mesh (Ng on a flat one), as Cycles reports them to getmessage."""
    corners = mesh.triangles()[tri]
    verts = mesh.positions[mesh.corner_verts[corners]]
    e1, e2 = verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0]
    ng = normalize(np.cross(e1, e2))
    if mesh.normals is None:
        n = ng
    else:
        rel = hitp - verts[:, 0]
        d11, d12, d22 = (np.einsum("rk,rk->r", a, b) for a, b in ((e1, e1), (e1, e2), (e2, e2)))
        r1, r2 = np.einsum("rk,rk->r", rel, e1), np.einsum("rk,rk->r", rel, e2)
        det = np.where(np.abs(d11 * d22 - d12 * d12) > 1e-30, d11 * d22 - d12 * d12, 1.0)
        b1, b2 = (d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det
        vn = mesh.normals[mesh.corner_verts[corners]]
        n = normalize((1 - b1 - b2)[:, None] * vn[:, 0] + b1[:, None] * vn[:, 1]
                      + b2[:, None] * vn[:, 2])
    flip = lambda v: np.where((np.einsum("rk,rk->r", v, dirs) > 0)[:, None], -v, v)  # noqa: E731
    return flip(n), flip(ng)


def _outputs(rays: Rays, hit: np.ndarray, t: np.ndarray, tri: np.ndarray, d: np.ndarray
             ) -> dict[str, np.ndarray]:
    """The gather outputs' values for the rays that hit (rows of the active lanes)."""
    tt = np.where(hit, t, 0.0)
    hitp = rays.P + tt[:, None] * d
    out = {"surface:Ci": hit_color(hit), "surface:Cs": hit_color(hit),
           "ray:length": tt, "ray:origin": rays.P, "ray:direction": d, "primitive:P": hitp}
    if hit.any() and rays.mesh is not None:
        n, ng = np.zeros_like(d), np.zeros_like(d)
        n[hit], ng[hit] = hit_normals(rays.mesh, tri[hit], hitp[hit], d[hit])
        out["primitive:N"], out["primitive:Ng"] = n, ng
    else:
        out["primitive:N"] = out["primitive:Ng"] = np.zeros_like(d)
    return out


def run_gather(m: Any, s: Any, act: Any) -> None:
    """The gather statement (``nodes.Gather``) on the lanes ``act``: for each ray of the
    k x k cone grid, the outputs and the body on the lanes that hit, ``other`` on those
    that escape; break and continue act on this loop (as ``Machine.s_Loop``)."""
    from .state import LoopState
    from .values import m_and

    m.mask, m.stmt = act, s
    pos, axis = m.eval(s.position), m.eval(s.direction)
    angle, samples = float(np.max(m.eval(s.angle))), float(np.max(m.eval(s.samples)))
    maxdist = float(np.max(m.eval(s.maxdist))) if s.maxdist is not None else 0.0
    k = max(1, math.ceil(math.sqrt(max(samples, 0.0))))
    m.mask = act
    rays = Rays(m, pos)
    dirs = cone_dirs(normalize(rays.rows(axis)), angle, k)
    f = m.frame
    loop = LoopState()
    f.loops.append(loop)
    f.version += 1
    try:
        for d in dirs:
            cur = m.restrict(act)
            if cur is not None and not cur.any():
                break
            t, tri = rays.cast(d, maxdist)
            hit = np.isfinite(t)
            lanes_hit = np.zeros(m.n, bool)
            lanes_hit[rays.lanes[hit]] = True
            on = m_and(cur, lanes_hit)
            if on is None or on.any():
                values = _outputs(rays, hit, t, tri, d)
                for name, target in s.outputs:
                    m.mask, m.stmt = on, s
                    m.store(target, rays.spread(values[name]), on)
                m.exec_block(s.body, on)
            if s.other is not None:
                off = m_and(m.restrict(act), ~lanes_hit)
                if off is None or off.any():
                    m.exec_block(s.other, off)
            if loop.cont is not None:
                loop.cont = None
                f.version += 1
    finally:
        f.loops.pop()
        f.version += 1
