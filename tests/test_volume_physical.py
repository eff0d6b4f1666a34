"""An atmosphere in physical mode (rsl_bridge/ir/fogmap.py): RISpec's exponential fog
becomes a homogeneous Cycles medium (absorption 1/distance, emission background /
distance, seen by camera rays only) and the surface's own shader lights through it;
the error against the reference (the RSL fog, exact) is measured here and in
bench/volume_physical.py. A noise volume that marches its extinction function becomes
an OSL volume shader (rsl_bridge/osl/medium.py); other volume shaders are E4018 in
physical mode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, compile_osl, translate_file, translate_text
from rsl_bridge.ir.fogmap import homogeneous_fog, marched_medium
from rsl_bridge.pipeline import front_end_path, front_end_text, lower_front

TESTS = Path(__file__).parent
FOG = TESTS / "shaders" / "volume" / "fog.sl"
DEPTHCUE = TESTS / "shaders" / "volume" / "depthcue.sl"
MATTE = TESTS / "shaders" / "matte.sl"
SMOKE = TESTS / "shaders" / "volume" / "smoke.sl"
FOGGY = {"fog_distance": 6.0, "fog_background": (0.3, 0.4, 0.5)}


def _volume(path_or_text: Path | str):
    fe = (front_end_path(path_or_text) if isinstance(path_or_text, Path)
          else front_end_text(path_or_text, "v.sl"))
    (sh,) = lower_front(fe)
    return sh


def test_the_exponential_fog_is_a_homogeneous_medium() -> None:
    fog = homogeneous_fog(_volume(FOG))
    assert fog.sigma == 1.0 and fog.background == (0.0, 0.0, 0.0)
    fog = homogeneous_fog(_volume(FOG), {"distance": 4.0, "background": (0.5, 0.25, 1.0)})
    assert fog.sigma == 0.25 and fog.emission == (0.125, 0.0625, 0.25)
    dense = homogeneous_fog(_volume("volume thick(float k = 3; color c = 0.5) {\n"
                                    "  float a = 1 - exp(-length(I) * k);\n"
                                    "  Ci = mix(Ci, c, a); }"))
    assert dense.sigma == 3.0 and dense.background == (0.5, 0.5, 0.5)


@pytest.mark.parametrize(("text", "says"), [
    (DEPTHCUE, "d is not 1 - exp(-length(I) / D)"),
    (DEPTHCUE, "(as a marched volume) it has no single extinction function"),
    ("volume v(float k = 1) { float d = 1 - exp(-length(I) / k);\n"
     "  Ci = mix(Ci, color(xcomp(P), 0, 0), d); }", "not a constant"),
    ("volume v() { float d = 0.5; Ci = mix(Ci, 0, d); Oi = Oi; }", "d is not"),
    ("volume v() { Ci *= 0.5; }", "its body is not the exponential fog's"),
    ("volume v(float k = 0) { float d = 1 - exp(-length(I) / k);\n"
     "  Ci = mix(Ci, 1, d); }", "constant D > 0"),
])
def test_what_is_not_an_exponential_fog_is_named(text, says: str) -> None:
    marched = says.startswith("(as a marched volume) ")
    got = (marched_medium if marched else homogeneous_fog)(_volume(text))
    assert isinstance(got, str) and says.removeprefix("(as a marched volume) ") in got


def test_physical_mode_writes_the_surface_and_maps_the_fog() -> None:
    tr = translate_file(MATTE, Options(mode="physical", atmosphere=FOG, params=FOGGY))
    assert tr.ok and tr.volume is not None
    assert tr.volume.sigma == pytest.approx(1 / 6) and tr.volume.background == (0.3, 0.4, 0.5)
    assert "diffuse(Nf)" in tr.osl and "exp(" not in tr.osl  # the fog is Cycles' medium
    # the reference evaluates the surface with the RSL fog attached (exact semantics)
    assert "fog_distance" in {p.var.name for p in tr.shader.params}
    assert "fog_distance" not in tr.osl
    bad = translate_file(MATTE, Options(mode="physical", atmosphere=DEPTHCUE))
    assert [d.code for d in bad.diagnostics if d.is_error] == ["E4018"]
    assert "depthcue" in bad.diagnostics[-1].message
    assert "as a marched noise volume, it has no single" in bad.diagnostics[-1].message
    exact = translate_text("surface s() { Ci = 1; }", "s.sl", Options(atmosphere=DEPTHCUE))
    assert exact.ok and exact.volume is None


@pytest.mark.bpy
@pytest.mark.parametrize("distance", [6.0, 2.0])
def test_the_physical_fog_matches_the_rsl_fog(distance: float, tmp_path: Path) -> None:
    """Over the plane's pixels the Cycles medium gives the RSL fog within 1e-3 (measured
    at 64 x 64, 1 sample: max 5.9e-4 at distance 6, 3.1e-4 at 2, about 1e-3 relative:
    Cycles' camera rays start at the clip distance, 0.01, not at the eye). Where no
    surface is hit the medium still fogs the ray (RSL applies an atmosphere to surfaces
    only): those pixels are the background colour."""
    from rsl_bridge.compare import compare
    from rsl_bridge.scenes import get_scene, shade_scene

    params = {"fog_distance": distance, "fog_background": (0.3, 0.4, 0.5)}
    cmp = compare(MATTE, "plane", "physical", 1, 64, out_dir=tmp_path,
                  options=Options(atmosphere=FOG, params=params))
    hit = shade_scene(get_scene("plane"), 64, 64)["hit"]
    diff = np.abs(cmp.cycles - cmp.reference)[hit]
    assert diff.max() < 1e-3, diff.max()
    fogged = cmp.reference[hit]
    assert (fogged[:, 2] - fogged[:, 0]).min() > 0.05  # the grey plane takes the fog's blue
    assert np.allclose(cmp.cycles[~hit], (0.3, 0.4, 0.5), atol=1e-3)


def test_a_marched_noise_volume_becomes_an_osl_medium() -> None:
    """smoke.sl marches its extinction() along the eye ray; physical mode writes that
    function as a Cycles volume shader: absorption f(P), emission f(P) smokecolor."""
    medium = marched_medium(_volume(SMOKE))
    assert medium.function.name == "extinction" and medium.background == (0.55, 0.6, 0.7)
    tr = translate_file(MATTE, Options(mode="physical", atmosphere=SMOKE,
                                       params={"smoke_density": 0.15}))
    assert tr.ok and tr.volume is not None and tr.volume.osl is not None
    osl = tr.volume.osl
    assert osl.startswith('#include "stdcycles.h"')
    assert "Cout = g.Oi[0] * absorption() + g.Ci * emission();" in osl
    assert "float smoke_density = 0.15" in osl and "noise(p * smoke_freq)" in osl
    assert compile_osl(osl).ok
    assert "while" not in tr.osl and "diffuse(Nf)" in tr.osl


@pytest.mark.bpy
def test_the_physical_smoke_converges_to_the_rsl_smoke(tmp_path: Path) -> None:
    """Cycles ray-marches the medium (biased volumes) and samples it per pixel; the RSL
    shader marches its own midpoint steps. Measured over the plane's interior (64 px):
    RMS 0.030 / 0.0086 / 0.0059 at 1 / 16 / 64 spp, mean 0.002-0.0035 (bench/
    volume_physical.py); bound at 16 spp: RMS 0.02, |mean| 0.01."""
    import sys

    from rsl_bridge.compare import compare
    from rsl_bridge.scenes import get_scene, shade_scene

    sys.path.insert(0, str(TESTS.parent / "bench"))
    from volume_physical import interior

    cmp = compare(MATTE, "plane", "physical", 16, 64, out_dir=tmp_path,
                  options=Options(atmosphere=SMOKE, params={"smoke_density": 0.15}))
    hit = interior(shade_scene(get_scene("plane"), 64, 64)["hit"], 2)
    diff = (cmp.cycles - cmp.reference)[hit]
    assert np.sqrt((diff ** 2).mean()) < 0.02 and abs(diff.mean()) < 0.01
    assert np.ptp(cmp.reference[hit][:, 2]) > 0.02  # the smoke varies over the plane
