"""``make demo``: translate the sample shaders and render them headless with Cycles.

Writes, under ``--out`` (default demo_out/):
- ``osl/<shader>.<mode>.osl``: the translations;
- ``renders/<shader>.<scene>.<mode>.png``: each render (exact mode at 1 sample per
  pixel, physical mode at ``--physical-spp``);
- ``contact_sheet.png``: every shader on the plane and the sphere, exact and physical.

This process imports no bpy: each render runs in a child process
(``rsl_bridge.blender.client``). Exit 0 when every shader rendered, 1 otherwise.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .api import Options, translate_file
from .diagnostics.render import render_all_text

ROOT = Path(__file__).resolve().parents[1]
SHADERS = sorted((ROOT / "tests" / "seed").glob("*.sl")) + [ROOT / "tests" / "shaders" /
                                                           "matte.sl"]
COLUMNS = (("plane", "exact"), ("sphere", "exact"), ("sphere", "physical"))


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="rsl_bridge.demo", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="demo_out", help="output folder (default demo_out)")
    p.add_argument("--size", type=int, default=128, help="image size in pixels (128)")
    p.add_argument("--physical-spp", type=int, default=32, help="physical-mode samples")
    return p.parse_args(argv)


def render_one(path: Path, scene: str, mode: str, args, out: Path) -> np.ndarray | None:
    from .blender.client import RenderError, render_subprocess

    tr = translate_file(path, Options(mode=mode))
    if not tr.ok or tr.osl is None:
        print(render_all_text(tr.diagnostics, tr.smap), file=sys.stderr)
        return None
    name = f"{path.stem}.{mode}"
    (out / "osl").mkdir(parents=True, exist_ok=True)
    (out / "osl" / f"{name}.osl").write_text(tr.osl)
    spp = 1 if mode == "exact" else args.physical_spp
    work = out / "work" / f"{path.stem}.{scene}.{mode}"
    try:
        result = render_subprocess(tr.osl, scene, tr.rig, resolution=args.size, samples=spp,
                                   out_dir=work, passes=True)
    except RenderError as exc:
        print(f"  render failed: {exc}", file=sys.stderr)
        return None
    rgb = np.asarray(result["combined"])[..., :3]
    save_png(out / "renders" / f"{path.stem}.{scene}.{mode}.png", rgb)
    return rgb


def save_png(path: Path, rgb: np.ndarray) -> None:
    """Linear ``rgb`` as an 8-bit sRGB PNG (the Standard view transform), with the PyPI
    OpenImageIO: this process imports no bpy."""
    import OpenImageIO as oiio

    from .imageio import write_png

    path.parent.mkdir(parents=True, exist_ok=True)
    write_png(path, rgb, oiio)


def label(buf, x: int, y: int, text: str) -> None:
    import OpenImageIO as oiio

    if not oiio.ImageBufAlgo.render_text(buf, x, y, text, 14, "", [1.0, 1.0, 1.0]):
        oiio.geterror()  # no font on this machine: the sheet stays without labels


def contact_sheet(images: dict[tuple[str, str, str], np.ndarray], size: int, path: Path) -> None:
    import OpenImageIO as oiio

    head, left, pad = 28, 150, 4
    rows = [p.stem for p in SHADERS]
    width = left + len(COLUMNS) * (size + pad)
    height = head + len(rows) * (size + pad)
    sheet = np.full((height, width, 3), 0.08, dtype=np.float32)
    for r, name in enumerate(rows):
        for c, (scene, mode) in enumerate(COLUMNS):
            img = images.get((name, scene, mode))
            if img is None:
                continue
            y, x = head + r * (size + pad), left + c * (size + pad)
            sheet[y:y + size, x:x + size] = np.clip(img, 0, 1)
    spec = oiio.ImageSpec(width, height, 3, oiio.FLOAT)
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(), np.ascontiguousarray(sheet))
    for c, (scene, mode) in enumerate(COLUMNS):
        label(buf, left + c * (size + pad) + 4, 20, f"{scene}, {mode}")
    for r, name in enumerate(rows):
        label(buf, 6, head + r * (size + pad) + size // 2, name)
    save_png(path, buf.get_pixels(oiio.FLOAT))


def main(argv: list[str] | None = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(p, scene, mode) for p in SHADERS for scene, mode in COLUMNS]
    images: dict[tuple[str, str, str], np.ndarray] = {}
    failed = 0
    start = time.perf_counter()
    for n, (path, scene, mode) in enumerate(jobs, 1):
        t0 = time.perf_counter()
        print(f"[{n}/{len(jobs)}] {path.name} on {scene}, {mode} mode ...", end=" ", flush=True)
        img = render_one(path, scene, mode, args, out)
        if img is None:
            failed += 1
            print("FAILED")
            continue
        images[(path.stem, scene, mode)] = img
        print(f"{time.perf_counter() - t0:.1f} s")
    sheet = out / "contact_sheet.png"
    contact_sheet(images, args.size, sheet)
    total = time.perf_counter() - start
    print(f"{len(images)} renders in {total:.0f} s; contact sheet: {sheet}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
