"""The shader library browser: a folder of .sl files scanned and translated, thumbnails
rendered headless on the sphere (a child bpy process each) and cached by content, the
first diagnostic of a failing file, search, and import on click in a bpy session. This
process never imports bpy (it reads the PNGs with the PyPI OpenImageIO)."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from blender_session import OPERATOR_CALL

from rsl_bridge.blender import library

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "tests" / "seed"

needs_bpy = pytest.mark.skipif(importlib.util.find_spec("bpy") is None,
                               reason="bpy is not installed in this Python")


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("library")
    shelf = root / "shelf"
    (shelf / "more").mkdir(parents=True)
    shutil.copy(SEED / "plastic.sl", shelf / "plastic.sl")
    shutil.copy(SEED / "ramp.sl", shelf / "more" / "ramp.sl")
    shutil.copy(SEED / "errors" / "ward_c1.sl", shelf / "ward_c1.sl")
    return shelf


def read_png(path: str) -> np.ndarray:
    import OpenImageIO

    return np.asarray(OpenImageIO.ImageBuf(path).get_pixels(OpenImageIO.FLOAT))


def test_scan_translates_and_reports_the_first_diagnostic(folder: Path) -> None:
    entries = {e.name: e for e, _tr in library.scan(folder)}
    assert sorted(entries) == ["plastic", "ramp", "ward_c1"]
    assert entries["plastic"].ok and entries["plastic"].kind == "surface"
    assert entries["ramp"].shader == "RampShader"
    bad = entries["ward_c1"]
    assert not bad.ok
    assert "ward_c1.sl:25:14: error[E3001]: use of undeclared identifier 'C1'" in bad.message


def test_search_matches_every_word() -> None:
    entries = [library.LibraryEntry("/a/plastic.sl", "plastic", "plastic", "surface"),
               library.LibraryEntry("/a/ramp.sl", "ramp", "RampShader", "surface"),
               library.LibraryEntry("/a/spot.sl", "spot", "spot", "light")]
    assert [e.name for e in library.search(entries, "PLAS")] == ["plastic"]
    assert [e.name for e in library.search(entries, "surface ramp")] == ["ramp"]
    assert [e.name for e in library.search(entries, "light")] == ["spot"]
    assert len(library.search(entries, "")) == 3


def test_sheet_command_rejects_a_missing_folder(tmp_path: Path, capsys) -> None:
    assert library.main([str(tmp_path / "nope"), "-o", str(tmp_path / "x.png")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


@pytest.mark.bpy
@needs_bpy
def test_thumbnails_are_rendered_then_cached_by_content(folder: Path, tmp_path: Path) -> None:
    if importlib.util.find_spec("OpenImageIO") is None:
        pytest.skip("the PyPI OpenImageIO is not installed")
    cache = tmp_path / "cache"
    seen: list[tuple[int, int]] = []
    first = library.build_thumbnails(library.scan(folder), cache, 48,
                                     lambda d, t, e: seen.append((d, t)))
    assert seen == [(1, 3), (2, 3), (3, 3)]
    by = {e.name: e for e in first}
    assert by["ward_c1"].thumbnail is None
    for name in ("plastic", "ramp"):
        e = by[name]
        assert e.ok and not e.cached and e.thumbnail and Path(e.thumbnail).parent == cache
        img = read_png(e.thumbnail)
        assert img.shape == (48, 48, 4)
        hit = img[..., 3] > 0.5
        assert 200 < hit.sum() < 48 * 48  # the sphere, not the whole frame
        assert img[..., :3][hit].max() > 0.3 and np.ptp(img[..., :3][hit]) > 0.1
    again = {e.name: e for e in library.build_thumbnails(library.scan(folder), cache, 48)}
    assert again["plastic"].cached and again["ramp"].cached
    assert again["plastic"].thumbnail == by["plastic"].thumbnail
    # an edited file is a new thumbnail; the unchanged one stays cached
    src = folder / "plastic.sl"
    src.write_text(src.read_text().replace("Kd=.5", "Kd=.9"))
    edited = {e.name: e for e in library.build_thumbnails(library.scan(folder), cache, 48)}
    assert not edited["plastic"].cached and edited["ramp"].cached
    assert edited["plastic"].thumbnail != by["plastic"].thumbnail
    brighter = read_png(edited["plastic"].thumbnail)[..., :3].mean()
    assert brighter > read_png(by["plastic"].thumbnail)[..., :3].mean()
    sheet = library.contact_sheet(list(edited.values()), tmp_path / "sheet.png",
                                  __import__("OpenImageIO"), 48)
    assert read_png(str(sheet)).shape[2] == 3


SESSION = r'''
import json, sys
ROOT, FOLDER = sys.argv[1:3]
sys.path.insert(0, ROOT)
import bpy
import rsl_bridge
rsl_bridge.register()
from rsl_bridge.blender import browser, ui

''' + OPERATOR_CALL + r'''

class Layout:
    calls = []
    def __getattr__(self, name):
        def call(*args, **kw):
            if name == "prop":
                assert hasattr(args[0], args[1]), args[1]
            if name == "operator":
                assert hasattr(bpy.types, "RSL_BRIDGE_OT_" + args[0].split(".", 1)[1]), args[0]
            if name == "template_list":
                assert hasattr(bpy.types, args[0]), args[0]
            Layout.calls.append(name)
            return self
        return call

out = {}
bpy.ops.wm.open_mainfile(filepath=ROOT + "/sample_blends/sphere.blend")
scene = bpy.context.scene
lib = scene.rsl_library
lib.folder = FOLDER
out["scan"] = op(bpy.ops.rsl_bridge.library_scan)
out["items"] = [[i.name, i.ok, bool(i.thumbnail), i.message[:80]] for i in lib.items]
out["status"] = lib.status
lib.search = "ramp"
out["visible_ramp"] = [lib.items[k].name for k in browser.visible(lib)]
lib.search = ""
names = [i.name for i in lib.items]
out["import_ok"] = op(bpy.ops.rsl_bridge.library_import, index=names.index("plastic"))
mat = scene.objects["sphere"].active_material
out["node"] = [n.label for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeScript"]
out["import_bad"] = op(bpy.ops.rsl_bridge.library_import, index=names.index("ward_c1"))
ui.draw_library(Layout(), bpy.context)
item = lib.items[names.index("ward_c1")]
ui.RSL_UL_library.draw_item(None, bpy.context, Layout(), lib, item, 0, lib, "active", 0)
out["drawn"] = Layout.calls
print("RESULT" + json.dumps(out))
'''


@pytest.mark.bpy
@needs_bpy
def test_browser_scans_shows_and_imports(folder: Path, tmp_path: Path) -> None:
    env = dict(os.environ, RSL_BRIDGE_THUMBNAIL_CACHE=str(tmp_path / "cache"))
    proc = subprocess.run([sys.executable, "-c", SESSION, str(ROOT), str(folder)],
                          capture_output=True, text=True, timeout=400, cwd=tmp_path, env=env)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")), None)
    assert proc.returncode == 0 and line, proc.stdout[-2000:] + proc.stderr[-3000:]
    out = json.loads(line[len("RESULT"):])
    assert out["scan"] == ["FINISHED"]
    items = {name: rest for name, *rest in out["items"]}
    assert items["plastic"][:2] == [True, True] and items["ramp"][:2] == [True, True]
    assert items["ward_c1"][:2] == [False, False] and "error[E3001]" in items["ward_c1"][2]
    assert out["status"] == "3 shader(s), 1 failing; thumbnails ready"
    assert out["visible_ramp"] == ["ramp"]
    assert out["import_ok"] == ["FINISHED"] and out["node"] == ["RSL: plastic"]
    (bad,) = out["import_bad"]
    assert bad.startswith("ERROR: ") and "does not translate" in bad and "E3001" in bad
    assert "template_list" in out["drawn"] and "operator" in out["drawn"]
    assert sorted(os.listdir(tmp_path / "cache")) and all(
        p.endswith(".png") for p in os.listdir(tmp_path / "cache"))
