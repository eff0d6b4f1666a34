"""Image helpers that import neither bpy nor any OpenImageIO themselves (the caller passes
the OpenImageIO module: the bundled one inside a bpy process, the PyPI wheel elsewhere),
so the add-on, the render harness and the reference evaluator share them.

- :func:`read_passes`: a Cycles multilayer EXR as {pass name: (H, W, C) float32}, row 0 =
  the top row, channels in R G B A / X Y Z / U V order (Combined is RGBA).
- :func:`to_srgb8`: linear floats -> 8-bit sRGB (what the 'Standard' view transform writes).
- :func:`write_png`: those bytes as a PNG.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

_CHANNEL_ORDER = {"R": 0, "G": 1, "B": 2, "X": 0, "Y": 1, "Z": 2, "U": 0, "V": 1, "A": 3}


def read_passes(path: str | Path, oiio: Any) -> dict[str, np.ndarray]:
    """The passes of the multilayer EXR ``path`` (one subimage per pass)."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise OSError(f"cannot open {path}: {oiio.geterror()}")
    passes: dict[str, np.ndarray] = {}
    try:
        index = 0
        while inp.seek_subimage(index, 0):
            spec = inp.spec()
            names = [c.rsplit(".", 1)[-1] for c in spec.channelnames]
            pixels = np.asarray(inp.read_image(index, 0, 0, spec.nchannels, oiio.FLOAT))
            pixels = pixels.reshape(spec.height, spec.width, spec.nchannels)
            order = sorted(range(len(names)), key=lambda i: (_CHANNEL_ORDER.get(names[i], 9), i))
            layer = spec.get_string_attribute("name") or f"subimage{index}"
            passes[layer.rsplit(".", 1)[-1]] = pixels[..., order]
            index += 1
    finally:
        inp.close()
    return passes


def to_srgb8(rgba: Any) -> np.ndarray:
    """(H, W, 3|4) linear floats -> uint8 sRGB (alpha kept linear), clipped to [0, 1]."""
    img = np.clip(np.nan_to_num(np.asarray(rgba, dtype=np.float64)), 0.0, 1.0)
    rgb = img[..., :3]
    srgb = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * np.power(rgb, 1 / 2.4) - 0.055)
    out = np.concatenate([srgb, img[..., 3:4]], axis=-1) if img.shape[-1] == 4 else srgb
    return np.ascontiguousarray(np.round(out * 255.0).astype(np.uint8))


def write_png(path: str | Path, rgba: Any, oiio: Any) -> Path:
    """Write linear ``rgba`` as an 8-bit sRGB PNG with the given OpenImageIO module.
    Raises OSError when any step fails (a full disk shows at the write or the close)."""
    pixels = to_srgb8(rgba)
    height, width, channels = pixels.shape
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    ok = False
    try:
        if not out.open(str(path), oiio.ImageSpec(width, height, channels, oiio.UINT8)):
            raise OSError(f"cannot write {path}: {out.geterror()}")
        ok = bool(out.write_image(pixels))
    finally:
        ok = bool(out.close()) and ok
    if not ok:
        raise OSError(f"cannot write {path}: {out.geterror() or oiio.geterror() or 'failed'}")
    verify_written(path, pixels.shape, oiio)
    return Path(path)


def verify_written(path: str | Path, shape: tuple[int, ...], oiio: Any) -> None:
    """Read the written image back: OpenImageIO's PNG writer reports no error when the
    disk is full (the file is then short or empty), so success is what can be read."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise OSError(f"cannot write {path}: the written file cannot be read back "
                      f"({oiio.geterror() or 'a full disk?'})")
    try:
        spec = inp.spec()
        got = inp.read_image(oiio.UINT8)
    finally:
        inp.close()
    if (spec.height, spec.width, spec.nchannels) != tuple(shape) or got is None:
        raise OSError(f"cannot write {path}: the written file is incomplete (a full disk?)")
