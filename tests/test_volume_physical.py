"""An atmosphere in physical mode (rsl_bridge/ir/fogmap.py): RISpec's exponential fog
becomes a homogeneous Cycles medium (absorption 1/distance, emission background /
distance, seen by camera rays only) and the surface's own shader lights through it;
the error against the reference (the RSL fog, exact) is measured here and in
bench/volume_physical.py. A noise volume that marches its extinction function becomes
an OSL volume shader (rsl_bridge/osl/medium.py). A volume affine in Ci (RISpec's
depthcue) is folded into the surface's closure for camera rays (rsl_bridge/ir/affine.py);
other volume shaders are E4018 in physical mode."""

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
    exact = translate_text("surface s() { Ci = 1; }", "s.sl", Options(atmosphere=DEPTHCUE))
    assert exact.ok and exact.volume is None


def test_a_volume_that_fits_no_mapping_is_e4018(tmp_path: Path) -> None:
    desat = tmp_path / "desat.sl"
    desat.write_text("volume desat(float k = 0.5)\n{\n    float y = comp(Ci, 1);\n"
                     "    Ci = mix(Ci, color(y), k);\n}\n")
    bad = translate_file(MATTE, Options(mode="physical", atmosphere=desat))
    assert [d.code for d in bad.diagnostics if d.is_error] == ["E4018"]
    msg = bad.diagnostics[-1].message
    assert "desat" in msg and "as a marched noise volume, it has no single" in msg
    assert "as a blend affine in Ci, line 3: Ci is passed to comp()" in msg
    assert bad.osl is None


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


@pytest.mark.parametrize(("body", "says"), [
    ("Ci = mix(Ci, c, clamp(depth(P) * 10, 0, 1)); Oi = mix(Oi, 1, 0.5);", None),
    ("Ci *= 0.5; Ci += c * 0.1; if (depth(P) > 0.5) Ci = -Ci + c; Oi = Oi * Oi;", None),
    ("color x = Ci; float i; for (i = 0; i < 3; i += 1) x = x * 0.5 + c; Ci = x;", None),
    ("Ci = depth(P) > 0.5 ? Ci / 2 : c - Ci;", None),
    ("Ci = Ci * Ci;", "Ci is multiplied by itself"),
    ("Ci = c / Ci;", "Ci is multiplied by itself or divides"),
    ("if (comp(Ci, 0) > 0.5) Ci = c;", "Ci is passed to comp()"),
    ("Oi = Ci;", "Oi depends on Ci"),
    ("float y = 0; color x = Ci; if (x == c) y = 1; Ci = y;", "Ci is compared"),
    ("Ci = mix(c, 0, Ci);", "Ci is the weight of a mix()"),
    ("P = P + 1; Ci = Ci * 0.5;", "it writes P"),
    ("Ci = 0.5 * Ci; return;", "it returns early"),
    ("Ci = pow(Ci, 2);", "Ci is passed to pow()"),
    ("c *= 2; Ci = mix(Ci, c, 0.5);", "it assigns its parameter 'c'"),
    ("float k = 0; color x = Ci; while (k < 2) { k += 1; x = mix(x, c, 0.5); }\n"
     "Ci = x;", None),
    ("float k = 0; color x = 0, y = 0; while (k < 2) { k += 1; y = x * x; x = Ci; }\n"
     "Ci = y;", "Ci is multiplied by itself"),
])
def test_what_is_affine_in_ci(body: str, says: str | None) -> None:
    """The fold needs Ci' = a Ci + b with a, b free of Ci (ir/affine.py); the last case
    shows the analysis runs to a fixed point round a loop (y squares Ci only on the
    loop's second pass)."""
    from rsl_bridge.ir.affine import affine_reason

    got = affine_reason(_volume(f"volume v(color c = 0.5) {{\n{body}\n}}"))
    assert (got is None) if says is None else (got is not None and says in got), got


def test_depthcue_is_folded_into_the_closure_for_camera_rays() -> None:
    tr = translate_file(MATTE, Options(mode="physical", atmosphere=DEPTHCUE))
    assert tr.ok and tr.volume is None, [d.message for d in tr.diagnostics]
    osl = tr.osl
    # the surface's closures, then on camera rays the volume's affine map of them
    assert 'if (raytype("camera"))' in osl and "diffuse(Nf)" in osl
    assert ("Cout = rsl_atm_Ci_ * emission() + (rsl_atm_Ci1_ - rsl_atm_Ci_) * "
            "(rsl_closure0);\n        if (rsl_atm_Oi_ != color(1))\n"
            "            Cout += (color(1) - rsl_atm_Oi_) * transparent();") in osl
    assert osl.count("rsl_depth(g.P)") == 2  # the volume runs on Ci and on Ci + 1
    assert "depthcue_maxdistance" in osl  # its parameters are sockets
    assert compile_osl(tr).ok
    # the reference evaluates the surface with the RSL depthcue attached, as in exact mode
    assert tr.shader is not None and "depthcue_background" in {
        p.var.name for p in tr.shader.params}


DEPTHCUE_PARAMS = {"depthcue_mindistance": 0.0035, "depthcue_maxdistance": 0.0055,
                   "depthcue_background": (0.3, 0.4, 0.5)}
GLOW = ("surface glow(float Kd = 0.8)\n{\n    Oi = 0.4;\n"
        "    Ci = Oi * Cs * Kd * (0.5 + 0.5 * comp(normalize(N), 2));\n}\n")


@pytest.mark.bpy
@pytest.mark.parametrize("scene", ["sphere", "plane"])
def test_the_folded_depthcue_matches_exact_mode_and_the_reference(
        scene: str, tmp_path: Path) -> None:
    """At 1 sample the folded closure gives exact mode's picture (measured at 48 px:
    max 4.2e-7 on the sphere, 1.5e-7 on the plane) and so the reference to what exact
    mode reaches: max 1.2e-3, the far-plane error of depth() (about 3e-6) times
    1 / (maxdistance - mindistance) = 500 (tests/test_atmosphere.py). Rays that hit
    nothing stay black, as RSL's atmosphere runs on surfaces only."""
    from rsl_bridge.compare import compare
    from rsl_bridge.scenes import get_scene, shade_scene

    opts = Options(atmosphere=DEPTHCUE, params=DEPTHCUE_PARAMS)
    phys = compare(MATTE, scene, "physical", 1, 48, out_dir=tmp_path / "p", options=opts)
    exact = compare(MATTE, scene, "exact", 1, 48, out_dir=tmp_path / "e", options=opts)
    hit = shade_scene(get_scene(scene), 48, 48)["hit"]
    assert np.abs(phys.cycles - exact.cycles).max() < 1e-5
    assert np.abs(phys.cycles - phys.reference)[hit].max() < 2e-3
    assert np.abs(phys.cycles[~hit]).max() == 0.0
    d = phys.reference[hit]
    assert (d[:, 2] - d[:, 0]).min() > 0.05  # the cue's blue is there (d >= 0.35)


@pytest.mark.bpy
def test_the_folded_depthcue_at_16_samples_and_through_a_transparent_surface(
        tmp_path: Path) -> None:
    """At 16 samples (Cycles' 1.5 px filter, the reference integrating over it) over the
    sphere's interior: measured RMS 1.6e-3, max 4.8e-3. A sphere of opacity 0.4 (lit by
    nothing: emission and transparency only): Cycles' ray through the front face is
    still a camera ray, so the back face is cued too, and the front's transparency is
    scaled by the volume's Oi: composited as the reference composites RenderMan's
    samples, measured max 3.8e-4 at 1 sample (exact mode: the same)."""
    import sys

    from rsl_bridge.compare import compare
    from rsl_bridge.scenes import get_scene, shade_scene

    sys.path.insert(0, str(TESTS.parent / "bench"))
    from volume_physical import interior

    opts = Options(atmosphere=DEPTHCUE, params=DEPTHCUE_PARAMS)
    cmp = compare(MATTE, "sphere", "physical", 16, 48, out_dir=tmp_path / "s", options=opts)
    inner = interior(shade_scene(get_scene("sphere"), 48, 48)["hit"], 2)
    diff = (cmp.cycles - cmp.reference)[inner]
    assert np.sqrt((diff ** 2).mean()) < 3e-3 and np.abs(diff).max() < 1e-2
    glow = tmp_path / "glow.sl"
    glow.write_text(GLOW)
    cmp = compare(glow, "sphere", "physical", 1, 48, out_dir=tmp_path / "g", options=opts)
    plain = compare(glow, "sphere", "physical", 1, 48, out_dir=tmp_path / "n")
    hit = shade_scene(get_scene("sphere"), 48, 48)["hit"]
    assert np.abs(cmp.cycles - cmp.reference)[hit].max() < 1e-3
    assert np.abs(cmp.cycles - plain.cycles)[hit].mean() > 0.05  # the cue is visible
