"""RenderMan cube-face environment maps as lat-long maps (numpy only).

Cycles' OSL ``environment()`` (OpenImageIO's texture system) reads lat-long maps only: a
cube-face file is looked up as if it were lat-long (measured: wrong colours, no error).
So ``rsl-bridge maketx --envcube px nx py ny pz nz`` resamples the six faces into a
lat-long map that ``environment(name, R)`` reads with the same R (docs/design.md,
"Textures").

Faces (RISpec 3.2, RiMakeCubeFaceEnvironment): ``px`` is the view from the cube's centre
along +x, ``nx`` along -x, and so on, each rendered with a perspective camera of field of
view ``fov`` (90 degrees: the faces meet edge to edge; more: they overlap) in RenderMan's
left-handed camera space. Image column = the face's right, row 0 = its top:

====  =========  =========  ======
face  forward f  right r    up u
====  =========  =========  ======
px    +x         -z         +y
nx    -x         +z         +y
py    +y         +x         -z
ny    -y         +x         +z
pz    +z         +x         +y
nz    -z         -x         +y
====  =========  =========  ======

The texel at face coordinates (a, b) in [-1, 1] (a to the right, b up, at the texel
centres) looks along ``f + tan(fov/2) (a r + b u)``; so px's top-left corner is toward
(+x, +y, +z). A direction R is on the face whose forward axis has R's largest component.

Lat-long (OpenImageIO's convention, y up; the same as ``environment()`` in Cycles): the
texel (s, t) (its centre, t = 0 the top row) holds direction (x, y, z) with
s = atan2(-x, z) / 2pi + 0.5 and t = 0.5 - asin(y) / pi.
"""

from __future__ import annotations

import math

import numpy as np

FACES = ("px", "nx", "py", "ny", "pz", "nz")
#: face -> (forward, right, up)
AXES: dict[str, tuple[tuple[int, int, int], ...]] = {
    "px": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    "nx": ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
    "py": ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
    "ny": ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    "pz": ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
    "nz": ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
}


def latlong_directions(width: int, height: int) -> np.ndarray:
    """(height, width, 3) unit directions of a lat-long map's texel centres."""
    j, i = np.mgrid[0:height, 0:width]
    s, t = (i + 0.5) / width, (j + 0.5) / height
    phi = (s - 0.5) * 2 * math.pi
    lat = (0.5 - t) * math.pi
    return np.stack([-np.sin(phi) * np.cos(lat), np.sin(lat), np.cos(phi) * np.cos(lat)], -1)


def face_directions(size: int, face: str, fov: float = 90.0) -> np.ndarray:
    """(size, size, 3) directions of a face's texel centres (not normalized)."""
    f, r, u = (np.asarray(v, np.float64) for v in AXES[face])
    j, i = np.mgrid[0:size, 0:size]
    scale = math.tan(math.radians(fov) / 2)
    a = (2 * (i + 0.5) / size - 1) * scale
    b = (1 - 2 * (j + 0.5) / size) * scale
    return f + a[..., None] * r + b[..., None] * u


def _bilinear(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``img`` at continuous pixel coordinates (x right, y down; texel centres at +0.5),
    clamped at the edges."""
    h, w = img.shape[:2]
    x = np.clip(x - 0.5, 0, w - 1)
    y = np.clip(y - 0.5, 0, h - 1)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    top = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
    bottom = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
    return top * (1 - fy) + bottom * fy


def lookup(faces: dict[str, np.ndarray], d: np.ndarray, fov: float = 90.0) -> np.ndarray:
    """The cube map's bilinear value in directions ``d`` (..., 3) (RISpec's face choice:
    the largest component)."""
    d = np.asarray(d, np.float64)
    first = next(iter(faces.values()))
    out = np.zeros(d.shape[:-1] + first.shape[2:], np.float64)
    major = np.argmax(np.abs(d), axis=-1)
    scale = math.tan(math.radians(fov) / 2)
    for name, (f, r, u) in AXES.items():
        axis = int(np.flatnonzero(f)[0])
        sel = (major == axis) & (np.sign(d[..., axis]) == f[axis])
        if not sel.any():
            continue
        v = d[sel]
        depth = v @ np.asarray(f, np.float64)
        a = (v @ np.asarray(r, np.float64)) / depth / scale
        b = (v @ np.asarray(u, np.float64)) / depth / scale
        img = faces[name]
        size = img.shape[1]
        out[sel] = _bilinear(img, (a + 1) / 2 * size, (1 - b) / 2 * img.shape[0])
    return out


def check_faces(faces: dict[str, np.ndarray]) -> str | None:
    """Why the six faces do not make a cube map (None when they do)."""
    shapes = {name: img.shape for name, img in faces.items()}
    first = shapes[FACES[0]]
    if first[0] != first[1]:
        return f"face px is {first[1]} x {first[0]}: the faces must be square"
    odd = [f"{n} is {s[1]} x {s[0]} with {s[2]} channel(s)" for n, s in shapes.items()
           if s != first]
    if odd:
        return (f"the faces must have one size and channel count (px is {first[1]} x "
                f"{first[0]} with {first[2]} channel(s); " + ", ".join(odd) + ")")
    return None


def to_latlong(faces: dict[str, np.ndarray], fov: float = 90.0,
               supersample: int = 2) -> np.ndarray:
    """The lat-long map (4 n x 2 n texels for faces of n x n) of the cube map: each texel
    the mean of ``supersample`` squared bilinear face lookups over its area."""
    size = faces["px"].shape[0]
    width, height = 4 * size, 2 * size
    k = max(1, int(supersample))
    fine = latlong_directions(width * k, height * k)
    values = lookup(faces, fine, fov)
    channels = values.shape[-1]
    return values.reshape(height, k, width, k, channels).mean(axis=(1, 3))
