"""The built-in analytic scenes as data, and a numpy ray caster giving RSL shading globals.

Contract
--------
A :class:`Scene` is a camera, one mesh and a default light rig, all in Blender's world space
(right-handed, z up). ``rsl_bridge.blender.scenes`` builds exactly these in bpy (same
vertices, faces, face-corner order, UV maps and normals), so that :func:`shade_points`
agrees with Cycles' Position, Normal and UV passes to float precision at 1 sample per pixel
(checked by tests/test_scenes.py). The mesh is the ground truth on both sides: a sphere is
the 64 x 32 UV sphere mesh, not the analytic sphere, and attributes are interpolated
linearly over the mesh's triangles, as Cycles does.

Scenes (:data:`SCENE_NAMES`):

- ``plane``: the 2 x 2 square z = 0, |x|, |y| <= 1 as Blender's plane primitive (one quad,
  normal +z), seen from (0, 0, 5) looking down; u = (x + 1) / 2, v = (y + 1) / 2;
  s, t = u, v.
- ``patch``: the seed's ``Patch "bilinear" "P" [-1 1 0  1 1 0  -1 -1 0  1 -1 0]
  "st" [1 .5  0 1  0 .5  .2 0]``: corner k of the RenderMan list has (u, v) = (k & 1,
  k >> 1), so u runs along +x and v along -y (v = 0 on the top edge). The surface faces
  the camera (+z), as the patch faces RenderMan's camera (RenderMan's left-handed world
  maps to Blender's by z -> -z, so here N = -normalize(dPdu x dPdv)). s, t are the "st"
  values interpolated bilinearly at the vertices of a 32 x 32 grid and linearly inside its
  triangles (the bilinear st is not affine; the grid keeps the difference below 3e-4).
- ``sphere``: Blender's UV sphere primitive, radius 1, 64 segments, 32 rings, smooth
  shaded with radial vertex normals; seen from (0, -5, 1.5). The UV map is Blender's own
  layout: u = 0.5 + atan2(y, x) / (2 pi) (seam at -x, u grows eastward), v = 0.5 +
  latitude / pi (asin(z)), linear per triangle; a pole corner has the u of its triangle's
  middle. s, t = u, v.
- ``lights``: the sphere under :func:`lights_rig` (a point, a sun, a spot, a world).
- ``displace``: the plane as a 64 x 64 grid (for true displacement), seen obliquely.
- ``occluder``: the plane and a 0.6 x 0.6 square 0.6 above it, seen obliquely.
- ``wall``: the plane and a 2 x 2 wall standing on its far edge (y = 1, facing -y),
  seen obliquely; under :func:`wall_rig` only the wall is lit directly, the floor by
  light bounced off the wall (physical mode's global illumination).

Mesh conventions: faces are Blender polygons (quads, and triangles at the sphere's poles)
with counter-clockwise corners seen from the front; quad (c0, c1, c2, c3) is split into the
triangles (c0, c1, c2), (c0, c2, c3) as Blender's corner_tris does for convex quads.
UV map ``UVMap`` (:data:`UV_MAP`) holds u, v; the patch has a second map ``st``
(:data:`ST_MAP`) that is the ACTIVE RENDER map, so Cycles' UV pass and OSL's
``getattribute("geom:uv")`` give s, t; u, v then come from ``getattribute("UVMap")``,
which Cycles only provides when a node (an Attribute node named UVMap) requests it. On
the other scenes ``UVMap`` is the only and active map.

:func:`shade_points` casts one ray through each pixel centre (row 0 = the TOP row, as
OpenImageIO reads Cycles' EXR) and returns (H, W[, 3]) float64 arrays, zero where nothing
is hit (except E):

==========  ===============================================================================
hit         bool mask
P           the hit point (barycentric interpolation of the triangle's vertices)
N           shading normal: normalised barycentric mix of the vertex normals (sphere) or Ng;
            RSL orientation: the surface's own side, NOT flipped toward the viewer
Ng          geometric normal of the triangle, same orientation rule
I           P - E (not normalised); E: the eye (camera position), broadcast
u, v        surface parameters (UVMap); s, t: texture coordinates (st map, else u, v)
dPdu, dPdv  dP/du, dP/dv of the triangle's (u, v) parametrisation (constant per triangle)
du, dv      pixel footprint in u, v: sqrt(Dx(u)^2 + Dy(u)^2) (OSL's filterwidth(u))
du, dv      pixel footprint in u, v: sqrt(Dx(u)^2 + Dy(u)^2) (OSL's filterwidth(u)) with
            Cycles' Dx, Dy (DxP, DyP below)
dPdx, dPdy  the true footprint of one pixel: change of P per pixel right / per pixel UP,
            from the linearised ray differentials on the triangle's plane
DxP, DyP    what Cycles' OSL gives as Dx(P), Dy(P) (see "Cycles' derivatives" below)
Dxuvst,     (H, W, 4): Dx and Dy of u, v, s, t with the same frame (each attribute is
Dyuvst      linear on a triangle, so this is its gradient in the triangle's plane . DxP)
triangle    int index into Mesh.triangles() (-1 where missed)
==========  ===============================================================================

Cycles' derivatives (bpy 5.0.1; Cycles' kernel/util/differential.h and camera.h): a camera
ray carries a *compact* (cone) differential, the scalar
``dD = (|n(D + dx) - n(D)| + |n(D + dy) - n(D)|) / 2`` (``n`` = normalise, ``dx``, ``dy``
one pixel on the image plane); at the hit it becomes ``dP = |P - E| dD``, and OSL's
``Dx(P)``, ``Dy(P)`` are ``dP`` times the two orthonormal tangents that Cycles'
``make_orthonormals`` builds around the viewer-facing geometric normal (a diagonal frame
on a plane seen square on). The derivatives of u, v and the UV maps follow from that frame
on the triangle. So Cycles' footprint is a disc of radius ``dP`` in the tangent plane,
whatever the viewing angle (the true footprint, dPdx/dPdy, stretches by 1/cos at grazing
angles); every derivative-based built-in the prelude uses is independent of the frame's
rotation (filterwidth, |Dx x Dy|, the least-squares Deriv, Du/Dv).

Non-goals: displacement (the evaluator displaces), motion blur, depth of field, instancing.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .rig import (
    Light,
    Rig,
    default_rig,
    from_blender_point,
    from_blender_spot,
    from_blender_sun,
    from_blender_world,
)

Vec3 = tuple[float, float, float]

UV_MAP = "UVMap"
ST_MAP = "st"
SCENE_NAMES = ("plane", "patch", "sphere", "lights", "displace", "occluder", "wall")
DEFAULT_RESOLUTION = 64

#: Blender's default camera lens: 50 mm on a 36 mm sensor (horizontal fit).
DEFAULT_LENS_MM = 50.0
DEFAULT_SENSOR_MM = 36.0

#: The seed's bilinear patch: RenderMan corner order (u, v) = (0,0), (1,0), (0,1), (1,1).
SEED_PATCH_P: tuple[Vec3, Vec3, Vec3, Vec3] = (
    (-1.0, 1.0, 0.0),
    (1.0, 1.0, 0.0),
    (-1.0, -1.0, 0.0),
    (1.0, -1.0, 0.0),
)
SEED_PATCH_ST: tuple[tuple[float, float], ...] = ((1.0, 0.5), (0.0, 1.0), (0.0, 0.5), (0.2, 0.0))


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: ``direction`` is where it looks, ``up`` the image's up (both need
    not be unit or orthogonal). The field of view is horizontal (Blender sensor fit
    HORIZONTAL): fov = 2 atan(sensor / (2 lens))."""

    location: Vec3
    direction: Vec3
    up: Vec3 = (0.0, 0.0, 1.0)
    lens_mm: float = DEFAULT_LENS_MM
    sensor_mm: float = DEFAULT_SENSOR_MM

    @property
    def fov(self) -> float:
        """Horizontal field of view in radians."""
        return 2.0 * math.atan(self.sensor_mm / (2.0 * self.lens_mm))

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit (right, up, forward) in world space; Blender's camera looks down its -Z."""
        forward = _unit(np.asarray(self.direction, float))
        right = _unit(np.cross(forward, np.asarray(self.up, float)))
        return right, np.cross(right, forward), forward

    def ray_directions(
        self, width: int, height: int, dx: float = 0.0, dy: float = 0.0
    ) -> np.ndarray:
        """(H, W, 3) unnormalised directions through the pixel centres (row 0 = top), with
        ``forward`` of length 1; ``dx``, ``dy`` shift by pixels right / down."""
        right, up, forward = self.basis()
        half = math.tan(self.fov / 2.0)
        cols = (np.arange(width) + 0.5 + dx) * (2.0 / width) - 1.0
        rows = 1.0 - (np.arange(height) + 0.5 + dy) * (2.0 / width) - (width - height) / width
        x = cols[None, :, None] * half
        y = rows[:, None, None] * half
        return x * right + y * up + forward


@dataclass(frozen=True, eq=False)
class Mesh:
    """A polygon mesh as Blender holds it: vertex ``positions`` (V, 3), ``faces`` (vertex
    indices per polygon, counter-clockwise from the front), per-corner ``uv`` (L, 2) in
    face-corner order, an optional per-corner ``st`` override, and optional smooth vertex
    ``normals`` (V, 3) (None: flat shaded)."""

    positions: np.ndarray
    faces: tuple[tuple[int, ...], ...]
    uv: np.ndarray
    st: np.ndarray | None = None
    normals: np.ndarray | None = None

    @functools.cached_property
    def corner_verts(self) -> np.ndarray:
        return np.fromiter((v for face in self.faces for v in face), dtype=np.int64)

    @functools.cached_property
    def _tris(self) -> np.ndarray:
        tris: list[tuple[int, int, int]] = []
        start = 0
        for face in self.faces:
            n = len(face)
            tris += [(start, start + k, start + k + 1) for k in range(1, n - 1)]
            start += n
        return np.asarray(tris, dtype=np.int64)

    def triangles(self) -> np.ndarray:
        """(T, 3) face-corner indices of the triangles, split as Blender's corner_tris."""
        return self._tris

    @property
    def st_or_uv(self) -> np.ndarray:
        return self.uv if self.st is None else self.st


@dataclass(frozen=True, eq=False)
class Scene:
    """One built-in scene: camera, mesh, default rig, resolution (square by default)."""

    name: str
    camera: Camera
    mesh: Mesh
    rig: Rig = field(default_factory=default_rig)
    width: int = DEFAULT_RESOLUTION
    height: int = DEFAULT_RESOLUTION
    description: str = ""


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# --- meshes ---------------------------------------------------------------------------------


def grid_mesh(
    corners: tuple[Vec3, Vec3, Vec3, Vec3],
    n: int,
    flip: bool = False,
    st: tuple[tuple[float, float], ...] | None = None,
) -> Mesh:
    """An n x n grid over the bilinear patch with RenderMan-ordered ``corners`` (u, v) =
    (0,0), (1,0), (0,1), (1,1). UVMap = (u, v); ``st`` (RenderMan-ordered corner values)
    interpolated bilinearly at the vertices. Quads run (u,v), (u+,v), (u+,v+), (u,v+), or
    reversed when ``flip`` (so that the front faces the other way)."""
    p = np.asarray(corners, float)
    g = np.linspace(0.0, 1.0, n + 1)
    uu, vv = np.meshgrid(g, g)  # [j, i]: v index j, u index i
    w = np.stack([(1 - uu) * (1 - vv), uu * (1 - vv), (1 - uu) * vv, uu * vv], axis=-1)
    positions = (w @ p).reshape(-1, 3)
    index = np.arange((n + 1) * (n + 1)).reshape(n + 1, n + 1)
    faces = []
    for j in range(n):
        for i in range(n):
            quad = (index[j, i], index[j, i + 1], index[j + 1, i + 1], index[j + 1, i])
            if flip:
                quad = (quad[0], quad[3], quad[2], quad[1])
            faces.append(tuple(int(k) for k in quad))
    uv_vert = np.stack([uu, vv], axis=-1).reshape(-1, 2)
    mesh_faces = tuple(faces)
    corner = np.fromiter((v for f in mesh_faces for v in f), dtype=np.int64)
    st_corner = None
    if st is not None:
        st_vert = (w @ np.asarray(st, float)).reshape(-1, 2)
        st_corner = st_vert[corner]
    return Mesh(positions, mesh_faces, uv_vert[corner], st_corner)


def plane_mesh(n: int = 1) -> Mesh:
    """The 2 x 2 plane z = 0 (Blender's plane primitive when n = 1), normal +z."""
    return grid_mesh(((-1, -1, 0), (1, -1, 0), (-1, 1, 0), (1, 1, 0)), n)


def merged_mesh(a: Mesh, b: Mesh) -> Mesh:
    """One mesh holding ``a`` and ``b`` (flat shaded, UV maps concatenated, no st)."""
    shift = len(a.positions)
    faces = a.faces + tuple(tuple(v + shift for v in f) for f in b.faces)
    return Mesh(np.concatenate([a.positions, b.positions]), faces,
                np.concatenate([a.uv, b.uv]))


def occluder_mesh() -> Mesh:
    """The 2 x 2 plane and, 0.6 above its centre, a 0.6 x 0.6 square facing up: a
    shadow caster for traced-shadow tests."""
    h = 0.3
    square = grid_mesh(((-h, -h, 0.6), (h, -h, 0.6), (-h, h, 0.6), (h, h, 0.6)), 1)
    return merged_mesh(plane_mesh(), square)


def wall_mesh() -> Mesh:
    """The 2 x 2 plane and a 2 x 2 wall on its far edge (y = 1, z in [0, 2], facing -y)."""
    wall = grid_mesh(((-1, 1, 0), (1, 1, 0), (-1, 1, 2), (1, 1, 2)), 1, flip=True)
    return merged_mesh(plane_mesh(), wall)


def patch_mesh(n: int = 32) -> Mesh:
    """The seed's bilinear patch with its st override, facing +z."""
    return grid_mesh(SEED_PATCH_P, n, flip=True, st=SEED_PATCH_ST)


def uv_sphere_mesh(segments: int = 64, rings: int = 32, radius: float = 1.0) -> Mesh:
    """Blender's UV sphere primitive (bpy.ops.mesh.primitive_uv_sphere_add): the same
    vertices, polygons with the same first corner and corner order (hence the same
    triangles) and the same UVs (tests/test_scenes.py checks against bpy); smooth, with
    radial vertex normals. Vertex order is ours: north pole, meridian 0 top-down, south
    pole, then the other meridians.

    Meridian c is at longitude 90 - 360 c / segments degrees (westward from +y); its u is
    0.75 - c / segments (wrapped so that a quad never straddles the seam), ring r is at
    latitude 90 - 180 r / rings degrees with v = 1 - r / rings.
    """
    lon = np.pi / 2 - 2 * np.pi * np.arange(segments) / segments
    lat = np.pi / 2 - np.pi * np.arange(1, rings) / rings
    ring_pos = np.stack(
        [
            np.cos(lat)[None, :] * np.cos(lon)[:, None],
            np.cos(lat)[None, :] * np.sin(lon)[:, None],
            np.broadcast_to(np.sin(lat), (segments, rings - 1)),
        ],
        axis=-1,
    )  # [c, r-1]
    north, south = 0, rings
    vid = np.empty((segments, rings - 1), dtype=np.int64)
    vid[0] = np.arange(1, rings)
    vid[1:] = rings + 1 + np.arange((segments - 1) * (rings - 1)).reshape(segments - 1, rings - 1)
    positions = np.empty((1 + segments * (rings - 1) + 1, 3))
    positions[north] = (0.0, 0.0, 1.0)
    positions[south] = (0.0, 0.0, -1.0)
    positions[vid] = ring_pos
    faces: list[tuple[int, ...]] = []
    uvs: list[tuple[float, float]] = []
    for c in range(segments):
        d = (c + 1) % segments
        u0, u1 = 0.75 - c / segments, 0.75 - (c + 1) / segments
        if u1 < 0.0:
            u0, u1 = u0 + 1.0, u1 + 1.0
        um = 0.5 * (u0 + u1)
        faces.append((vid[c, 0], north, vid[d, 0]))
        uvs += [(u0, 1 - 1 / rings), (um, 1.0), (u1, 1 - 1 / rings)]
        for r in range(1, rings - 1):  # quad between ring r and r + 1 (1-based rings)
            faces.append((vid[c, r], vid[c, r - 1], vid[d, r - 1], vid[d, r]))
            vt, vb = 1 - r / rings, 1 - (r + 1) / rings
            uvs += [(u0, vb), (u0, vt), (u1, vt), (u1, vb)]
        faces.append((south, vid[c, rings - 2], vid[d, rings - 2]))
        uvs += [(um, 0.0), (u0, 1 / rings), (u1, 1 / rings)]
    positions *= radius
    normals = _unit(positions)
    return Mesh(
        positions, tuple(tuple(int(k) for k in f) for f in faces), np.asarray(uvs), None, normals
    )


# --- rigs and scenes ------------------------------------------------------------------------


def lights_rig() -> Rig:
    """Several Blender-representable lights (built with the from_blender_* conversions, so a
    rig read back from lights.blend equals this one): a warm point, a cool sun from the
    upper right, a narrow greenish spot from the front right, a dim grey world. Plastic's
    ambient + diffuse (Kd = 0.5) peaks at about 0.66 on the sphere (mean 0.31)."""
    lights: list[Light] = [
        from_blender_point(1000.0, (1.0, 0.9, 0.8), (-3.0, -4.0, 5.0), "key"),
        from_blender_sun(1.0, (0.6, 0.7, 1.0), (-1.0, 0.5, -1.0), "sun"),
        from_blender_spot(
            500.0,
            (0.7, 1.0, 0.7),
            (3.0, -3.0, 3.0),
            (-3.0, 3.0, -3.0),
            math.radians(20.0),
            0.5,
            "spot",
        ),
        from_blender_world((0.05, 0.05, 0.05), 1.0, "world"),
    ]
    return Rig(lights)


def area_rig(samples: float = 16.0, shadows: bool = False) -> Rig:
    """One 1.6 x 0.8 ``arealight`` above and behind the origin, facing it, sampled at
    ``samples`` points: on the ``plane`` scene a broad highlight and a soft falloff, on the
    ``occluder`` scene (with ``shadows``) a soft shadow of the square beside the camera's
    view of it. Used by the area-light tests and bench/trade.py."""
    return Rig([Light("area", "arealight", {
        "intensity": 2.5, "from": (-0.6, 0.9, 2.0), "to": (0.0, 0.0, 0.0),
        "xaxis": (1.0, 0.0, 0.0), "width": 1.6, "height": 0.8, "samples": float(samples)},
        shadows=shadows)])


def wall_rig() -> Rig:
    """A narrow spotlight (beamdistribution 0, so Blender's spot is the same light) aimed
    at the middle of the ``wall`` scene's wall: its cone reaches the wall only."""
    return Rig([Light("spot", "spotlight", {
        "intensity": 2.5, "from": (0.0, -0.6, 1.2), "to": (0.0, 1.0, 1.2),
        "coneangle": 0.35, "conedeltaangle": 0.05, "beamdistribution": 0.0})])


@functools.cache
def get_scene(name: str) -> Scene:
    """The built-in scene ``name`` (one of :data:`SCENE_NAMES`); raises KeyError."""
    top = Camera((0.0, 0.0, 5.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))
    front = Camera((0.0, -5.0, 1.5), (0.0, 5.0, -1.5), (0.0, 0.0, 1.0))
    if name == "plane":
        return Scene(name, top, plane_mesh(), description="2x2 plane, camera above")
    if name == "patch":
        return Scene(name, top, patch_mesh(), description="the seed's bilinear patch with st")
    if name == "sphere":
        return Scene(name, front, uv_sphere_mesh(), description="UV sphere, radius 1")
    if name == "lights":
        return Scene(name, front, uv_sphere_mesh(), lights_rig(), description="sphere, 4 lights")
    if name == "displace":
        oblique = Camera((0.0, -4.0, 3.0), (0.0, 4.0, -3.0), (0.0, 0.0, 1.0))
        return Scene(name, oblique, plane_mesh(64), description="64x64-quad plane, oblique")
    if name == "occluder":
        oblique = Camera((0.0, -4.0, 3.0), (0.0, 4.0, -3.0), (0.0, 0.0, 1.0))
        return Scene(name, oblique, occluder_mesh(),
                     description="plane with a square floating above it, oblique")
    if name == "wall":
        oblique = Camera((0.0, -4.0, 3.0), (0.0, 4.0, -3.0), (0.0, 0.0, 1.0))
        return Scene(name, oblique, wall_mesh(),
                     description="floor and a wall behind it, oblique")
    raise KeyError(f"unknown scene {name!r}: expected one of {', '.join(SCENE_NAMES)}")


# --- ray casting ----------------------------------------------------------------------------

_TILE = 8


def _project(scene: Scene, points: np.ndarray, width: int, height: int) -> np.ndarray:
    """(N, 2) continuous pixel coordinates (col, row; pixel centres at integers), inf for
    points at or behind the eye."""
    right, up, forward = scene.camera.basis()
    rel = points - np.asarray(scene.camera.location, float)
    z = rel @ forward
    half = math.tan(scene.camera.fov / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (rel @ right) / (z * half)
        y = (rel @ up) / (z * half)
    col = (x + 1.0) * width / 2.0 - 0.5
    row = (height - y * width) / 2.0 - 0.5
    out = np.stack([col, row], axis=-1)
    out[z <= 1e-9] = np.inf
    return out


def _cast(
    origin: np.ndarray,
    dirs: np.ndarray,
    v0: np.ndarray,
    e1: np.ndarray,
    e2: np.ndarray,
    tmin: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Möller-Trumbore of R rays against T triangles: nearest (t, triangle, b1, b2) with
    t beyond ``tmin`` (per ray; default 1e-9)."""
    pvec = np.cross(dirs[:, None, :], e2[None])
    det = np.einsum("tk,rtk->rt", e1, pvec)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        tvec = origin - v0
        b1 = np.einsum("tk,rtk->rt", tvec, pvec) * inv
        qvec = np.cross(tvec, e1)
        b2 = np.einsum("rk,tk->rt", dirs, qvec) * inv
        t = np.einsum("tk,tk->t", e2, qvec)[None] * inv
    floor = 1e-9 if tmin is None else tmin[:, None]
    ok = (np.abs(det) > 1e-14) & (b1 >= 0) & (b2 >= 0) & (b1 + b2 <= 1) & (t > floor)
    t = np.where(ok, t, np.inf)
    best = np.argmin(t, axis=1)
    rows = np.arange(len(dirs))
    return t[rows, best], best, b1[rows, best], b2[rows, best]


def _hits(
    scene: Scene, dirs: np.ndarray, mesh: Mesh, tris: np.ndarray, tmin: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per pixel: (triangle index or -1, b1, b2) of the nearest hit beyond ``tmin`` ((H, W)
    ray parameters, inf: none), tiled and culled by the triangles' screen bounding boxes."""
    height, width = dirs.shape[:2]
    verts = mesh.positions[mesh.corner_verts[tris]]  # (T, 3, 3)
    v0, e1, e2 = verts[:, 0], verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0]
    pix = _project(scene, verts.reshape(-1, 3), width, height).reshape(-1, 3, 2)
    lo, hi = pix.min(axis=1) - 1.0, pix.max(axis=1) + 1.0
    lo[~np.isfinite(hi).all(axis=1)] = -np.inf
    hi[~np.isfinite(hi).all(axis=1)] = np.inf
    origin = np.asarray(scene.camera.location, float)
    tri = np.full((height, width), -1, dtype=np.int64)
    b1 = np.zeros((height, width))
    b2 = np.zeros((height, width))
    for r0 in range(0, height, _TILE):
        for c0 in range(0, width, _TILE):
            r1, c1 = min(r0 + _TILE, height), min(c0 + _TILE, width)
            sel = np.nonzero(
                (hi[:, 0] >= c0) & (lo[:, 0] <= c1 - 1) & (hi[:, 1] >= r0) & (lo[:, 1] <= r1 - 1)
            )[0]
            if len(sel) == 0:
                continue
            d = dirs[r0:r1, c0:c1].reshape(-1, 3)
            lo_t = None if tmin is None else tmin[r0:r1, c0:c1].reshape(-1)
            t, best, bb1, bb2 = _cast(origin, d, v0[sel], e1[sel], e2[sel], lo_t)
            shape = (r1 - r0, c1 - c0)
            found = np.isfinite(t)
            tri[r0:r1, c0:c1] = np.where(found, sel[best], -1).reshape(shape)
            b1[r0:r1, c0:c1] = np.where(found, bb1, 0.0).reshape(shape)
            b2[r0:r1, c0:c1] = np.where(found, bb2, 0.0).reshape(shape)
    return tri, b1, b2


def _param_frame(
    p: np.ndarray, uv: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per triangle (T,3,3 positions; T,3,2 params): dP/da, dP/db and the gradients of a
    and b in the triangle's plane."""
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    da1, da2 = uv[:, 1, 0] - uv[:, 0, 0], uv[:, 2, 0] - uv[:, 0, 0]
    db1, db2 = uv[:, 1, 1] - uv[:, 0, 1], uv[:, 2, 1] - uv[:, 0, 1]
    det = da1 * db2 - da2 * db1
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(np.abs(det) > 1e-300, 1.0 / det, 0.0)[:, None]
    dpda = (e1 * db2[:, None] - e2 * db1[:, None]) * inv
    dpdb = (e2 * da1[:, None] - e1 * da2[:, None]) * inv
    n = np.cross(e1, e2)
    nn = np.einsum("tk,tk->t", n, n)[:, None]
    g1, g2 = np.cross(e2, n) / nn, np.cross(n, e1) / nn  # gradients of the barycentrics
    grad_a = da1[:, None] * g1 + da2[:, None] * g2
    grad_b = db1[:, None] * g1 + db2[:, None] * g2
    return dpda, dpdb, grad_a, grad_b


def shade_points(
    scene_name: str, width: int = DEFAULT_RESOLUTION, height: int | None = None
) -> dict[str, np.ndarray]:
    """RSL shading globals at the pixel centres of ``scene_name`` (see the module docstring
    for the keys); ``height`` defaults to ``width``."""
    return shade_scene(get_scene(scene_name), width, width if height is None else height)


def shade_scene(
    scene: Scene,
    width: int,
    height: int,
    supersample: int = 1,
    behind: dict[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """:func:`shade_points` for any :class:`Scene`. ``supersample`` = K > 1: the shading
    points of K x K sub-pixel centres per pixel (arrays of K height x K width), whose
    derivatives are still those of one pixel of the ``width`` x ``height`` picture (the
    reference's pixel filter, ``reference/pixelfilter.py``). ``behind``: an earlier result
    of the same call: the next surface along each eye ray behind its hits (nothing where
    it had none), for transparency (``reference/composite.py``)."""
    mesh, cam = scene.mesh, scene.camera
    tris = mesh.triangles()
    k = max(1, int(supersample))
    dirs = cam.ray_directions(width * k, height * k)
    tmin = None if behind is None else _ray_parameters(behind, dirs)
    tri, b1, b2 = _hits(scene, dirs, mesh, tris, tmin)
    hit = tri >= 0
    k = np.where(hit, tri, 0)
    corners = tris[k]  # (H, W, 3) corner indices
    w = np.stack([1.0 - b1 - b2, b1, b2], axis=-1)[..., None] * hit[..., None, None]

    def interp(per_corner: np.ndarray) -> np.ndarray:
        return np.sum(w * per_corner[corners], axis=-2)

    tri_pos = mesh.positions[mesh.corner_verts[tris]]
    P = interp(mesh.positions[mesh.corner_verts])
    ng_tri = _unit(np.cross(tri_pos[:, 1] - tri_pos[:, 0], tri_pos[:, 2] - tri_pos[:, 0]))
    Ng = ng_tri[k] * hit[..., None]
    if mesh.normals is None:
        N = Ng
    else:
        n = interp(mesh.normals[mesh.corner_verts])
        length = np.linalg.norm(n, axis=-1, keepdims=True)
        N = np.where(length > 0, n / np.where(length > 0, length, 1.0), Ng)
    uv, st = interp(mesh.uv), interp(mesh.st_or_uv)
    E = np.broadcast_to(np.asarray(cam.location, float), P.shape).copy()
    dpdu, dpdv, grad_u, grad_v = _param_frame(tri_pos, mesh.uv[tris])
    _, _, grad_s, grad_t = _param_frame(tri_pos, mesh.st_or_uv[tris])
    dPdx, dPdy = _footprint(cam, dirs, P - E, Ng, width)
    DxP, DyP = cycles_derivatives(cam, dirs, P - E, Ng, width)
    grads = [g[k] for g in (grad_u, grad_v, grad_s, grad_t)]
    Dx = np.stack([np.sum(g * DxP, axis=-1) for g in grads], axis=-1)
    Dy = np.stack([np.sum(g * DyP, axis=-1) for g in grads], axis=-1)
    m3, m1 = hit[..., None], hit
    return {
        "hit": hit,
        "P": P,
        "N": N * m3,
        "Ng": Ng,
        "I": (P - E) * m3,
        "E": E,
        "u": uv[..., 0],
        "v": uv[..., 1],
        "s": st[..., 0],
        "t": st[..., 1],
        "dPdu": dpdu[k] * m3,
        "dPdv": dpdv[k] * m3,
        "du": np.hypot(Dx[..., 0], Dy[..., 0]) * m1,
        "dv": np.hypot(Dx[..., 1], Dy[..., 1]) * m1,
        "dPdx": dPdx * m3,
        "dPdy": dPdy * m3,
        "DxP": DxP * m3,
        "DyP": DyP * m3,
        "Dxuvst": Dx * m3,
        "Dyuvst": Dy * m3,
        "triangle": np.where(hit, tri, -1),
    }


def _footprint(
    cam: Camera, dirs: np.ndarray, rel: np.ndarray, ng: np.ndarray, width: int
) -> tuple[np.ndarray, np.ndarray]:
    """Linearised ray differentials transferred to the hit plane: dP per pixel right and
    per pixel up (Cycles' Dx, Dy)."""
    right, up, _ = cam.basis()
    step = 2.0 * math.tan(cam.fov / 2.0) / width
    out = []
    for d_dir in (step * right, step * up):
        dn = np.sum(dirs * ng, axis=-1, keepdims=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.sum(rel * ng, axis=-1, keepdims=True) / dn
            dt = -t * np.sum(d_dir * ng, axis=-1, keepdims=True) / dn
        dp = t * d_dir + dt * dirs
        out.append(np.where(np.isfinite(dp), dp, 0.0))
    return out[0], out[1]


def make_orthonormals(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cycles' make_orthonormals (util/math_float3.h) per row of ``n`` (unit normals):
    ``a = normalize((1,1,1) x n)`` (``(-1,1,1) x n`` when all components are equal),
    ``b = n x a``."""
    x, y, z = n[..., 0], n[..., 1], n[..., 2]
    same = (x == y) & (x == z)
    a = np.stack([z - y, np.where(same, x + z, x - z), np.where(same, -y - x, y - x)], axis=-1)
    length = np.linalg.norm(a, axis=-1, keepdims=True)
    a = np.where(length > 0, a / np.where(length > 0, length, 1.0), 0.0)
    return a, np.cross(n, a)


def cycles_derivatives(
    cam: Camera, dirs: np.ndarray, rel: np.ndarray, ng: np.ndarray, width: int
) -> tuple[np.ndarray, np.ndarray]:
    """Cycles' OSL ``Dx(P)``, ``Dy(P)`` (the module docstring's "Cycles' derivatives"):
    the compact cone differential ``|P - E| dD`` on the orthonormal tangents of the
    viewer-facing geometric normal. ``dirs``: the rays (forward of length 1), ``rel``:
    P - E, ``ng``: the unit geometric normal in RSL orientation."""
    right, up, _ = cam.basis()
    step = 2.0 * math.tan(cam.fov / 2.0) / width
    d0 = _unit(dirs)
    dd = 0.5 * sum(np.linalg.norm(_unit(dirs + step * axis) - d0, axis=-1) for axis in (right, up))
    dp = (np.linalg.norm(rel, axis=-1) * dd)[..., None]
    facing = np.where(np.sum(ng * rel, axis=-1, keepdims=True) > 0, -ng, ng)
    a, b = make_orthonormals(facing)
    return a * dp, b * dp


def _ray_parameters(points: dict[str, np.ndarray], dirs: np.ndarray) -> np.ndarray:
    """The eye rays' parameters beyond ``points``' hits (inf where they had none), with a
    margin that skips the same surface at a shared edge."""
    rel = points["P"] - points["E"]
    t = np.sum(rel * dirs, axis=-1) / np.sum(dirs * dirs, axis=-1)
    return np.where(points["hit"], t * (1 + 1e-9) + 1e-7, np.inf)
