"""Every RSL program written anywhere in the test suite (the string constants of the test
files that define a shader, and every .sl file under tests/, translated as the file it is,
with its includes and its folder), in both modes: translation either succeeds or reports
diagnostics (never an internal error), and every OSL it writes compiles with Cycles' own
compiler. A compile failure here is a bug of the writer, never of the input."""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from rsl_bridge.api import Options, translate_file, translate_text

TESTS = Path(__file__).parent
SOURCES = ["test_parser.py", "test_sema.py", "test_diagnostics.py", "test_builtin_agreement.py",
           "test_reference_machine.py", "test_osl_backend.py", "test_extremes.py"]
SHADER = re.compile(r"\b(surface|displacement|light|volume|imager|class)\s+\w+\s*\(")


def corpus() -> list[str]:
    out: list[str] = []
    for name in SOURCES:
        tree = ast.parse((TESTS / name).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and SHADER.search(node.value) and "{" in node.value:
                out.append(node.value)
    return out


def shader_files() -> list[Path]:
    """The .sl files of the test suite (seed, shaders, compat, ...); a light shader file
    translates as the preview of its light."""
    return sorted(p for p in TESTS.rglob("*.sl") if "errors" not in p.parts)


def test_the_corpus_is_not_empty() -> None:
    assert len(corpus()) > 50
    assert len(shader_files()) > 20


@pytest.mark.bpy
def test_every_translation_of_the_corpus_compiles(tmp_path: Path) -> None:
    written = []
    for i, text in enumerate(corpus()):
        for mode in ("exact", "physical"):
            tr = translate_text(text, f"c{i}.sl", Options(mode=mode))
            if not tr.ok:
                assert any(d.is_error for d in tr.diagnostics), text[:200]
                continue
            path = tmp_path / f"c{i}_{mode}.osl"
            path.write_text(tr.osl or "")
            written.append((str(path), text))
    for i, file in enumerate(shader_files()):
        for mode in ("exact", "physical"):
            tr = translate_file(file, Options(mode=mode))
            if not tr.ok:
                assert any(d.is_error for d in tr.diagnostics), file
                continue
            path = tmp_path / f"f{i}_{file.stem}_{mode}.osl"
            path.write_text(tr.osl or "")
            written.append((str(path), str(file)))
    assert len(written) > 80
    script = ("import json, sys; import bpy, _cycles; print('RESULT ' + json.dumps("
              "{p: bool(_cycles.osl_compile(p, p + '.oso')) for p in sys.argv[1:]}))")
    proc = subprocess.run([sys.executable, "-c", script, *[p for p, _ in written]],
                          capture_output=True, text=True, timeout=600)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")), None)
    assert line is not None, proc.stderr[-3000:]
    results = json.loads(line[7:])
    failed = [(Path(p).name, text[:160]) for p, text in written if not results[p]]
    assert not failed, failed
