"""Render a RenderMan shader on a Blender scene, headless.

    blender -b scene.blend --python scripts/batch_render.py -- [options] FILE.sl OUT.png
    python scripts/batch_render.py -- --blend scene.blend [options] FILE.sl OUT.png
    blender -b --python scripts/batch_render.py -- --job JOB.toml [--resume]

The second form uses the ``bpy`` module (pip install bpy) instead of a Blender binary.
The shader is translated with the scene's own lights (exact mode: the lights drive its
sockets), put in a new material on the objects (``--object``, else the selected meshes,
else the scene's main mesh), and rendered with Cycles on the CPU with OSL at the scene's
settings (``--samples`` and ``--resolution`` override them) to an 8-bit PNG.

Options: --blend FILE  --mode exact|physical  -I DIR  -D NAME[=VALUE]  --shader NAME
         --object NAME (repeatable)  --samples N  --resolution N (square)

``--job JOB.toml`` runs a batch job (docs/batch.md, the same as ``rsl-bridge batch
JOB.toml``) inside this Blender process: one task after another, no per-render timeout
(there is no worker process to stop); ``--jobs`` and ``dask`` are not used here.
A displacement shader's material gets a grey diffuse surface (alone it renders black).
The PNG is rendered to a temporary name beside OUT.png and renamed into place; a render
whose pixels are all one colour gets a warning.
Exit status: 0 rendered, 1 the shader did not translate/compile or the render failed,
2 usage or I/O error (a missing file, an output that cannot be written). Messages go to
stderr, the output path to stdout.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def script_args(argv: list[str]) -> list[str]:
    """The arguments after ``--`` (Blender passes its own before it), else all but argv[0]."""
    return argv[argv.index("--") + 1:] if "--" in argv else argv[1:]


def run_job_file(args: list[str]) -> int | None:
    """``--job JOB.toml [--resume]``: the batch job in this process; None for other uses."""
    if "--job" not in args:
        return None
    p = argparse.ArgumentParser(prog="batch_render.py --job")
    p.add_argument("--job", required=True, metavar="JOB.toml")
    p.add_argument("--resume", action="store_true")
    try:
        opts = p.parse_args(args)
    except SystemExit as exc:
        return EXIT_USAGE if exc.code else EXIT_OK
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from rsl_bridge.batch.job import JobError, make_job, read_toml
    from rsl_bridge.batch.run import run_job

    try:
        job = make_job(read_toml(opts.job))
    except JobError as exc:
        return fail(str(exc), EXIT_USAGE)
    return run_job(job, resume=opts.resume, in_process=True)


def parse(args: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="batch_render.py", description="Render an RSL shader "
                                "on a Blender scene (see the module docstring).")
    p.add_argument("shader_file", metavar="FILE.sl")
    p.add_argument("output", metavar="OUT.png")
    p.add_argument("--blend", help="open this .blend first (needed with the bpy module)")
    p.add_argument("--mode", choices=("exact", "physical"), default="exact")
    p.add_argument("-I", dest="include", action="append", default=[], metavar="DIR")
    p.add_argument("-D", dest="define", action="append", default=[], metavar="NAME[=VALUE]")
    p.add_argument("--shader", help="which shader of the file")
    p.add_argument("--object", action="append", default=[], help="object(s) to shade")
    p.add_argument("--samples", type=int)
    p.add_argument("--resolution", type=int)
    return p.parse_args(args)


def fail(message: str, code: int) -> int:
    print(f"batch_render: error: {message}", file=sys.stderr)
    return code


def ensure_addon() -> None:
    """The add-on's operators: the installed extension's, or this checkout's."""
    import bpy

    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    if hasattr(bpy.types, "RSL_BRIDGE_OT_import_shader"):
        return
    from rsl_bridge.blender import register

    register()


def pick_objects(names: list[str]) -> list:
    import bpy

    from rsl_bridge.blender.render import shaded_object

    scene = bpy.context.scene
    if names:
        missing = [n for n in names if n not in scene.objects]
        if missing:
            raise LookupError(f"no object {', '.join(missing)} in scene '{scene.name}'")
        return [scene.objects[n] for n in names]
    selected = [o for o in scene.objects if o.select_get() and o.type == "MESH"]
    return selected or [shaded_object(scene)]


def give_surfaces(objects: list) -> int:
    """A grey diffuse surface for each material of ``objects`` whose Material Output has
    a displacement but no surface (a displacement shader alone renders black); returns
    how many were given one."""
    from rsl_bridge.blender.render import add_grey_surface, material_output

    count = 0
    materials = {slot.material for obj in objects for slot in obj.material_slots
                 if slot.material is not None}
    for material in materials:
        out = material_output(material.node_tree)
        if out.inputs["Displacement"].is_linked and not out.inputs["Surface"].is_linked:
            add_grey_surface(material)
            count += 1
    return count


def writable_target(output: Path) -> Path:
    """The temporary file the render goes to, beside ``output`` (renamed into place when
    the render wrote it). Raises OSError when the folder cannot be written."""
    output.parent.mkdir(parents=True, exist_ok=True)
    if output.is_dir():
        raise IsADirectoryError(21, "is a folder", str(output))
    tmp = output.with_name(f".{output.stem}.{os.getpid()}.tmp{output.suffix}")
    tmp.write_bytes(b"")
    return tmp


def uniform_image(path: Path) -> bool:
    """Whether every pixel of the PNG at ``path`` has the same colour (an all-black render
    is a broken material, not a picture). Read with the OpenImageIO bundled with bpy."""
    import numpy as np

    from rsl_bridge.blender.render import setup_osl_path

    setup_osl_path()
    import OpenImageIO

    pixels = np.asarray(OpenImageIO.ImageBuf(str(path)).get_pixels(OpenImageIO.FLOAT))
    return pixels.size > 0 and float(np.ptp(pixels[..., :3])) == 0.0


def render_png(scene, output: Path) -> float:
    import bpy

    settings = scene.render.image_settings
    settings.media_type = "IMAGE"
    settings.file_format = "PNG"
    settings.color_mode = "RGBA"
    settings.color_depth = "8"
    scene.render.filepath = str(output)
    scene.render.use_file_extension = False
    start = time.perf_counter()
    bpy.ops.render.render(write_still=True, scene=scene.name)
    return time.perf_counter() - start


def run(opts: argparse.Namespace) -> int:
    import bpy

    source = Path(opts.shader_file)
    if not source.is_file():
        return fail(f"cannot read {source}", EXIT_USAGE)
    if opts.blend:
        if not Path(opts.blend).is_file():
            return fail(f"cannot read {opts.blend}", EXIT_USAGE)
        bpy.ops.wm.open_mainfile(filepath=str(Path(opts.blend).resolve()), load_ui=False)
    ensure_addon()
    scene = bpy.context.scene
    try:
        objects = pick_objects(opts.object)
    except (LookupError, ValueError) as exc:
        return fail(str(exc), EXIT_USAGE)
    for obj in scene.objects:
        obj.select_set(obj in objects)
    bpy.context.view_layer.objects.active = objects[0]
    try:
        bpy.ops.rsl_bridge.import_shader(
            filepath=str(source.resolve()), mode=opts.mode, include_dirs=";".join(opts.include),
            defines=" ".join(opts.define), shader=opts.shader or "", target="NEW")
    except RuntimeError as exc:  # the operator reported errors; print the whole diagnostics
        from rsl_bridge.blender.importer import DIAGNOSTICS_TEXT

        text = bpy.data.texts.get(DIAGNOSTICS_TEXT)
        if text is not None:
            print(text.as_string(), file=sys.stderr)
        return fail(f"{source} was not translated: {str(exc).splitlines()[-1]}", EXIT_FAILED)
    if opts.samples:
        scene.cycles.samples = opts.samples
    if opts.resolution:
        scene.render.resolution_x = scene.render.resolution_y = opts.resolution
        scene.render.resolution_percentage = 100
    if give_surfaces(objects):
        print("batch_render: a displacement shader: the material gets a grey diffuse surface",
              file=sys.stderr)
    output = Path(opts.output).resolve()
    try:
        tmp = writable_target(output)
    except OSError as exc:
        return fail(f"cannot write {output}: {exc.strerror or exc}", EXIT_USAGE)
    try:
        seconds = render_png(scene, tmp)
        if not tmp.is_file() or tmp.stat().st_size == 0:
            return fail(f"the render wrote no {output}", EXIT_FAILED)
        if uniform_image(tmp):
            print(f"batch_render: warning: every pixel of {output.name} has the same colour",
                  file=sys.stderr)
        os.replace(tmp, output)
    except OSError as exc:
        return fail(f"cannot write {output}: {exc.strerror or exc}", EXIT_USAGE)
    finally:
        tmp.unlink(missing_ok=True)
    print(f"batch_render: {source.name} on '{scene.name}' -> {output} in {seconds:.2f} s",
          file=sys.stderr)
    print(output)
    return EXIT_OK


def main(argv: list[str]) -> int:
    job_code = run_job_file(script_args(argv))
    if job_code is not None:
        return job_code
    try:
        opts = parse(script_args(argv))
    except SystemExit as exc:
        return EXIT_USAGE if exc.code else EXIT_OK
    try:
        import bpy  # noqa: F401  (inside Blender it is there; else the bpy module)
    except ImportError:
        return fail("needs Blender (blender -b --python) or the bpy module", EXIT_USAGE)
    try:
        return run(opts)
    except Exception as exc:  # headless runs end with a non-zero exit on any exception
        import traceback

        traceback.print_exc()
        return fail(str(exc), EXIT_FAILED)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
