"""Imager shaders (RISpec 3.2 section 9.1.4 and table 12.5) run by the reference
evaluator on a finished image, pixel by pixel.

Contract
- :func:`read_rgba`: an EXR (or any image OpenImageIO reads) as ``(H, W, 4)`` float32,
  row 0 = the top row. A Cycles multilayer EXR gives its ``Combined`` pass; a plain
  image its first subimage: 4 channels are R G B A, 3 channels R G B with alpha 1, 1
  channel a grey value with alpha 1. Other channel counts are ``ValueError``.
- :func:`imager_inputs`: the imager's globals per pixel, flattened row by row: ``P`` =
  the pixel centre in RSL raster space (column ``c``, row ``r`` from the top ->
  ``(c + 0.5, r + 0.5, 0)``, as ``reference/spaces.py`` and the OSL prelude define raster
  space), ``Ci`` = the pixel's RGB, ``alpha`` = its A, ``Oi`` = ``(A, A, A)``. The colours
  stay premultiplied by alpha, as Cycles writes them and as RenderMan hands them to an
  imager (so ``background``'s ``Ci += (1 - alpha) * bgcolor`` is "over").
- :func:`apply_imager`: the shader over an RGBA image -> the new RGBA image: RGB = the
  shader's ``Ci``, A = its ``alpha`` (``Oi`` has no channel of its own in an RGBA
  image and is not written). ``time`` is 0.5 as for the other kinds.
- :func:`write_rgba`: the result as a float32 EXR (or an 8-bit sRGB PNG) through
  ``images.write_image``; the file appears only when complete.

This module imports the PyPI OpenImageIO only inside :func:`read_rgba` and
:func:`write_rgba`: never call them in a process that imports bpy (docs/cycles.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..diagnostics import Reporter
from ..ir import nodes as N
from .images import write_image
from .machine import Options, evaluate
from .spaces import SceneInfo


def read_rgba(path: str | Path) -> np.ndarray:
    """The image at ``path`` as ``(H, W, 4)`` float32 RGBA; OSError when it cannot be
    read, ValueError for a channel count that is not 1, 3 or 4."""
    import OpenImageIO as oiio  # PyPI wheel: never in a process that imports bpy

    from ..imageio import read_passes

    if not Path(path).is_file():
        raise OSError(f"no such file: {path}")
    passes = read_passes(path, oiio)
    if not passes:
        raise OSError("the file holds no image")
    img = passes.get("Combined", next(iter(passes.values())))
    return as_rgba(img)


def as_rgba(img: np.ndarray) -> np.ndarray:
    """``(H, W, C)`` with C = 1, 3 or 4 -> ``(H, W, 4)`` float32 (alpha 1 when absent)."""
    img = np.asarray(img, np.float32)
    if img.ndim == 2:
        img = img[..., None]
    channels = img.shape[-1]
    if channels == 1:
        img = np.repeat(img, 3, axis=-1)
    elif channels not in (3, 4):
        raise ValueError(f"the image has {channels} channels; expected 1 (grey), "
                         "3 (RGB) or 4 (RGBA)")
    if img.shape[-1] == 3:
        img = np.concatenate([img, np.ones(img.shape[:2] + (1,), np.float32)], axis=-1)
    return np.ascontiguousarray(img)


def imager_inputs(rgba: np.ndarray) -> dict[str, np.ndarray]:
    """The imager globals of every pixel of ``rgba`` (``(H, W, 4)``), row by row."""
    h, w = rgba.shape[:2]
    rows, cols = np.mgrid[0:h, 0:w]
    raster = np.stack([cols + 0.5, rows + 0.5, np.zeros((h, w))], axis=-1).reshape(-1, 3)
    flat = np.asarray(rgba, np.float64).reshape(-1, 4)
    alpha = flat[:, 3].copy()
    return {"P": raster, "Ci": flat[:, :3].copy(), "Oi": np.repeat(alpha[:, None], 3, 1),
            "alpha": alpha}


def apply_imager(shader: N.Shader, rgba: np.ndarray, *, params: dict[str, Any] | None = None,
                 reporter: Reporter | None = None, dtype: type = np.float64,
                 options: Options | None = None) -> np.ndarray:
    """``shader`` (an imager) over ``rgba`` -> the new ``(H, W, 4)`` image (see the module
    docstring). Raises EvalError when the shader cannot run, ValueError for params that
    do not fit it."""
    rgba = as_rgba(rgba)
    h, w = rgba.shape[:2]
    scene = SceneInfo(None, w, h)
    got = evaluate(shader, [], imager_inputs(rgba), dtype, params, scene=scene,
                   reporter=reporter, options=options)
    out = np.concatenate([got["Ci"], got["alpha"][:, None]], axis=-1)
    return out.reshape(h, w, 4).astype(np.float32)


def write_rgba(path: str | Path, rgba: np.ndarray) -> None:
    """Write ``(H, W, 4)`` RGBA: ``.exr`` float32 linear, ``.png`` 8-bit sRGB."""
    write_image(path, rgba)
