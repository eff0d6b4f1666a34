"""The numpy reference evaluator (rsl_bridge.reference.machine and friends).

Hand-computed values at chosen points (plastic under one point light, spotlight cones,
illuminance cones and categories, ambient lights, lightsource), execution masks (varying
if/while/for with break/continue, returns in functions, output parameters, arrays), the
RSL spaces against the ray caster's pixel grid, runtime faults (W5001/W5003/E5002/E5003),
shadows, float32, every seed surface shader on the built-in scenes, and the CLI.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rsl_bridge.api import translate_text
from rsl_bridge.commands import main as rsl_bridge
from rsl_bridge.diagnostics import Reporter
from rsl_bridge.diagnostics.render import render_all_text
from rsl_bridge.pipeline import (
    choose_shader,
    front_end_path,
    front_end_text,
    light_shaders,
    lower_front,
)
from rsl_bridge.reference.images import (
    evaluate_image,
    evaluate_scene,
    flatten,
    inputs_from_passes,
    scene_info,
)
from rsl_bridge.reference.machine import EvalError, Options, evaluate
from rsl_bridge.reference.spaces import SceneInfo
from rsl_bridge.rig import Light, Rig, default_rig
from rsl_bridge.scenes import Mesh, get_scene, grid_mesh, plane_mesh, shade_points, shade_scene

SEED = Path(__file__).resolve().parent / "seed"
SURFACES = sorted(p for p in SEED.glob("*.sl"))


def ir(text: str, name: str = "t.sl"):
    fe = front_end_text(text, name)
    assert fe.ok, render_all_text(fe.diagnostics, fe.smap)
    rep = Reporter()
    shaders = lower_front(fe, rep)
    assert not rep.has_errors, rep.items
    return choose_shader(shaders, None)


def ir_file(path: Path):
    fe = front_end_path(path)
    assert fe.ok, render_all_text(fe.diagnostics, fe.smap)
    rep = Reporter()
    return choose_shader(lower_front(fe, rep), None)


def lights_of(rig: Rig, base: Path | None = None):
    rep = Reporter()
    got = light_shaders(rig, rep, base)
    assert not rep.has_errors, rep.items
    return got


def point(x: float, y: float, z: float) -> np.ndarray:
    return np.array([[x, y, z]], float)


def run(shader, rig: Rig | None = None, reporter: Reporter | None = None, **inputs):
    lights = lights_of(rig) if rig is not None else []
    arrays = {k: np.asarray(v, float) for k, v in inputs.items()}
    return evaluate(shader, lights, arrays, reporter=reporter or Reporter())


def key_light(frm=(-3.0, -4.0, 5.0), intensity=50.0, **kw) -> Light:
    return Light("key", "pointlight", {"intensity": intensity, "from": tuple(frm)}, **kw)


# --- plastic, by hand -------------------------------------------------------------------------


def plastic_by_hand(P, N, E, light_from, intensity, ambient, Ks=0.5, Kd=0.5, Ka=1.0,
                    roughness=0.1) -> float:
    """The seed's plastic at one point, one pointlight and an ambient light, in floats."""
    P, N, E, F = (np.asarray(v, float) for v in (P, N, E, light_from))
    incident = P - E
    nf = N if np.dot(-incident, N) > 0 else -N  # faceforward(normalize(N), I), N unit
    V = -incident / np.linalg.norm(incident)
    L = F - P
    Cl = intensity / np.dot(L, L)
    Ln = L / np.linalg.norm(L)
    cos_nl = float(np.dot(Ln, nf))
    diffuse = Cl * cos_nl if cos_nl >= 0 else 0.0
    H = (Ln + V) / np.linalg.norm(Ln + V)
    spec = Cl * max(0.0, float(np.dot(nf, H))) ** (1.0 / roughness) if cos_nl >= 0 else 0.0
    return Ka * ambient + Kd * diffuse + Ks * spec


def test_plastic_under_one_point_light_at_known_angles() -> None:
    sh = ir_file(SEED / "plastic.sl")
    rig = default_rig()  # key pointlight (-3, -4, 5) intensity 50, ambient 0.05
    # the origin, seen from above: N.L = 5/sqrt(50); N.H by hand below
    ln = np.array([-3.0, -4.0, 5.0]) / math.sqrt(50.0)
    h = (ln + [0, 0, 1]) / np.linalg.norm(ln + [0, 0, 1])
    expected = 0.05 + 0.5 * (50 / 50) * (5 / math.sqrt(50)) + 0.5 * h[2] ** 10
    assert expected == pytest.approx(plastic_by_hand((0, 0, 0), (0, 0, 1), (0, 0, 5),
                                                     (-3, -4, 5), 50, 0.05))
    out = run(sh, rig, P=point(0, 0, 0), N=point(0, 0, 1), Ng=point(0, 0, 1),
              E=[0.0, 0.0, 5.0])
    np.testing.assert_allclose(out["Ci"], [[expected] * 3], rtol=1e-12)
    np.testing.assert_allclose(out["Oi"], [[1.0, 1.0, 1.0]])


def test_plastic_several_points_back_faces_and_grazing() -> None:
    sh = ir_file(SEED / "plastic.sl")
    P = np.array([[0.5, 0.2, 0.0], [0.3, -0.7, 0.0], [0.0, 0.0, 0.0], [0.9, 0.9, 0.0]])
    N = np.array([[0, 0, 1.0], [0, 0, -1.0], [0, 0, 1.0], [0, 0, 1.0]])  # 2nd: back face
    E = (0.0, 0.0, 5.0)
    light = (2.0, 1.0, 0.5)
    rig = Rig([key_light(light, 7.0), Light("fill", "ambientlight", {"intensity": 0.1})])
    out = run(sh, rig, P=P, N=N, Ng=N, E=np.array(E))
    want = [plastic_by_hand(p, n, E, light, 7.0, 0.1) for p, n in zip(P, N, strict=True)]
    np.testing.assert_allclose(out["Ci"][:, 0], want, rtol=1e-12)
    # a light below the surface: only the ambient term is left
    rig2 = Rig([key_light((0.0, 0.0, -3.0), 7.0), Light("f", "ambientlight",
                                                         {"intensity": 0.1})])
    out2 = run(sh, rig2, P=P[:1], N=N[:1], Ng=N[:1], E=np.array(E))
    np.testing.assert_allclose(out2["Ci"], [[0.1] * 3])


# --- lights -----------------------------------------------------------------------------------

SUM_CL = "surface sumcl() { Ci = 0; illuminance(P) { Ci += Cl; } }"


def test_spotlight_cone_inside_edge_and_outside() -> None:
    sh = ir(SUM_CL)
    cone, delta, beam, intensity = math.radians(30), math.radians(5), 2.0, 10.0
    rig = Rig([Light("spot", "spotlight", {"intensity": intensity, "from": (0.0, 0.0, 5.0),
                                           "to": (0.0, 0.0, 0.0), "coneangle": cone,
                                           "conedeltaangle": delta,
                                           "beamdistribution": beam})])
    xs = [0.0, 5 * math.tan(math.radians(27.5)), 5 * math.tan(math.radians(29.9)),
          5 * math.tan(math.radians(31.0))]
    P = np.array([[x, 0.0, 0.0] for x in xs])
    out = run(sh, rig, P=P, N=np.tile([0, 0, 1.0], (4, 1)))

    def by_hand(x: float) -> float:
        d2 = x * x + 25.0
        cosangle = 5.0 / math.sqrt(d2)
        if cosangle < math.cos(cone) - 1e-6:  # the illuminate cone
            return 0.0
        lo, hi = math.cos(cone), math.cos(cone - delta)
        tt = min(max((cosangle - lo) / (hi - lo), 0.0), 1.0)
        smooth = 0.0 if cosangle < lo else 1.0 if cosangle >= hi else tt * tt * (3 - 2 * tt)
        return cosangle**beam / d2 * smooth * intensity

    want = [by_hand(x) for x in xs]
    assert want[0] == pytest.approx(10.0 / 25.0) and 0 < want[1] < want[0] and want[3] == 0
    np.testing.assert_allclose(out["Ci"][:, 1], want, rtol=1e-12, atol=1e-15)


def test_distant_light_and_illuminance_cone() -> None:
    sh = ir("surface c() { Ci = 0; illuminance(P, N, PI/4) { Ci += Cl; } }")
    # light travelling along -z tilted by 30 degrees (inside the 45-degree cone), and one
    # tilted by 60 degrees (outside)
    def sun(name: str, deg: float, k: float) -> Light:
        d = (math.sin(math.radians(deg)), 0.0, -math.cos(math.radians(deg)))
        return Light(name, "distantlight", {"intensity": k, "to": d})

    rig = Rig([sun("in", 30, 1.0), sun("out", 60, 10.0)])
    out = run(sh, rig, P=point(0, 0, 0), N=point(0, 0, 1))
    np.testing.assert_allclose(out["Ci"], [[1.0, 1.0, 1.0]])
    # exactly on the cone's edge counts as inside (rsl_incone's 1e-6 slack)
    rig2 = Rig([sun("edge", 45, 2.0)])
    np.testing.assert_allclose(run(sh, rig2, P=point(0, 0, 0), N=point(0, 0, 1))["Ci"],
                               [[2.0] * 3])


def test_illuminance_categories() -> None:
    rig = Rig([key_light((0, 0, 1), 1.0, category="key"),
               Light("rim", "pointlight", {"intensity": 4.0, "from": (0.0, 0.0, 2.0)},
                     category="rim,back"),
               Light("plain", "pointlight", {"intensity": 16.0, "from": (0.0, 0.0, 4.0)})])
    at = {"P": point(0, 0, 0), "N": point(0, 0, 1)}
    for cat, want in (("key", 1.0), ("back", 1.0), ("-rim", 2.0), ("", 3.0), ("none", 0.0)):
        sh = ir(f'surface c() {{ Ci = 0; illuminance("{cat}", P) {{ Ci += Cl; }} }}')
        np.testing.assert_allclose(run(sh, rig, **at)["Ci"], [[want] * 3], err_msg=cat)


def test_ambient_lights_sum_and_do_not_light_illuminance() -> None:
    rig = Rig([Light("a", "ambientlight", {"intensity": 0.1, "lightcolor": (1.0, 0.5, 0.0)}),
               Light("b", "ambientlight", {"intensity": 0.2}), key_light((0, 0, 1), 1.0)])
    sh = ir("surface a() { color d = 0; illuminance(P) { d += Cl; } Ci = ambient() + 10 * d; }")
    out = run(sh, rig, P=point(0, 0, 0), N=point(0, 0, 1))
    np.testing.assert_allclose(out["Ci"], [[0.3 + 10, 0.25 + 10, 0.2 + 10]])


LIGHT_SL = """
light mylight(float intensity = 1; float __nondiffuse = 1; color lightcolor = 1;
              point from = point "shader" (0, 0, 1))
{
    illuminate(from) Cl = intensity * lightcolor / (L . L);
}
"""


def test_lightsource_and_nondiffuse_light_file(tmp_path: Path) -> None:
    (tmp_path / "mylight.sl").write_text(LIGHT_SL)
    rig = Rig([Light("mine", "mylight.sl", {"intensity": 3.0}), key_light((0, 0, 2), 4.0)])
    lights = lights_of(rig, tmp_path)
    sh = ir("""surface l() {
        float k = -1, total = 0;
        illuminance(P) { k = -1; lightsource("intensity", k); total += k; }
        Ci = color(total, diffuse(normal(0, 0, 1))[0], 0);
    }""")
    out = evaluate(sh, lights, {"P": point(0, 0, 0), "N": point(0, 0, 1)})
    # lightsource("intensity"): 3 from mylight (the rig's value), 4 from the pointlight
    assert out["Ci"][0, 0] == pytest.approx(3.0 + 4.0)
    # diffuse() skips the __nondiffuse light: only the pointlight, 4 / 2^2 = 1
    assert out["Ci"][0, 1] == pytest.approx(1.0)


def test_shadows_against_scene_geometry() -> None:
    floor = plane_mesh()
    roof = grid_mesh(((-0.5, -0.5, 1), (0.5, -0.5, 1), (-0.5, 0.5, 1), (0.5, 0.5, 1)), 1)
    mesh = _merge(floor, roof)
    sh = ir(SUM_CL)
    rig = Rig([key_light((0, 0, 5), 25.0, shadows=True)])
    pts = {"P": np.array([[0.0, 0.0, 0.0], [0.9, 0.9, 0.0]]), "N": np.tile([0, 0, 1.0], (2, 1))}
    out = evaluate(sh, lights_of(rig), pts, scene=SceneInfo(mesh=mesh))
    np.testing.assert_allclose(out["Ci"][:, 0], [0.0, 25.0 / (0.81 + 0.81 + 25.0)])
    rep = Reporter()
    unshadowed = evaluate(sh, lights_of(rig), pts, reporter=rep)  # no geometry given
    assert unshadowed["Ci"][0, 0] == pytest.approx(1.0)
    assert [d.code for d in rep.items] == ["W5005"]


def _merge(a: Mesh, b: Mesh) -> Mesh:
    off = len(a.positions)
    faces = a.faces + tuple(tuple(v + off for v in f) for f in b.faces)
    return Mesh(np.concatenate([a.positions, b.positions]), faces,
                np.concatenate([a.uv, b.uv]))


# --- control flow and masks ---------------------------------------------------------------


def test_varying_for_while_break_continue() -> None:
    sh = ir("""surface masks() {
        float acc = 0;
        float i;
        for (i = 0; i < 10; i += 1) {
            if (i >= s * 10) break;
            if (mod(i, 2) == 1) continue;
            acc += 1;
        }
        float k = 0;
        while (k < t * 4) k += 1;
        Ci = color(acc, k, i);
    }""")
    s = np.array([0.05, 0.35, 0.95, 0.0])
    t = np.array([0.0, 0.3, 1.0, 0.6])

    def by_hand(sv: float, tv: float) -> list[float]:
        acc, i = 0, 0
        while i < 10:
            if i >= sv * 10:
                break
            if i % 2 == 0:
                acc += 1
            i += 1
        k = 0
        while k < tv * 4:
            k += 1
        return [acc, k, i]

    out = run(sh, s=s, t=t, P=np.zeros((4, 3)))
    np.testing.assert_array_equal(out["Ci"], [by_hand(a, b) for a, b in zip(s, t, strict=True)])


def test_varying_if_else_select_and_short_circuit() -> None:
    sh = ir("""surface c() {
        float a = 0, b = 0;
        if (s > 0.5) { a = 1; if (t > 0.5) b = 2; else b = 3; }
        else a = -1;
        float q = (s > 0.25 && t < 0.75) ? 10 : 20;
        Ci = color(a, b, q);
    }""")
    s = np.array([0.9, 0.9, 0.1, 0.3])
    t = np.array([0.9, 0.1, 0.1, 0.8])
    out = run(sh, s=s, t=t, P=np.zeros((4, 3)))
    np.testing.assert_array_equal(out["Ci"], [[1, 2, 20], [1, 3, 10], [-1, 0, 20],
                                              [-1, 0, 20]])


def test_break_two_levels_and_return_from_shader_inside_a_loop() -> None:
    sh = ir("""surface b() {
        float i, j, n = 0;
        for (i = 0; i < 4; i += 1) {
            for (j = 0; j < 4; j += 1) {
                if (i * 4 + j >= s) break 2;
                n += 1;
            }
        }
        Ci = color(n, i, j);
        while (1) { if (t > 0.5) return; Ci = 0; break; }
        Ci += 100;
    }""")
    s = np.array([0.0, 5.0, 100.0])
    t = np.array([0.9, 0.9, 0.1])
    out = run(sh, s=s, t=t, P=np.zeros((3, 3)))
    # lane 0: breaks at once; lane 1: 5 iterations, breaks at i=1, j=1; lane 2: all 16
    np.testing.assert_array_equal(out["Ci"], [[0, 0, 0], [5, 1, 1], [100, 100, 100]])


def test_user_function_output_parameters_and_varying_return() -> None:
    sh = ir("""
    float firstabove(float x; output float count) {
        float j;
        count = 0;
        for (j = 0; j < 5; j += 1) {
            count += 1;
            if (j > x) return j;
        }
        return -1;
    }
    void twice(output color c) { c *= 2; }
    surface f() {
        float c; float r = firstabove(s * 5, c);
        color k = color(1, 2, 3);
        if (s > 0.5) twice(k);
        Ci = color(r, c, k[1]);
    }""")
    out = run(sh, s=np.array([0.05, 0.98, 0.4]), P=np.zeros((3, 3)))
    np.testing.assert_array_equal(out["Ci"], [[1, 2, 2], [-1, 5, 4], [3, 4, 2]])


def test_arrays_varying_index_clamping_and_division_by_zero() -> None:
    sh = ir("""surface arr(float vals[4] = {10, 20, 30, 40}) {
        float a[3];
        a[0] = 1; a[1] = s; a[2] = 3;
        float k = floor(t * 4);
        float b = a[k];
        a[k] = 7;
        Ci = color(vals[k], b, a[2]);
        Oi = color(1 / s, s > 0.5 ? 1 : 2, 0);
    }""")
    rep = Reporter()
    out = run(sh, None, rep, s=np.array([0.0, 0.6, 0.9]), t=np.array([0.1, 0.6, 0.9]),
              P=np.zeros((3, 3)))
    np.testing.assert_array_equal(out["Ci"], [[10, 1, 3], [30, 3, 7], [40, 3, 7]])
    np.testing.assert_allclose(out["Oi"], [[0, 2, 0], [1 / 0.6, 1, 0], [1 / 0.9, 1, 0]])
    got = [(d.code, d.where[1]) for d in rep.items]
    assert got == [("W5003", 5), ("W5003", 6), ("W5001", 8)]
    assert "index 3 out of range for 'a' of length 3" in rep.items[0].message


def test_triple_components_and_setcomp() -> None:
    sh = ir("""surface c() {
        vector v = vector(1, 2, 3);
        v[1] = s;
        color w = 1;
        setcomp(w, 2, 0.5);
        point p = point(4, 5, 6);
        setycomp(p, 9);
        Ci = color(v[1] + v[2], w[2], ycomp(p));
    }""")
    out = run(sh, s=np.array([0.25, 0.5]), P=np.zeros((2, 3)))
    np.testing.assert_allclose(out["Ci"], [[3.25, 0.5, 9], [3.5, 0.5, 9]])


# --- spaces -----------------------------------------------------------------------------------


@pytest.mark.parametrize("size", [(8, 8), (16, 8), (8, 12)])
def test_raster_ndc_screen_camera_against_the_pixel_grid(size: tuple[int, int]) -> None:
    w, h = size
    scene = get_scene("sphere")
    pts = shade_scene(scene, w, h)
    info = scene_info(scene, w, h)
    rows, cols = np.nonzero(pts["hit"])
    for space, want in (("raster", np.stack([cols + 0.5, rows + 0.5], -1)),
                        ("NDC", np.stack([(cols + 0.5) / w, (rows + 0.5) / h], -1))):
        sh = ir(f'surface s() {{ point q = transform("{space}", P); Ci = color(q[0], q[1], q[2]); }}')
        out = evaluate_image(sh, [], pts, scene=info)["Ci"][rows, cols]
        np.testing.assert_allclose(out[:, :2], want, atol=1e-9, err_msg=space)
    sh = ir('surface s() { point q = transform("camera", P); Ci = color(q[0], q[1], q[2]); }')
    cam = evaluate_image(sh, [], pts, scene=info)["Ci"][rows, cols]
    right, up, forward = scene.camera.basis()
    rel = pts["P"][rows, cols] - np.asarray(scene.camera.location)
    np.testing.assert_allclose(cam, np.stack([rel @ right, rel @ up, rel @ forward], -1),
                               atol=1e-12)
    sh = ir('surface s() { point q = transform("screen", P); Ci = color(q[0], q[1], q[2]); }')
    scr = evaluate_image(sh, [], pts, scene=info)["Ci"][rows, cols]
    np.testing.assert_allclose(scr[:, 1], 1 - 2 * (rows + 0.5) / h, atol=1e-9)
    np.testing.assert_allclose(scr[:, 0], (2 * (cols + 0.5) / w - 1) * w / h, atol=1e-9)
    n, f = info.clip
    np.testing.assert_allclose(scr[:, 2], f / (f - n) * (1 - n / cam[:, 2]), rtol=1e-9)


def test_space_round_trips_vectors_and_named_points() -> None:
    scene = get_scene("plane")
    info = scene_info(scene, 4, 4)
    sh = ir("""surface r() {
        point q = transform("raster", "current", transform("raster", P));
        vector d = vtransform("camera", vector(0, 0, -1));
        point o = point "camera" (0, 0, 0);
        Ci = color(length(q - P), d[2] + 10 * zcomp(o), depth(P));
    }""")
    P = np.array([[0.3, -0.2, 0.0], [0.9, 0.9, 0.0]])
    out = evaluate(sh, [], {"P": P, "N": np.tile([0, 0, 1.0], (2, 1))}, scene=info)
    np.testing.assert_allclose(out["Ci"][:, 0], 0, atol=1e-9)  # clip 0.01..1000
    np.testing.assert_allclose(out["Ci"][:, 1], 1 + 10 * 5.0)  # camera at z = 5
    n, f = info.clip
    np.testing.assert_allclose(out["Ci"][:, 2], (5.0 - n) / (f - n))


def test_camera_spaces_without_a_camera_warn_and_use_the_identity() -> None:
    sh = ir('surface c() {\n  point q = transform("camera", P);\n  Ci = color(q[0], 0, 0);\n}')
    rep = Reporter()
    out = run(sh, None, rep, P=point(2, 0, 0))
    assert out["Ci"][0, 0] == 2.0
    assert [(d.code, d.where[1]) for d in rep.items] == [("W5004", 2)]
    assert "needs a camera" in rep.items[0].message


def test_matrix_spaces_and_matrix_transforms() -> None:
    info = scene_info(get_scene("plane"), 4, 4)
    sh = ir("""surface m() {
        matrix c = matrix "camera" 1;
        matrix t = translate(matrix 1, vector(1, 2, 3));
        point a = transform(t, P);
        point b = transform("camera", t, point(0, 0, 0));
        point d = transform(c, point(0, 0, 0));
        Ci = color(a[0], b[2], d[2]);
    }""")
    out = evaluate(sh, [], {"P": point(0.5, 0, 0)}, scene=info)
    # a = P + (1,2,3); b = the camera position (0,0,5) + (1,2,3); d = the camera position
    np.testing.assert_allclose(out["Ci"], [[1.5, 8.0, 5.0]], atol=1e-9)


# --- faults and unsupported constructs ------------------------------------------------------


def test_unsupported_builtins_are_e5002_with_the_line() -> None:
    sh = ir('surface t() {\n  Ci = 0;\n  Ci = caustic(P, N);\n  float v = 0;\n'
            '  Oi = isshadingcontext("surface");\n}')
    rep = Reporter()
    with pytest.raises(EvalError) as info:
        evaluate(sh, [], {"P": point(0, 0, 0)}, reporter=rep)
    got = [(d.code, d.where[1]) for d in info.value.diagnostics]
    assert got == [("E5002", 3), ("E5002", 5)]
    assert "caustic" in info.value.diagnostics[0].message


def test_runaway_loop_is_e5003() -> None:
    sh = ir("surface t() { float i = 0; while (i < 1) { Ci = 1; } }")
    with pytest.raises(EvalError) as info:
        evaluate(sh, [], {"P": np.zeros((2, 3))}, options=Options(max_iterations=50))
    assert [d.code for d in info.value.diagnostics] == ["E5003"]


def test_no_numpy_warnings_and_finite_outputs() -> None:
    sh = ir("""surface z() {
        float a = sqrt(-s) + log(s - 1) + acos(2 + s) + pow(-s - 0.5, 0.5);
        Ci = color(a, 1e30 * 1e30 * 1e30, normalize(vector 0)[0]);
    }""")
    rep = Reporter()
    with np.errstate(all="raise"):
        out = run(sh, None, rep, s=np.array([0.5, 2.0]), P=np.zeros((2, 3)))
    assert np.isfinite(out["Ci"]).all()
    assert {d.code for d in rep.items} == {"W5002"}


def test_light_cache_changes_nothing() -> None:
    sh = ir_file(SEED / "plastic.sl")
    rig = Rig([key_light(), Light("spot", "spotlight", {"from": (3.0, -3.0, 3.0),
                                                        "to": (0.0, 0.0, 0.0),
                                                        "intensity": 40.0})])
    flat, _ = flatten(shade_points("sphere", 24))
    a = evaluate(sh, lights_of(rig), flat)["Ci"]
    b = evaluate(sh, lights_of(rig), flat, options=Options(cache_lights=False))["Ci"]
    np.testing.assert_array_equal(a, b)


def test_float32_on_request() -> None:
    sh = ir_file(SEED / "plastic.sl")
    pts = shade_points("sphere", 32)
    lights = lights_of(default_rig())
    a = evaluate_image(sh, lights, pts, dtype=np.float32)["Ci"]
    b = evaluate_image(sh, lights, pts)["Ci"]
    assert a.dtype == np.float32 and b.dtype == np.float64
    np.testing.assert_allclose(a, b, atol=2e-5)


# --- the seed shaders on the scenes -------------------------------------------------------


@pytest.mark.parametrize("scene", ["plane", "patch", "sphere"])
@pytest.mark.parametrize("path", SURFACES, ids=[p.stem for p in SURFACES])
def test_every_seed_surface_on_every_scene(path: Path, scene: str) -> None:
    rep = Reporter()
    out = evaluate_scene(path, scene, 32, reporter=rep)
    ci, hit = out["Ci"], out["hit"]
    assert ci.shape == (32, 32, 3) and np.isfinite(ci).all()
    assert (ci[~hit] == 0).all()
    assert ci[hit].std() > 1e-3, "a constant image"
    assert not rep.has_errors


def test_lights_scene_and_translation_input() -> None:
    from rsl_bridge.api import translate_file

    out = evaluate_scene(SEED / "plastic.sl", "lights", 24)
    assert out["Ci"][out["hit"]].std() > 0
    tr = translate_file(SEED / "plastic.sl")
    same = evaluate_scene(tr, "sphere", 24)
    np.testing.assert_allclose(same["Ci"], evaluate_scene(SEED / "plastic.sl", "sphere",
                                                          24)["Ci"])


def test_inputs_from_passes_give_the_same_picture() -> None:
    scene = get_scene("sphere")
    pts = shade_points("sphere", 24)
    toward = np.sign(np.sum(pts["N"] * -pts["I"], axis=-1, keepdims=True))
    passes = {"Position": pts["P"], "Normal": pts["N"] * toward,
              "UV": np.dstack([pts["u"], pts["v"], np.zeros_like(pts["u"])])}
    got = inputs_from_passes(passes, scene.camera)
    np.testing.assert_array_equal(got["hit"], pts["hit"])
    sh = ir_file(SEED / "band.sl")
    lights = lights_of(default_rig())
    info = scene_info(scene, 24, 24)
    a = evaluate_image(sh, lights, got, scene=info)["Ci"]
    b = evaluate_image(sh, lights, pts, scene=info)["Ci"]
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_displacement_shader_outputs_p_and_n() -> None:
    sh = ir("displacement d(float Km = 0.1) { P += Km * N; N = -N; }")
    flat, _ = flatten(shade_points("plane", 8))
    out = evaluate(sh, [], flat)
    np.testing.assert_allclose(out["P"], flat["P"] + 0.1 * flat["N"])
    np.testing.assert_allclose(out["N"], -flat["N"])


def test_params_override_and_shader_space_defaults() -> None:
    sh = ir_file(SEED / "plastic.sl")
    lights = lights_of(default_rig())
    flat, _ = flatten(shade_points("sphere", 16))
    base = evaluate(sh, lights, flat)["Ci"]
    dim = evaluate(sh, lights, flat, params={"Ka": 0.0, "Kd": 0.0, "Ks": 0.0})["Ci"]
    np.testing.assert_allclose(dim, 0.0)
    assert base.max() > 0.5
    with pytest.raises(ValueError, match="no parameter"):
        evaluate(sh, lights, flat, params={"nope": 1.0})
    disk = ir_file(SEED / "disk.sl")  # center = point "shader" (0.5, 0.5, 0)
    a = evaluate(disk, lights, flat, params={"DiskColour": (1.0, 0.0, 0.0)})["Ci"]
    b = evaluate(disk, lights, flat, params={"DiskColour": (1.0, 0.0, 0.0),
                                             "center": (0.5, 0.5, 0.0)})["Ci"]
    np.testing.assert_allclose(a, b)


# --- the command line -----------------------------------------------------------------------


def test_cli_writes_png_and_exr(tmp_path: Path) -> None:
    oiio = pytest.importorskip("OpenImageIO")
    png = tmp_path / "plastic.png"
    assert rsl_bridge(["reference", str(SEED / "plastic.sl"), "--scene", "sphere", "--size",
                       "16", "-o", str(png)]) == 0
    pix = oiio.ImageBuf(str(png)).get_pixels(oiio.UINT8)
    assert pix.shape == (16, 16, 3) and pix.max() == 255 and pix.min() == 0
    exr = tmp_path / "band.exr"
    assert rsl_bridge(["reference", str(SEED / "band.sl"), "--scene", "patch", "--size", "8",
                       "--float32", "-o", str(exr)]) == 0
    img = oiio.ImageBuf(str(exr)).get_pixels(oiio.FLOAT)
    want = evaluate_scene(SEED / "band.sl", "patch", 8)["Ci"]
    np.testing.assert_allclose(img, want, atol=1e-5)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["band.exr", "plastic.png"]


def test_cli_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "x.png")
    assert rsl_bridge(["reference", str(SEED / "errors" / "ward_c1.sl"), "-o", out]) == 1
    assert "error[E3001]" in capsys.readouterr().err
    bad = tmp_path / "tex.sl"
    bad.write_text('surface t() {\n  Ci = caustic(P, N);\n}\n')
    assert rsl_bridge(["reference", str(bad), "-o", out]) == 1
    assert "error[E5002]" in capsys.readouterr().err
    bad.write_text('surface t() {\n  Ci = texture("a.tx");\n}\n')  # a missing texture
    assert rsl_bridge(["reference", str(bad), "-o", out]) == 1
    assert "error[E4007]" in capsys.readouterr().err
    assert rsl_bridge(["reference", str(tmp_path / "none.sl"), "-o", out]) == 2
    assert rsl_bridge(["reference", str(SEED / "plastic.sl"), "-o", str(tmp_path / "x.tif")]) == 2
    assert rsl_bridge(["reference", str(SEED / "plastic.sl"), "--scene", "moon", "-o", out]) == 2
    assert rsl_bridge(["reference", str(SEED / "plastic.sl"), "-D", "1x", "-o", out]) == 2
    assert not any(tmp_path.glob("*.png"))


def test_a_float_promoted_to_a_triple_in_arithmetic_gives_the_same_bits() -> None:
    # the machine takes ``s * Cs``'s promoted float as the float itself (machine.py
    # _unconverted): the outputs equal the explicit three-component triple's
    rng = np.random.default_rng(11)
    n = 300
    s = rng.uniform(-2.0, 2.0, n)
    s[:3] = [0.0, -0.0, np.inf]
    inputs = {"P": rng.standard_normal((n, 3)), "N": rng.standard_normal((n, 3)),
              "s": s, "t": rng.uniform(0.0, 1.0, n)}
    body = "Ci = s * Cs + (t - s) * color(0.5, 0.25, 2) - t * (Cs * s) + Cs * 2 - 0.5 * Cs;"
    long = body.replace("s * Cs", "color(s, s, s) * Cs").replace(
        "(t - s) *", "color(t - s, t - s, t - s) *")
    outs = []
    for text in (body, long):
        tr = translate_text(f"surface f() {{ {text} Oi = 1; }}", "f.sl")
        outs.append(evaluate(tr.shader, [], inputs)["Ci"])
    assert np.array_equal(outs[0], outs[1])
