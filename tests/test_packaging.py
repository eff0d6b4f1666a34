"""The package stands alone: a built wheel, installed into a fresh virtual environment
(not an editable checkout), translates a shader and Cycles compiles the result; the
version the README and the manifest state agree; every subpackage is in the wheel."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_every_subpackage_and_data_file_is_packaged() -> None:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]
    listed = set(cfg["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for p in (ROOT / "rsl_bridge").rglob("__init__.py")}
    assert found <= listed, f"not in pyproject's packages: {sorted(found - listed)}"
    assert cfg["setuptools"]["package-dir"]["rsl_bridge.osl_templates"] == "osl_templates"
    assert list((ROOT / "rsl_bridge" / "ir").glob("*.sl"))


def test_readme_and_manifest_agree_on_the_blender_version() -> None:
    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text(encoding="utf-8"))
    major_minor = ".".join(manifest["blender_version_min"].split(".")[:2])
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    stated = set(re.findall(r"Blender (\d+\.\d+)\+", readme))
    assert stated == {major_minor}, (stated, manifest["blender_version_min"])


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("bpy") is None, reason="needs the bpy module")
def test_wheel_in_a_fresh_venv_translates_and_compiles(tmp_path: Path) -> None:
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist),
                    str(ROOT)], check=True, cwd=tmp_path, capture_output=True)
    (wheel,) = dist.glob("rsl_bridge-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "rsl_bridge/osl_templates/rsl_prelude.osl.h" in names
    assert "rsl_bridge/ir/stdlib.sl" in names and "rsl_bridge/ir/stdlights.sl" in names
    venv = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    # the fresh venv's own: a PYTHONPATH naming a checkout (a developer's worktree) would
    # put that copy before the wheel's
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index",
                    str(wheel)], check=True, capture_output=True, env=env)
    # numpy and bpy come from this environment's site-packages, appended after the
    # fresh one's (a path line in a .pth file: its own .pth files, among them the
    # editable install's finder, are not processed)
    fresh_site = subprocess.run([str(python), "-c", "import sysconfig; "
                                 "print(sysconfig.get_paths()['purelib'])"],
                                check=True, capture_output=True, text=True,
                                env=env).stdout.strip()
    Path(fresh_site, "outer_site.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    shader = ROOT / "tests" / "seed" / "plastic.sl"
    code = ("import sys, rsl_bridge; from rsl_bridge.api import translate_file, compile_osl; "
            f"tr = translate_file({str(shader)!r}); res = compile_osl(tr); "
            "print(rsl_bridge.__file__); print(tr.ok, res.ok, len(tr.osl or ''))")
    out = subprocess.run([str(python), "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    where, status = out.stdout.strip().splitlines()[-2:]
    assert where.startswith(fresh_site), where  # the wheel's copy, not the checkout
    ok, compiled, size = status.split()
    assert ok == "True" and compiled == "True" and int(size) > 1000, out.stdout


def test_the_extension_entry_imports_on_its_own() -> None:
    """pytest imports the checkout's __init__.py on its own (no package) when the
    folder's name is not a Python name (a clone into ``mktemp -d``, ``rsl_bridge-main``):
    it must import without error, and define the add-on's hooks only as a package."""
    spec = importlib.util.spec_from_file_location("__init__", ROOT / "__init__.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert not hasattr(module, "register")
