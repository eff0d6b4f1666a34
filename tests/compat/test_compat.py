"""Issue 10's leniencies (docs/compat.md): constructs that PRMan, BMRT, Aqsis or Pixie
accepted and rsl_bridge's checker used to reject. One small shader per leniency in this
folder; each line that must warn carries ``// expect: CODE...``. Each shader is checked
(the warnings on the annotated lines, no error), translated, compiled with Cycles' own OSL
compiler and, where it renders, rendered with Cycles and compared with the reference
evaluator (exact mode, 1 spp, OSL's test-suite tolerance)."""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import compile_osl, translate_file
from rsl_bridge.compare import compare

HERE = Path(__file__).parent
MATTE = HERE.parent / "shaders" / "matte.sl"
SHADERS = sorted(p for p in HERE.glob("*.sl"))
LIGHTS = {"ambient_L", "light_L_assign"}  # rendered as the rig's light on a matte plane
NOT_TRANSLATED: dict[str, str] = {}  # shaders a back end does not translate, and why
# leniencies whose OSL does not compile yet because of the writer (E4003): strict xfails
WRITER_BUGS: dict[str, str] = {}
_EXPECT = re.compile(r"//\s*expect:\s*(.*)$")
_CODE = re.compile(r"\b[EW]\d{4}\b")


def expected_codes(path: Path) -> Counter:
    """(line, code) -> count, from the shader's ``// expect:`` comments."""
    out: Counter = Counter()
    for n, line in enumerate(path.read_text().splitlines(), 1):
        m = _EXPECT.search(line)
        if m:
            out.update((n, c) for c in _CODE.findall(m.group(1)))
    return out


def reported_codes(tr) -> Counter:
    out: Counter = Counter()
    for d in tr.diagnostics:
        loc = tr.smap.locate(d.span.start) if d.span is not None else None
        out[(loc.line_col[0] if loc else 0, d.code)] += 1
    return out


def _param(path: Path, for_compile: bool = False):
    marks = []
    if for_compile and path.stem in WRITER_BUGS:
        marks.append(pytest.mark.xfail(reason=WRITER_BUGS[path.stem], strict=True))
    return pytest.param(path, id=path.stem, marks=marks)


@pytest.mark.parametrize("path", [_param(p) for p in SHADERS])
def test_leniency_warns_on_its_line_and_translates(path: Path) -> None:
    tr = translate_file(path)
    got = reported_codes(tr)
    want = expected_codes(path)
    assert want, "each compat shader names the warnings it must give"
    if path.stem in NOT_TRANSLATED:
        errors = [d.code for d in tr.diagnostics if d.is_error]
        assert errors == [NOT_TRANSLATED[path.stem]], errors
        got = Counter({k: v for k, v in got.items() if k[1].startswith("W")})
    else:
        assert tr.ok, [f"{d.code}: {d.message}" for d in tr.diagnostics]
    assert got == want


TRANSLATED = [p for p in SHADERS if p.stem not in NOT_TRANSLATED]


@pytest.mark.bpy
@pytest.mark.parametrize("path", [_param(p, for_compile=True) for p in TRANSLATED])
def test_translation_compiles_with_cycles(path: Path) -> None:
    tr = translate_file(path)
    assert tr.ok
    result = compile_osl(tr)
    assert result.ok, result.messages


def _rig(path: Path, tmp_path: Path) -> Path:
    """The test's rig file beside the light shader ``path``: the rig names the shader by
    a path relative to the rig's own folder."""
    if path.parent == HERE:
        return HERE / f"{path.stem}.toml"
    rig = path.parent / "rig.toml"
    rig.write_text((HERE / f"{path.stem}.toml").read_text())
    return rig


@pytest.mark.bpy
@pytest.mark.parametrize("path", [_param(p, for_compile=True) for p in TRANSLATED])
def test_cycles_matches_the_reference(path: Path, tmp_path: Path) -> None:
    if path.stem in LIGHTS:
        cmp = compare(MATTE, "plane", "exact", 1, 32, lights=_rig(path, tmp_path),
                      out_dir=tmp_path)
    elif (HERE / f"{path.stem}.toml").is_file():  # a rig with the named spaces it needs
        cmp = compare(path, "plane", "exact", 1, 32, lights=HERE / f"{path.stem}.toml",
                      out_dir=tmp_path)
    else:
        cmp = compare(path, "plane", "exact", 1, 32, out_dir=tmp_path)
    r = cmp.report
    assert r["hit_pixels"] > 100
    assert np.ptp(cmp.reference) > 0.05, "a blank picture passes nothing"
    assert r["passes"], f"max {r['max_abs_error']:.3g}"


def test_light_warnings_come_from_the_light_file() -> None:
    """The rig tests above render the lights; their warnings are the light file's own,
    and translating a surface under that rig reports them against the light's file and
    line (they were dropped, and an error was printed against the surface's lines)."""
    from rsl_bridge.diagnostics.render import render_all_text

    for stem, code in (("ambient_L", "W3008"), ("light_L_assign", "W3009")):
        tr = translate_file(HERE / f"{stem}.sl")
        assert [d.code for d in tr.diagnostics] == [code]
        lit = translate_file(MATTE, lights=HERE / f"{stem}.toml")
        assert lit.ok and [d.code for d in lit.diagnostics] == [code]
        text = render_all_text(lit.diagnostics, lit.smap)
        line = next(n for n, t in enumerate((HERE / f"{stem}.sl").read_text().splitlines(), 1)
                    if "expect:" in t and code in t)
        assert f"{stem}.sl:{line}:" in text and "matte.sl" not in text, text


@pytest.mark.bpy
def test_eye_space_renders_as_camera_space(tmp_path: Path) -> None:
    """An unknown space would render as the identity in both Cycles and the reference, and
    the two would agree: the "eye" shader must give what the "camera" one gives."""
    eye = HERE / "eye_space.sl"
    camera = tmp_path / "camera_space.sl"
    camera.write_text(eye.read_text().replace('"eye"', '"camera"'))
    a = compare(eye, "plane", "exact", 1, 24, out_dir=tmp_path / "eye")
    b = compare(camera, "plane", "exact", 1, 24, out_dir=tmp_path / "camera")
    assert b.report["warnings"] == []
    assert np.allclose(a.cycles, b.cycles, atol=1e-5)
    assert np.allclose(a.reference, b.reference, atol=1e-9)
    identity = tmp_path / "world_space.sl"
    identity.write_text(eye.read_text().replace('"eye"', '"world"'))
    c = compare(identity, "plane", "exact", 1, 24, out_dir=tmp_path / "world")
    assert not np.allclose(a.reference, c.reference, atol=1e-3)
    assert not np.allclose(a.cycles, c.cycles, atol=1e-3)


@pytest.mark.bpy
def test_assigned_L_is_the_direction_surfaces_see(tmp_path: Path) -> None:
    """Without its `L = ...` line the light lights the plane differently: both renderers
    use the assigned direction (they agree with each other in the rig test above)."""
    light = HERE / "light_L_assign.sl"
    plain = tmp_path / "light_L_assign.sl"
    plain.write_text("\n".join(line for line in light.read_text().splitlines()
                               if "L = Ps" not in line) + "\n")
    a = compare(MATTE, "plane", "exact", 1, 24, lights=_rig(light, tmp_path / "a"),
                out_dir=tmp_path / "a")
    b = compare(MATTE, "plane", "exact", 1, 24, lights=_rig(plain, tmp_path / "b"),
                out_dir=tmp_path / "b")
    assert a.report["passes"] and b.report["passes"]
    assert np.abs(a.reference - b.reference).max() > 0.05
    assert np.abs(a.cycles - b.cycles).max() > 0.05
