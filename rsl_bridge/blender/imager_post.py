"""An RSL imager shader run on Blender's render result, after a render (bpy).

Contract
--------
:func:`run_imager` saves the ``Render Result`` image as a linear float EXR (the scene's
output format is switched to 32-bit multilayer OpenEXR for that one save and restored:
its Combined pass is the render's RGBA), reads it
with the OpenImageIO bundled with bpy (``scenes._oiio``: never the PyPI one in this
process, docs/cycles.md), runs the imager over it with the reference evaluator
(``reference/imager.py``: the same pixels as ``rsl-bridge imager`` on the render's EXR)
and stores the result, RGBA float, in the image :data:`RESULT_IMAGE` (created or
replaced; Blender's image rows run bottom to top). Messages (the shader's diagnostics,
what was done) go to the importer's :class:`~rsl_bridge.blender.importer.Log`. Nothing
is created when the shader does not check or there is no render result.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import bpy
import numpy as np

RESULT_IMAGE = "RSL Imager Result"


def _render_rgba(scene: bpy.types.Scene) -> np.ndarray | None:
    """The render result as (H, W, 4) float32 RGBA, row 0 at the top (None: no render)."""
    from ..imageio import read_passes
    from .scenes import _oiio

    result = bpy.data.images.get("Render Result")
    if result is None:
        return None
    fmt = scene.render.image_settings
    keys = [k for k in ("media_type", "file_format", "color_depth") if hasattr(fmt, k)]
    saved = [getattr(fmt, k) for k in keys]
    with tempfile.TemporaryDirectory(prefix="rsl_bridge_imager_") as tmp:
        path = Path(tmp) / "render.exr"
        try:  # a 32-bit multilayer EXR: linear, with the Combined pass (RGBA)
            if "media_type" in keys:
                fmt.media_type = "MULTI_LAYER_IMAGE"
            fmt.file_format, fmt.color_depth = "OPEN_EXR_MULTILAYER", "32"
            result.save_render(str(path), scene=scene)
        except (RuntimeError, TypeError):
            return None
        finally:
            for k, v in zip(keys, saved, strict=True):
                setattr(fmt, k, v)
        if not path.exists():
            return None
        passes = read_passes(path, _oiio())
    from ..reference.imager import as_rgba

    img = passes.get("Combined", next(iter(passes.values()), None))
    return None if img is None else as_rgba(img)


def store_result(rgba: np.ndarray) -> bpy.types.Image:
    """``rgba`` (row 0 at the top) as the float image :data:`RESULT_IMAGE`."""
    h, w = rgba.shape[:2]
    old = bpy.data.images.get(RESULT_IMAGE)
    if old is not None:
        bpy.data.images.remove(old)
    image = bpy.data.images.new(RESULT_IMAGE, w, h, alpha=True, float_buffer=True)
    image.colorspace_settings.name = "Linear Rec.709"
    image.pixels.foreach_set(np.ascontiguousarray(rgba[::-1], np.float32).ravel())
    image.update()
    return image


def run_imager(context: bpy.types.Context, path: str, log) -> bpy.types.Image | None:
    """Run the imager in ``path`` over the render result (see the module docstring)."""
    from ..cli_imager import _load_imager
    from ..diagnostics import Reporter
    from ..pipeline import Options
    from ..reference.imager import apply_imager
    from ..reference.machine import EvalError

    rep = Reporter()
    shader, _smap = _load_imager(bpy.path.abspath(path), Options(), None, rep)

    def flush() -> None:
        for d in rep.items:
            (log.error if d.is_error else log.warning)(f"{d.code}: {d.message}")

    if shader is None:
        flush()
        return None
    rgba = _render_rgba(context.scene)
    if rgba is None:
        log.error("there is no render result to run the imager on: render first (F12)")
        return None
    try:
        out = apply_imager(shader, rgba, reporter=rep)
    except (EvalError, ValueError) as exc:
        flush()
        if not rep.items:
            log.error(str(exc))
        return None
    flush()
    image = store_result(out)
    log.info(f"imager '{shader.name}' ran on the {rgba.shape[1]}x{rgba.shape[0]} render "
             f"result: image '{RESULT_IMAGE}'")
    return image
