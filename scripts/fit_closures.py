"""Fit physical mode's Cycles closures to RSL's lighting functions, on real renders.

For each RSL roughness in a grid, find the Cycles closure parameter and weight whose
render is closest (least squares over the pixels) to the reference evaluator's picture
of the RSL function alone:

- ``specular(Nf, V, r)`` (RISpec: the sum over lights of Cl (N.H)^(1/r)) against
  ``w * f_v * microfacet("ggx", N, alpha, 0, 0)``, where f_v = N.V / G1(V) =
  (N.V + sqrt(alpha^2 + (1 - alpha^2) (N.V)^2)) / 2 takes out of the GGX lobe what RSL's
  has not: Cycles' lobe times the light's cosine is D G2 / (4 N.V), RSL's (N.H)^n has
  neither the 1/N.V (bright at grazing views) nor the view's masking G1(V) (G2 ~ G1(L)
  G1(V)); the weight is computed per shading point, so the view factor can be exact;
- the seed's Oren-Nayar ``LocIllumOrenNayar(Nf, V, r)`` (tests/seed/orennayar.sl) against
  ``w * oren_nayar(N, sigma)``.

The pictures: the sphere scene, 96x96, each of two point lights alone (the default key
light, up and to the left of the camera, and a side light at grazing view angles), the
closure rendered at 1 spp with every sample at the pixel centre (a point light and a
convex object: Cycles' one light sample per pixel is the closure's exact value, no
noise). The closure pictures do not depend on the RSL roughness, so each closure is
rendered once per parameter on a grid; for each roughness the weight is the least-squares
scale, the parameter the grid's best refined by a parabola through its neighbours.

    python scripts/fit_closures.py   # writes rsl_bridge/osl/fits.py (a few minutes)
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.blender.client import Worker, read_exr  # noqa: E402
from rsl_bridge.compare import compare  # noqa: E402
from rsl_bridge.osl.physical import VIEW_FACTOR as VIEW_FACTOR_OSL  # noqa: E402
from rsl_bridge.rig import Light, Rig  # noqa: E402

SIZE = 96
#: RSL_FIT_CACHE=DIR keeps the closure pictures between runs (they take most of the time)
CACHE = Path(os.environ["RSL_FIT_CACHE"]) if os.environ.get("RSL_FIT_CACHE") else None
RIGS = {
    "key": Rig([Light("key", "pointlight", {"intensity": 50.0, "from": (-3.0, -4.0, 5.0)})]),
    "side": Rig([Light("side", "pointlight", {"intensity": 50.0, "from": (5.0, 1.0, 1.0)})]),
}
SPECULAR_R = [0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0]
SPECULAR_ALPHA = list(np.round(np.geomspace(0.05, 1.0, 24), 5))
OREN_NAYAR_R = [0.0, 0.25, 0.5, 0.75, 1.0]
OREN_NAYAR_SIGMA = list(np.round(np.linspace(0.0, 1.0, 21), 4))
TARGETS = {
    "specular": "surface fit_target(float r = 0.1) {\n"
                "    Ci = specular(faceforward(normalize(N), I), -normalize(I), r);\n}\n",
    "oren_nayar": (ROOT / "tests" / "seed" / "orennayar.sl").read_text()
    .replace("Kd = 1, roughness = 0.5", "Kd = 1, roughness = ROUGHNESS"),
}
#: f_v (see the module docstring): Cycles' N and I both face the viewer, so N.V = N.I.
VIEW_FACTOR = ("((dot(N, I) + sqrt({p} * {p} + (1 - {p} * {p}) * dot(N, I) * dot(N, I)))"
               " / 2)")
#: The same for a Beckmann lobe: N.V (1 + Lambda(V)), Smith's Lambda in Walter et al.'s
#: rational form (Cycles' own), b = 1 / (a tan(theta_v)), Lambda = 0 for b >= 1.6.
BECKMANN_VIEW = "rsl_fit_beckmann_view({p}, N, I)"
BECKMANN_HELPER = VIEW_FACTOR_OSL  # the same text the translation writes
CLOSURE = {
    "specular": VIEW_FACTOR + ' * microfacet("ggx", N, {p}, 0.0, 0)',
    "specular_beckmann": BECKMANN_VIEW + ' * microfacet("beckmann", N, {p}, 0.0, 0)',
    "oren_nayar": "oren_nayar(N, {p})",
}
CLOSURE_BEFORE = {
    "specular": 'microfacet("ggx", N, {p}, 0.0, 0)',
    "specular_beckmann": 'microfacet("ggx", N, {p}, 0.0, 0)',
    "oren_nayar": "oren_nayar(N, {p})",
}
OLD = {  # the mappings before the fit: (parameter, weight) of an RSL roughness
    "specular": lambda r: (math.sqrt(2 / (1 / r + 2)), 4 * 2 / (1 / r + 2)),
    "specular_beckmann": lambda r: (math.sqrt(2 / (1 / r + 2)), 4 * 2 / (1 / r + 2)),
    "oren_nayar": lambda r: (r, 1.0),
}


_WORKER: list[Worker] = []


def render_once(osl: str, rig: Rig, work: Path) -> np.ndarray:
    """Combined (grey) of ``osl`` on the sphere at 1 spp, the pixel-centre filter of
    ``configure_exact_render``, in one persistent render worker (scenes are reused)."""
    if not _WORKER:
        _WORKER.append(Worker())
    work.mkdir(parents=True, exist_ok=True)
    exr = work / "closure.exr"
    reply = _WORKER[0].request({"op": "render", "osl_text": osl, "scene": "sphere",
                                "rig": rig.to_toml(), "resolution": SIZE, "samples": 1,
                                "png_tmp": str(work / "closure.tmp.png"),
                                "exr_tmp": str(exr), "exr": str(exr),
                                "png": str(work / "closure.png")})
    if not reply.get("ok"):
        raise RuntimeError(f"render failed: {reply}")
    passes = read_exr(exr)
    combined = passes.get("Combined", passes.get("combined"))
    return np.asarray(combined, np.float64)[..., :3].mean(axis=-1)


def closure_picture(kind: str, p: float, rig: Rig, work: Path, before: bool = False
                    ) -> np.ndarray:
    closure = (CLOSURE_BEFORE if before else CLOSURE)[kind].format(p=repr(float(p)))
    helper = BECKMANN_HELPER if "rsl_fit_beckmann_view" in closure else ""
    osl = (helper + "shader fit_closure(output closure color Cout = 0)\n{\n    Cout = "
           + closure + ";\n}\n")
    key = hashlib.sha1((osl + rig.to_toml() + str(SIZE)).encode()).hexdigest()
    cached = CACHE / f"{key}.npy" if CACHE is not None else None
    if cached is not None and cached.exists():
        return np.load(cached)
    pic = render_once(osl, rig, work)
    if cached is not None:
        cached.parent.mkdir(parents=True, exist_ok=True)
        np.save(cached, pic)
    return pic


def target_picture(kind: str, r: float, rig: Rig, work: Path) -> np.ndarray:
    text = TARGETS["specular" if kind.startswith("specular") else kind]
    if kind.startswith("specular"):
        text = text.replace("r = 0.1", f"r = {r!r}")
    else:
        text = text.replace("ROUGHNESS", repr(r))
    work.mkdir(parents=True, exist_ok=True)
    src = work / f"{kind}.sl"
    src.write_text(text)
    cmp = compare(src, "sphere", "exact", 1, SIZE, lights=rig, out_dir=work)
    return cmp.reference.mean(axis=-1)  # the reference evaluator's picture


def fit_one(target: list[np.ndarray], pictures: dict[float, list[np.ndarray]]
            ) -> tuple[float, float, float]:
    """(parameter, weight, rmse) minimising the squared error over both lights."""
    t = np.concatenate([x.ravel() for x in target])
    params = sorted(pictures)
    errs, weights = [], []
    for p in params:
        c = np.concatenate([x.ravel() for x in pictures[p]])
        w = float(c @ t / max(c @ c, 1e-30))
        weights.append(w)
        errs.append(float(np.sqrt(np.mean((w * c - t) ** 2))))
    i = int(np.argmin(errs))
    best, w = params[i], weights[i]
    if 0 < i < len(params) - 1:  # a parabola through the neighbours (in the parameter)
        x, y = np.array(params[i - 1:i + 2]), np.array(errs[i - 1:i + 2])
        a, b, _c = np.polyfit(x, y, 2)
        if a > 0:
            best = float(np.clip(-b / (2 * a), x[0], x[2]))
            w = float(np.interp(best, params, weights))
    return best, w, errs[i]


def error_at(target: list[np.ndarray], pics: list[np.ndarray], w: float) -> float:
    t = np.concatenate([x.ravel() for x in target])
    c = np.concatenate([x.ravel() for x in pics])
    return float(np.sqrt(np.mean((w * c - t) ** 2)))


def fit_kind(kind: str, rs: list[float], grid: list[float], work: Path) -> dict:
    pictures = {p: [closure_picture(kind, p, rig, work / "c") for rig in RIGS.values()]
                for p in grid}
    out: dict[str, list[float]] = {"roughness": [], "parameter": [], "weight": [],
                                   "rmse": [], "rmse_before": [], "peak": []}
    for r in rs:
        target = [target_picture(kind, r, rig, work / "t") for rig in RIGS.values()]
        p, w, err = fit_one(target, pictures)
        p_old, w_old = OLD[kind](r)
        old = [closure_picture(kind, p_old, rig, work / "o", before=True)
               for rig in RIGS.values()]
        before = error_at(target, old, w_old)
        peak = float(max(x.max() for x in target))
        for key, value in (("roughness", r), ("parameter", p), ("weight", w), ("rmse", err),
                           ("rmse_before", before), ("peak", peak)):
            out[key].append(round(value, 6))
        print(json.dumps({"kind": kind, "r": r, "parameter": p, "weight": w, "rmse": err,
                          "rmse_before": before, "peak": peak}), flush=True)
    return out


HEADER = '''"""Fitted Cycles closure parameters for physical mode (written by scripts/fit_closures.py;
do not edit by hand: run the script again).

For each RSL roughness ``roughness[i]``: the Cycles closure parameter ``parameter[i]``
and weight ``weight[i]`` whose render is closest (least squares) to the reference
evaluator's picture of the RSL function on the fit's pictures (the sphere, 96x96, two
point lights in turn). Tables:
- ``specular_beckmann`` (what osl/physical.py uses for RSL specular()): Beckmann alpha,
  the weight times the view factor N.V / G1(V) of physical.VIEW_FACTOR;
- ``specular`` (kept for the record: GGX alpha, weight times GGX's N.V / G1(V)); it
  leaves about twice the Beckmann fit's error (GGX's long tails);
- ``oren_nayar``: Cycles' oren_nayar sigma and weight for the seed's Oren-Nayar.
``rmse`` is the remaining error there, ``rmse_before`` the error of the mapping used
before the fit (specular: GGX, alpha = sqrt(2/(n+2)), weight 4 alpha^2, n = 1/roughness,
no view factor; Oren-Nayar: sigma = roughness, weight 1), ``peak`` the brightest target
pixel. ``osl/physical.py`` interpolates these tables linearly in the roughness (clamped
to their ends).
"""

FITS = '''


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        fits = {"specular": fit_kind("specular", SPECULAR_R, SPECULAR_ALPHA, work),
                "specular_beckmann": fit_kind("specular_beckmann", SPECULAR_R,
                                              SPECULAR_ALPHA, work),
                "oren_nayar": fit_kind("oren_nayar", OREN_NAYAR_R, OREN_NAYAR_SIGMA, work)}
    path = ROOT / "rsl_bridge" / "osl" / "fits.py"
    path.write_text(HEADER + json.dumps(fits, indent=4) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
