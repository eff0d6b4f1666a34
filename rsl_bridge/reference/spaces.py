"""Coordinate systems of the reference evaluator: RSL space names -> 4x4 matrices.

Contract
- Input: a :class:`SceneInfo` (the scene camera, image size, clipping planes, the shaded
  object's transform). Output: matrices in RenderMan's and OSL's row-vector convention
  (``p' = (p, 1) M``; :func:`rsl_bridge.reference.mathlib.transform_point`), from any
  RSL space to any other, exactly as ``osl_templates/rsl_prelude.osl.h`` computes them in
  Cycles (``rsl_transform_point``, ``rsl_transform_vector``, ``rsl_transform_normal``,
  ``rsl_space_matrix``).
- Spaces: ``current`` = ``world`` = ``common`` (identity); ``object`` and ``shader`` = the
  object's space (identity for the built-in scenes, whose objects have no transform);
  ``camera``: Cycles' camera space, x right, y up, z forward (RenderMan's left-handed
  camera space); ``screen``: Cycles' perspective projection (``projection_perspective``:
  x, y divided by ``z tan(fov/2)``, z = ``f/(f-n) (1 - n/z)``); ``NDC`` and ``raster``
  with RenderMan's conventions: origin at the TOP-left, y down (Cycles' are bottom-left,
  y up, which the prelude flips: RSL raster y = H - Cycles raster y, RSL NDC y = 1 -
  Cycles NDC y). A pixel centre (column c, row r, row 0 at the top) has RSL raster
  coordinates (c + 0.5, r + 0.5).
- Cycles' camera (``blender/camera.cpp``, sensor fit HORIZONTAL as the built-in scenes
  use): aspect = W / H, the viewplane is x in [-aspect, aspect], y in [-1, 1], and
  ``fov = 2 atan(sensor / (2 lens) / aspect)``; screen -> NDC maps the viewplane to
  [0, 1]^2; NDC -> raster scales by (W, H).
- Vectors transform by the 3x3 part of the combined 4x4 matrix (OSL's ``transform(from,
  to, vector)``; a linear approximation through projective spaces), normals by the
  inverse transpose of it; the raster/NDC y flip of a vector or normal is a sign change.

- Named coordinate systems (``RiCoordinateSystem``; rsl_bridge.ir.coordsys) come from
  ``SceneInfo.coordsys`` (name -> space-to-world matrix), filled from the rig's
  ``[coordsys.NAME]`` or a Blender object's matrix; the OSL back end builds the same
  matrices from its ``rsl_cs_NAME_*`` inputs. A name found nowhere raises
  :class:`UnknownSpace` (the evaluator reports it, W5004).

Non-goals: orthographic and panoramic cameras.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..scenes import Camera, Mesh

#: The clipping planes of the built-in scenes' camera (rsl_bridge/blender/scenes.py,
#: ``add_camera``: ``clip_start = 0.01``, ``clip_end = 1000``).
CLIP_NEAR = 0.01
CLIP_FAR = 1000.0

PROJECTIVE = ("screen", "NDC", "raster")
KNOWN = ("current", "world", "common", "object", "shader", "camera", "eye", *PROJECTIVE)


class UnknownSpace(ValueError):
    """A space name that is neither an RSL standard space nor known to the scene."""


@dataclass(frozen=True, eq=False)
class SceneInfo:
    """What the evaluator needs to know about the scene beyond the shading points.

    ``object_to_world``: 4x4 row-vector matrix of the shaded object (None = identity).
    ``mesh``: the scene geometry in world space, for shadow rays (None: no shadows).
    ``object_name``: the shaded object's name (``rsl_bridge/messages.py``).
    """

    camera: Camera | None = None
    width: int = 64
    height: int = 64
    clip: tuple[float, float] = (CLIP_NEAR, CLIP_FAR)
    object_to_world: np.ndarray | None = None
    mesh: Mesh | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    object_name: str = ""  # attribute("identifier:name") ("" = unknown: 0)
    #: Named coordinate systems (rsl_bridge.ir.coordsys): name -> the 4x4 row-vector
    #: matrix from that space to world (a Blender object's, or the rig's [coordsys]).
    coordsys: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def eye(self) -> np.ndarray:
        """The camera position (the origin when there is no camera)."""
        if self.camera is None:
            return np.zeros(3)
        return np.asarray(self.camera.location, dtype=np.float64)

    # -- matrices (row-vector convention), space -> world ----------------------------------
    @cached_property
    def _to_world(self) -> dict[str, np.ndarray]:
        eye = np.eye(4)
        obj = eye if self.object_to_world is None else np.asarray(self.object_to_world, float)
        out = {"current": eye, "world": eye, "common": eye, "object": obj, "shader": obj}
        if self.camera is not None:
            cam_to_world = _camera_to_world(self.camera)
            screen_to_cam = np.linalg.inv(_camera_to_screen(self.camera, self.width,
                                                            self.height, self.clip))
            ndc_to_screen = np.linalg.inv(_screen_to_ndc(self.width, self.height))
            raster_to_ndc = np.linalg.inv(_ndc_to_raster(self.width, self.height))
            out["camera"] = out["eye"] = cam_to_world  # "eye": PRMan's and BMRT's alias
            out["screen"] = screen_to_cam @ cam_to_world
            out["NDC"] = ndc_to_screen @ out["screen"]
            out["raster"] = raster_to_ndc @ out["NDC"]
        return out

    def to_world(self, space: str) -> np.ndarray:
        """The Cycles matrix from OSL space ``space`` to world (no RSL y flip)."""
        try:
            return self._to_world[space]
        except KeyError:
            if space in KNOWN:
                raise UnknownSpace(f"space '{space}' needs a camera") from None
            if space in self.coordsys:
                return np.asarray(self.coordsys[space], dtype=np.float64).reshape(4, 4)
            raise UnknownSpace(f"the named coordinate system '{space}' is not defined (no "
                               f"object of that name, no [coordsys.{space}] in the rig)"
                               ) from None

    def matrix(self, src: str, dst: str) -> np.ndarray:
        """RSL ``rsl_space_matrix(src, dst)``: points in RSL space ``src`` -> ``dst``,
        including the raster/NDC y flips (F_src * M(src, dst) * F_dst)."""
        key = (src, dst)
        cache = self._pairs
        got = cache.get(key)
        if got is None:
            m = self.to_world(src) @ np.linalg.inv(self.to_world(dst))
            got = self._flip(src) @ m @ self._flip(dst)
            cache[key] = got
        return got

    @cached_property
    def _pairs(self) -> dict[tuple[str, str], np.ndarray]:
        return {}

    def cycles_matrix(self, src: str, dst: str) -> np.ndarray:
        """Cycles' own matrix from ``src`` to ``dst`` (OSL's ``matrix(src, dst)``, without
        the RSL raster/NDC y flips; :meth:`flip` gives those)."""
        got = self._cycles_pairs.get((src, dst))
        if got is None:
            got = self.to_world(src) @ np.linalg.inv(self.to_world(dst))
            self._cycles_pairs[(src, dst)] = got
        return got

    @cached_property
    def _cycles_pairs(self) -> dict[tuple[str, str], np.ndarray]:
        return {}

    def flip(self, space: str) -> np.ndarray:
        return self._flip(space)

    def _flip(self, space: str) -> np.ndarray:
        """RenderMan <-> Cycles y flip of ``space`` (its own inverse), row-vector form."""
        f = np.eye(4)
        if space == "raster":
            f[1, 1], f[3, 1] = -1.0, float(self.height)
        elif space == "NDC":
            f[1, 1], f[3, 1] = -1.0, 1.0
        return f

    def vector_matrix(self, src: str, dst: str) -> np.ndarray:
        """The 3x3 part of the Cycles matrix, with the y sign flips of raster/NDC."""
        m = (self.to_world(src) @ np.linalg.inv(self.to_world(dst)))[:3, :3].copy()
        if src in ("raster", "NDC"):
            m[1, :] = -m[1, :]
        if dst in ("raster", "NDC"):
            m[:, 1] = -m[:, 1]
        return m

    def normal_matrix(self, src: str, dst: str) -> np.ndarray:
        """Inverse transpose of the Cycles 4x4 matrix (3x3 part), with the y sign flips:
        ``n' = n @ result``."""
        full = self.to_world(src) @ np.linalg.inv(self.to_world(dst))
        inv = np.linalg.inv(full) if abs(np.linalg.det(full)) > 0 else np.eye(4)
        m = inv[:3, :3].T.copy()
        if src in ("raster", "NDC"):
            m[1, :] = -m[1, :]
        if dst in ("raster", "NDC"):
            m[:, 1] = -m[:, 1]
        return m

    def depth_planes(self) -> tuple[float, float]:
        """Camera z of the near and far planes (the prelude's ``rsl_depth``)."""
        return float(self.clip[0]), float(self.clip[1])




# -- Cycles' camera matrices, column-vector convention, transposed to row vectors ----------


def _camera_to_world(cam: Camera) -> np.ndarray:
    right, up, forward = cam.basis()
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, up, forward
    m[3, :3] = np.asarray(cam.location, float)
    return m


def _camera_to_screen(cam: Camera, width: int, height: int,
                      clip: tuple[float, float]) -> np.ndarray:
    """Cycles' ``projection_perspective(fov, n, f)`` (row-vector form)."""
    n, f = clip
    aspect = width / height
    fov = 2.0 * math.atan(cam.sensor_mm / (2.0 * cam.lens_mm) / aspect)
    inv = 1.0 / math.tan(0.5 * fov)
    col = np.array([[inv, 0, 0, 0], [0, inv, 0, 0], [0, 0, f / (f - n), -f * n / (f - n)],
                    [0, 0, 1, 0]], dtype=float)
    return col.T


def _screen_to_ndc(width: int, height: int) -> np.ndarray:
    aspect = width / height
    col = np.array([[1 / (2 * aspect), 0, 0, 0.5], [0, 0.5, 0, 0.5], [0, 0, 1, 0],
                    [0, 0, 0, 1]], dtype=float)
    return col.T


def _ndc_to_raster(width: int, height: int) -> np.ndarray:
    return np.diag([float(width), float(height), 1.0, 1.0])
