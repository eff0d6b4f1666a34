"""Ray tracing rendered by Cycles against the reference evaluator (exact mode, 1 spp, the
occluder scene: a plane with a 0.6 x 0.6 square floating 0.6 above its centre).

Both sides trace the same rays (fixed grids; docs/design.md, "Ray tracing") against the
same mesh, and what a ray sees is the hit object's colour (Cycles does not run the
shader of the surface hit), so they agree ray for ray: measured difference 0 except
for trace()'s reflection, where 2 of 1870 pixels part: their reflected rays graze the
square's edges, where float32 and float64 intersection tests disagree.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import Options, translate_file, translate_text
from rsl_bridge.compare import compare

pytestmark = pytest.mark.bpy
SHADERS = Path(__file__).parent / "shaders"
SIZE = 96


def _compare(name: str, tmp_path: Path, scene: str = "occluder", size: int = SIZE, **params):
    return compare(SHADERS / f"{name}.sl", scene, "exact", 1, size, out_dir=tmp_path,
                   options=Options(params={k: float(v) for k, v in params.items()}))


def _hit(cmp) -> np.ndarray:
    return cmp.reference.max(axis=-1) > 0


def test_trace_reflects_the_second_object(tmp_path: Path) -> None:
    """The plane is a mirror (Ci = 0.1 + 0.9 trace(P, reflect(I, Nf))): where its
    reflected rays meet the square it shows the square's colour (1), elsewhere 0.1;
    Cycles and the reference agree but at the square's reflected edges."""
    cmp = _compare("trace_mirror", tmp_path)
    hit = _hit(cmp)
    diff = np.abs(cmp.cycles[..., :3] - cmp.reference[..., :3]).max(axis=-1)
    assert (diff[hit] > 1e-4).sum() <= 4, (diff[hit] > 1e-4).sum()  # measured 2
    seen = cmp.cycles[..., 0] > 0.99
    assert 60 < seen[hit].sum() < 400, seen[hit].sum()  # measured 150
    rows = np.nonzero(seen.any(axis=1))[0]
    # the reflection lies on the plane in front of the square (nearer the camera: lower)
    square_rows = np.nonzero((np.abs(cmp.reference[..., 0] - 0.1) < 1e-6).any(axis=1))[0]
    assert rows.mean() > square_rows.min()
    assert np.isclose(cmp.cycles[hit & ~seen][:, 0], 0.1, atol=1e-4).all()


def test_trace_maxdist_shorter_than_the_way_up_sees_nothing(tmp_path: Path) -> None:
    cmp = _compare("trace_mirror", tmp_path, maxdist=0.4)
    hit = _hit(cmp)
    assert cmp.report["max_abs_error"] < 1e-4, cmp.report
    assert np.isclose(cmp.cycles[hit][:, 0], 0.1, atol=1e-4).all()


@pytest.mark.parametrize("usevisibility", [0, 1])
def test_transmission_between_two_points_past_the_occluder(usevisibility: int,
                                                           tmp_path: Path) -> None:
    """transmission(P, from) and visibility(P, from), from = (0.3, 0.2, 2.5): the square
    hides part of the plane (0.2), the rest sees the point (1); the same on both sides."""
    cmp = _compare("transmission", tmp_path, usevisibility=usevisibility)
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-4, cmp.report
    r = cmp.cycles[_hit(cmp)][:, 0]
    dark, lit = np.isclose(r, 0.2, atol=1e-4), np.isclose(r, 1.0, atol=1e-4)
    assert (dark | lit).all()
    assert 100 < dark.sum() < 0.5 * r.size, dark.sum()  # measured 279 of 1870


@pytest.mark.parametrize(("samples", "angle"), [(16, 0.6), (64, 1.2)])
def test_gather_counts_hits_under_the_box(samples: float, angle: float,
                                          tmp_path: Path) -> None:
    """gather() over the cone round the normal: the fraction of rays that hit, their mean
    length and the mean height of the hit points (0.6: they all hit the square) agree
    with the reference; only the plane under the square sees hits."""
    cmp = _compare("gather_hits", tmp_path, samples=samples, angle=angle)
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-3, cmp.report
    img = cmp.cycles[..., :3]
    under = img[..., 0] > 0
    assert under.sum() > 100
    assert np.allclose(img[under][:, 2], 0.6 * img[under][:, 0] / np.maximum(
        img[under][:, 0], 1e-9), atol=1e-3)  # B = mean z * colour 1 = 0.6
    k = int(np.ceil(np.sqrt(samples)))
    fractions = np.unique(np.round(img[under][:, 0] * k * k))
    assert fractions.min() >= 1 and fractions.max() <= k * k
    assert np.allclose(img[under][:, 0] * k * k, np.round(img[under][:, 0] * k * k),
                       atol=1e-3)  # whole numbers of rays


def test_indirectdiffuse_is_the_hits_colour_over_the_hemisphere(tmp_path: Path) -> None:
    """With one white object, indirectdiffuse() is the fraction of the occlusion() rays
    that hit: the two renders are the same picture, and Cycles matches the reference."""
    ind = _compare("indirect", tmp_path / "ind", samples=16)
    occ = _compare("occlusion", tmp_path / "occ", samples=16)
    hit = _hit(ind)
    assert ind.report["passes"] and ind.report["max_abs_error"] < 1e-4, ind.report
    assert np.allclose(ind.cycles[hit][:, 0], 1 - occ.cycles[hit][:, 0], atol=1e-5)
    assert ind.cycles[hit][:, 0].max() > 0.2


def test_rayinfo_of_camera_rays(tmp_path: Path) -> None:
    cmp = _compare("rayinfo", tmp_path, scene="plane", size=32)
    assert cmp.report["passes"] and cmp.report["max_abs_error"] < 1e-5, cmp.report
    assert np.allclose(cmp.cycles[_hit(cmp)][:, :3], [1.0, 0.5, 0.25], atol=1e-5)


def test_physical_mirror_is_a_reflection_closure(tmp_path: Path) -> None:
    """Physical mode: trace(P, reflect(I, Nf)) becomes reflection(Nf). Under a white
    world (the rig's ambientlight as the world colour) the all-mirror plane shows the
    world (1), also where exact mode's traced rays meet the square: the square's
    underside, hit by the plane's reflected rays, is a mirror facing the plane (its Nf
    faces those rays, test_physical_secondary_hits_measure_I_from_the_rays_origin), so
    the two pass the rays on until they leave past the square's edges. A diffuse or
    occluding square would show less. No traced ray is left in the translation."""
    from rsl_bridge.blender.client import render_subprocess, save_scene_blend
    from rsl_bridge.rig import Light, Rig

    tr = translate_file(SHADERS / "trace_mirror_phys.sl",
                        Options(mode="physical", params={"Kr": 1.0}))
    assert "reflection(" in tr.osl and "rsl_hit_color" not in tr.osl
    assert not [d for d in tr.diagnostics if d.code == "W4006"]
    sky = Rig([Light(name="sky", shader="ambientlight",
                     params={"intensity": 1.0, "lightcolor": (1.0, 1.0, 1.0)})])
    blend = save_scene_blend("occluder", tmp_path / "white.blend", sky)
    phys = render_subprocess(tr.osl, str(blend), None, resolution=SIZE, samples=4,
                             out_dir=tmp_path / "phys", passes=False)
    img = np.asarray(phys["combined"])[..., :3].mean(axis=-1)
    exact = _compare("trace_mirror", tmp_path / "exact")
    seen = exact.cycles[..., 0] > 0.99  # the square's reflection, traced in exact mode
    rest = _hit(exact) & ~seen
    assert seen.sum() > 60
    assert np.percentile(img[seen], 5) > 0.99, np.percentile(img[seen], 5)
    assert np.percentile(img[rest], 5) > 0.99, np.percentile(img[rest], 5)


MIRROR_PROBE = """
surface mirror_probe()
{
    normal Nf = faceforward(normalize(N), I);
    float above = zcomp(transform("world", P)) > 0.3 ? 1 : 0;
    Ci = (1 - above) * trace(P, reflect(I, Nf)) + above * color(0.1 * length(I));
    Oi = 1;
}
"""


def test_physical_secondary_hits_measure_I_from_the_rays_origin(tmp_path: Path) -> None:
    """Physical mode: where a ray other than the camera's hits a surface, RSL's I is P
    minus that ray's origin. The occluder scene's plane is a mirror; the square shows
    0.1 length(I): seen directly, 0.1 times its distance from the eye; seen in the
    mirror, 0.1 times the reflected ray's length from the plane up to the square (its
    distance from the eye would be about 5 times that)."""
    from rsl_bridge.blender.client import render_subprocess
    from rsl_bridge.scenes import get_scene

    tr = translate_text(MIRROR_PROBE, "mirror_probe.sl", Options(mode="physical"))
    assert tr.ok and "reflection(" in tr.osl, tr.diagnostics
    res = render_subprocess(tr.osl, "occluder", None, resolution=SIZE, samples=1,
                            out_dir=tmp_path)
    img = np.asarray(res["combined"])[..., 0]
    pos = np.asarray(res["Position"])[..., :3]
    eye = np.asarray(get_scene("occluder").camera.location, dtype=float)
    ray = pos - eye
    dist = np.linalg.norm(ray, axis=-1)
    covered = dist > 1e-3
    square = covered & (pos[..., 2] > 0.3)
    assert square.sum() > 100, square.sum()  # 156 at 96 x 96
    err = np.abs(img[square] - 0.1 * dist[square])
    assert np.percentile(err, 90) < 1e-3, np.percentile(err, 90)  # camera rays: P - eye
    # the plane's pixels whose reflected ray meets the square (well inside its edges)
    d = ray / np.where(covered, dist, 1.0)[..., None]
    up = np.where(d[..., 2] < -1e-3, -d[..., 2], np.inf)
    t = (0.6 - pos[..., 2]) / up
    q = pos + t[..., None] * d * np.array([1.0, 1.0, -1.0])
    sees = covered & ~square & np.isfinite(t) & (np.abs(q[..., :2]).max(axis=-1) < 0.27)
    assert sees.sum() > 40, sees.sum()
    err = np.abs(img[sees] - 0.1 * t[sees])
    assert np.percentile(err, 90) < 2e-3, (np.percentile(err, 90), img[sees].mean(),
                                           (0.1 * t[sees]).mean())


def test_physical_mode_warns_where_a_ray_keeps_its_exact_answer() -> None:
    """W4006: a trace() that is no mirror closure, and indirectdiffuse() (Cycles'
    closures gather indirect light themselves); a mirror the plan could not capture (the
    two trace() calls of a ?: are not linear) has W4001 instead, once."""
    tr = translate_file(SHADERS / "trace_mirror.sl", Options(mode="physical"))
    assert tr.ok and "rsl_hit_color" in tr.osl
    assert [d.code for d in tr.diagnostics] == ["W4001"]
    tr = translate_text("surface t() { Ci = trace(P, N); }", "t.sl", Options(mode="physical"))
    assert tr.ok and [d.code for d in tr.diagnostics] == ["W4006"]
    tr = translate_file(SHADERS / "indirect.sl", Options(mode="physical"))
    assert tr.ok and {d.code for d in tr.diagnostics} == {"W4006"}
