"""What shading costs in a Cycles render, against the cost of the rays alone.

Two tables, one run, every render in one bpy child process (:data:`CHILD`: the scene
built once, one warm-up render, then the renders interleaved ``--repeat`` times; no file
written, since the EXR's compression time depends on the picture, not on the shading):

- **exact mode**: every seed surface shader (tests/seed/*.sl) translated in exact mode
  and rendered on the sphere scene at 512 x 512, 1 spp, Cycles CPU, against a constant
  ``emission()`` OSL shader on the same scene, rig and settings (the cost of the rays
  alone). A render's time is ``bpy.ops.render.render``'s: scene sync, the OSL shader's
  optimisation and JIT, the path tracing. ``ratio`` = shader median / emission median,
  of the wall times; ``cpu_ratio`` the same of the CPU times (every render thread: other
  work on a shared machine inflates them less). The same renders at 64 x 64 give
  ``cpu_fixed_extra_s``: the CPU time over the emission shader's at that size, which is
  mostly the per-render cost of the shader (its JIT), not per pixel. A hand-written OSL
  plastic (:data:`BY_HAND`) shows what the shading itself costs. ``--before DIR``
  renders another checkout's translations in the same run, interleaved (translated with
  the built-ins cache off). ``jit_ops``: the shader's instructions after OSL's runtime
  optimiser (what its JIT compiles on every render), counted by OSL's own statistics in
  one extra render per shader: a measure that the machine's load does not blur.
- **physical mode against SVM**: plastic in physical mode (OSL closures, Cycles' light
  sampling) against the same scene and rig with Blender's Principled BSDF and Cycles'
  SVM shading system (no OSL), at 1 and ``--spp`` samples per pixel; ``per_spp`` is the
  slope (t(spp) - t(1)) / (spp - 1), the cost of one more sample per pixel.

The machine's load average is recorded before and after. Writes ``--out`` (JSON) and the
same name with ``.md`` (a table); prints one JSON summary line.

    python bench/shading_cost.py [--size 512] [--repeat 9] [--spp 16] [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsl_bridge.api import Options, translate_file  # noqa: E402

# plastic.sl written by hand in OSL with the default rig's lights folded in (the same
# picture as the translation's): what the shading itself costs, the floor for plastic.
BY_HAND = """shader plastic_by_hand(
    float Ks = 0.5, float Kd = 0.5, float Ka = 1.0, float roughness = 0.1,
    color specularcolor = color(1.0), float key_intensity = 50.0,
    color key_lightcolor = color(1.0), point key_from = point(-3.0, -4.0, 5.0),
    float fill_intensity = 0.05, color fill_lightcolor = color(1.0),
    output closure color Cout = 0)
{
    color Cs = color(1); getattribute("object:color", Cs);
    vector In = P - transform("camera", "common", point(0, 0, 0));
    normal Nf = sign(-dot(In, backfacing() ? -Ng : Ng)) * normalize(backfacing() ? -N : N);
    vector V = -normalize(In);
    vector L = key_from - P;
    color Cl = key_intensity * key_lightcolor / dot(L, L);
    color D = 0, S = 0;
    float len = length(L) * length(Nf);
    if (len > 0 && dot(L, Nf) >= -1e-6 * len) {
        vector Ln = normalize(L);
        D = Cl * dot(Ln, Nf);
        S = Cl * pow(max(0.0, dot(Nf, normalize(Ln + V))), 1.0 / roughness);
    }
    Cout = (Cs * (Ka * fill_intensity * fill_lightcolor + Kd * D) + specularcolor * Ks * S)
        * emission();
}
"""
SMALL = 64  # the same renders at SMALL x SMALL: their CPU time is mostly the fixed cost
EMISSION = "shader constant(output closure color Cout = 0) { Cout = color(0.5) * emission(); }\n"

# The child (a bpy process, the project on PYTHONPATH): builds the sphere scene with the
# rig once, makes one material per item, then renders the items in turn ``repeat`` times
# with bpy.ops.render.render (no file written: the EXR's compression time depends on the
# picture, not on the shading) after one warm-up render, and prints each item's times.
# Where the resolution changes (the SMALL items follow the full-size ones), one untimed
# render first: the first render at a new size costs several ms more (measured), which
# the item first in line (the emission baseline) would otherwise carry alone.
CHILD = r"""
import json, sys, time
import bpy
from rsl_bridge.blender import render
from rsl_bridge.rig import Rig
job = json.loads(open(sys.argv[1]).read())
render.setup_osl_path()
scene = render.open_scene("sphere", Rig.from_toml(job["rig"]), job["size"])
render.set_passes(scene, False)
obj = render.shaded_object(scene)
mats = {}
for item in job["items"]:
    if item["osl"] is None:
        mat = bpy.data.materials.new(item["name"])
        bsdf = mat.node_tree.nodes.get("Principled BSDF")
        bsdf.inputs["Base Color"].default_value = (0.5, 0.5, 0.5, 1.0)
        bsdf.inputs["Roughness"].default_value = 0.64
    else:
        mat, node = render.make_script_material(item["name"], open(item["osl"]).read())
        render.link_uv_maps(mat, node, [obj])
    mats[item["name"]] = mat
times = {item["name"]: [] for item in job["items"]}
cpu = {item["name"]: [] for item in job["items"]}
last_size = None
for rep in range(job["repeat"] + 1):
    for item in job["items"]:
        scene.cycles.shading_system = item["osl"] is not None
        scene.cycles.samples = item["spp"]
        scene.cycles.filter_width = item["filter_width"]
        size = item.get("size", job["size"])
        scene.render.resolution_x = scene.render.resolution_y = size
        render.assign_material(obj, mats[item["name"]])
        if size != last_size:  # the first render at a new size pays for the resize: untimed
            bpy.ops.render.render(write_still=False, scene=scene.name)
            last_size = size
        t0, c0 = time.perf_counter(), time.process_time()
        bpy.ops.render.render(write_still=False, scene=scene.name)
        if rep:
            times[item["name"]].append(time.perf_counter() - t0)
            cpu[item["name"]].append(time.process_time() - c0)
print("RESULT " + json.dumps({"wall": times, "cpu": cpu}))
"""


def render_items(items: list[dict], rig_toml: str, size: int, repeat: int, work: Path,
                 env: dict[str, str] | None = None) -> dict:
    """Run :data:`CHILD` on ``items`` ({"name", "osl": text or None for Principled/SVM,
    "spp", "filter_width", optional "size"}); returns ``{"wall": {name: [s, ...]}, "cpu":
    {name: [s, ...]}}``, each item's render times."""
    job_items = []
    for item in items:
        osl = None
        if item["osl"] is not None:
            osl = work / f"{item['name']}.osl"
            osl.write_text(item["osl"], encoding="utf-8")
        job_items.append({**item, "osl": str(osl) if osl else None})
    (work / "rig.toml").write_text(rig_toml, encoding="utf-8")
    job = work / "job.json"
    job.write_text(json.dumps({"rig": str(work / "rig.toml"), "size": size,
                               "repeat": repeat, "items": job_items}), encoding="utf-8")
    env = dict(env or os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    proc = subprocess.run([sys.executable, "-c", CHILD, str(job)], env=env, text=True,
                          capture_output=True, timeout=1800)
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            return {**json.loads(line[7:]), "stderr": proc.stderr + proc.stdout}
    raise RuntimeError(f"the render child failed: {proc.stderr[-3000:]}")


_OPS = re.compile(r"Optimized (\d+) ops to (\d+)")


def osl_ops(items: list[dict], rig_toml: str, work: Path) -> dict[str, int]:
    """Each item's instructions after OSL's runtime optimiser, what its JIT compiles per
    render (deterministic, unlike the times): one render of the item alone at SMALL in its
    own :data:`CHILD` with OSL's statistics on (``OSL_OPTIONS``), whose count covers every
    shader group of the render (the scene's others too: subtract the emission item's)."""
    out = {}
    for item in items:
        folder = work / f"ops_{len(out)}"
        folder.mkdir()
        env = dict(os.environ, OSL_OPTIONS="statistics:level=1")
        got = render_items([item], rig_toml, SMALL, 0, folder, env=env)
        found = _OPS.findall(got["stderr"])
        out[item["name"]] = int(found[-1][1]) if found else -1
    return out


def surface_shaders() -> list[Path]:
    out = []
    for path in sorted((ROOT / "tests" / "seed").glob("*.sl")):
        tr = translate_file(path)
        if tr.ok and tr.shader is not None and tr.shader.kind == "surface":
            out.append(path)
    return out


def summarise(wall: list[float], cpu: list[float], base_wall: float, base_cpu: float
              ) -> dict:
    """One renderer's row: median and minimum wall time, median CPU time (every thread of
    the render, which other work on the machine inflates less), and the ratios of the
    medians to the baseline's."""
    w, c = statistics.median(wall), statistics.median(cpu)
    return {"median_s": round(w, 4), "min_s": round(min(wall), 4), "cpu_s": round(c, 4),
            "ratio": round(w / base_wall, 3), "cpu_ratio": round(c / base_cpu, 3),
            "runs_s": [round(t, 4) for t in wall]}


TRANSLATE = r"""
import json, sys
from pathlib import Path
from rsl_bridge.api import translate_file
out = {}
for stem in json.loads(sys.argv[1]):
    out[stem] = translate_file(Path("tests/seed") / f"{stem}.sl").osl
print("RESULT " + json.dumps(out))
"""


def translations_by(code: Path, stems: list[str]) -> dict[str, str]:
    """The seed shaders translated by the rsl_bridge checkout at ``code`` (its own
    tests/seed files), in a child process with that checkout first on the path."""
    # cache off: main's on-disk cache of the built-ins could serve a process whose first
    # shader was not the writer's first with colliding symbol uids (a wrong citrus)
    env = dict(os.environ, PYTHONPATH=str(code), RSL_BRIDGE_CACHE="off")
    proc = subprocess.run([sys.executable, "-c", TRANSLATE, json.dumps(stems)], env=env,
                          cwd=str(code), text=True, capture_output=True, timeout=600)
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"translating with {code} failed: {proc.stderr[-2000:]}")


def ratio_table(names: list[str], suffix: str, wall: dict, cpu: dict, osl: dict) -> dict:
    """Rows for ``names`` (render items ``name + suffix``) against the emission shader."""
    bw, bc = statistics.median(wall["emission"]), statistics.median(cpu["emission"])
    fixed0 = statistics.median(cpu["emission@small"])
    rows = {"emission": dict(summarise(wall["emission"], cpu["emission"], bw, bc),
                             cpu_small_s=round(fixed0, 4), cpu_fixed_extra_s=0.0,
                             osl_lines=1)}
    for name in names:
        key = name + suffix
        small = statistics.median(cpu[key + "@small"])
        rows[name] = dict(summarise(wall[key], cpu[key], bw, bc),
                          cpu_small_s=round(small, 4),
                          cpu_fixed_extra_s=round(small - fixed0, 4),
                          osl_lines=osl[key].count("\n"))
    ratios = [rows[n]["ratio"] for n in names]
    cpu_ratios = [rows[n]["cpu_ratio"] for n in names]
    return {"emission_s": round(bw, 4), "shaders": rows,
            "median_ratio": round(statistics.median(ratios), 3), "worst_ratio": max(ratios),
            "worst_shader": max(names, key=lambda n: rows[n]["ratio"]),
            "median_cpu_ratio": round(statistics.median(cpu_ratios), 3),
            "worst_cpu_ratio": max(cpu_ratios),
            "worst_cpu_shader": max(names, key=lambda n: rows[n]["cpu_ratio"])}


def exact_table(size: int, repeat: int, work: Path, before: Path | None = None) -> dict:
    """The exact-mode table; with ``before`` (another checkout, e.g. main's), its
    translations render in the same process, interleaved, as ``before``."""
    translated = {p.stem: translate_file(p) for p in surface_shaders()}
    names = list(translated)
    rig = translated[names[0]].rig
    old = translations_by(before, names) if before is not None else {}
    osl = {"emission": EMISSION, "plastic_by_hand": BY_HAND}
    for n in names:  # each shader's two versions side by side in the render order
        osl[n] = translated[n].osl
        if n in old:
            osl[n + "@before"] = old[n]
    items = [{"name": k, "osl": v, "spp": 1, "filter_width": 0.01} for k, v in osl.items()]
    items += [{**item, "name": item["name"] + "@small", "size": SMALL} for item in items]
    got = render_items(items, rig.to_toml(), size, repeat, work)
    ops = osl_ops([i for i in items if "size" not in i], rig.to_toml(), work)
    out = {"size": size, "spp": 1, "repeat": repeat,
           **ratio_table(names, "", got["wall"], got["cpu"], osl)}
    hand = ratio_table(["plastic_by_hand"], "", got["wall"], got["cpu"], osl)
    out["plastic_by_hand"] = hand["shaders"]["plastic_by_hand"]
    if before is not None:
        out["before"] = {"code": str(before),
                         **ratio_table(names, "@before", got["wall"], got["cpu"], osl)}
    for table, suffix in ((out, ""), (out.get("before"), "@before")):
        for name, row in (table or {}).get("shaders", {}).items():
            key = name if name == "emission" else name + suffix
            row["jit_ops"] = ops.get(key, -1) - ops["emission"]
    out["plastic_by_hand"]["jit_ops"] = ops["plastic_by_hand"] - ops["emission"]
    return out


def physical_table(size: int, spp: int, repeat: int, work: Path) -> dict:
    tr = translate_file(ROOT / "tests" / "seed" / "plastic.sl", Options(mode="physical"))
    items = []
    for n in (1, spp):
        items.append({"name": f"osl_physical_{n}", "osl": tr.osl, "spp": n, "filter_width": 1.5})
        items.append({"name": f"svm_principled_{n}", "osl": None, "spp": n, "filter_width": 1.5})
    got = render_items(items, tr.rig.to_toml(), size, repeat, work)
    rows: dict = {}
    for name in ("osl_physical", "svm_principled"):
        med = {n: statistics.median(got["wall"][f"{name}_{n}"]) for n in (1, spp)}
        cpu = {n: statistics.median(got["cpu"][f"{name}_{n}"]) for n in (1, spp)}
        rows[name] = {"seconds": {str(n): round(m, 4) for n, m in med.items()},
                      "cpu_seconds": {str(n): round(m, 4) for n, m in cpu.items()},
                      "per_spp_s": round((med[spp] - med[1]) / (spp - 1), 5),
                      "cpu_per_spp_s": round((cpu[spp] - cpu[1]) / (spp - 1), 5)}
    osl, svm = rows["osl_physical"], rows["svm_principled"]
    rows["osl_over_svm_per_spp"] = round(osl["per_spp_s"] / svm["per_spp_s"], 3)
    rows["osl_over_svm_cpu_per_spp"] = round(osl["cpu_per_spp_s"] / svm["cpu_per_spp_s"], 3)
    rows["osl_over_svm_at_spp"] = round(osl["seconds"][str(spp)] / svm["seconds"][str(spp)], 3)
    return {"shader": "plastic", "size": size, "spp": [1, spp], "filter_width": 1.5, **rows}


def exact_lines(ex: dict) -> list[str]:
    before = ex.get("before")
    head = ("| shader | wall s (median) | wall s (min) | x emission (wall) | CPU s (median) "
            f"| x emission (CPU) | CPU s over emission at {SMALL}x{SMALL} | OSL lines "
            "| ops after OSL's optimiser |")
    rule = "|---|---|---|---|---|---|---|---|---|"
    if before:
        head += (" before: x emission (wall) | before: x emission (CPU) | before: OSL lines "
                 "| before: ops |")
        rule += "---|---|---|---|"
    lines = [head, rule]
    for name, row in ex["shaders"].items():
        line = (f"| {name} | {row['median_s']} | {row['min_s']} | {row['ratio']} | "
                f"{row['cpu_s']} | {row['cpu_ratio']} | {row['cpu_fixed_extra_s']} | "
                f"{row['osl_lines']} | {row.get('jit_ops', '')} |")
        if before:
            b = before["shaders"][name]
            line += (f" {b['ratio']} | {b['cpu_ratio']} | {b['osl_lines']} "
                     f"| {b.get('jit_ops', '')} |")
        lines.append(line)
    lines += ["", f"Wall: median ratio {ex['median_ratio']}, worst {ex['worst_ratio']} "
              f"({ex['worst_shader']}). CPU: median ratio {ex['median_cpu_ratio']}, worst "
              f"{ex['worst_cpu_ratio']} ({ex['worst_cpu_shader']})."]
    hand = ex.get("plastic_by_hand")
    if hand:
        lines += ["", f"plastic written by hand in OSL (the floor for plastic, not in the "
                  f"median): {hand['ratio']} (wall), {hand['cpu_ratio']} (CPU), "
                  f"{hand['cpu_fixed_extra_s']} CPU s over emission at {SMALL}x{SMALL}, "
                  f"{hand.get('jit_ops', '')} ops after OSL's optimiser."]
    if before:
        lines += ["", f"Before ({before['code']}), same run: wall median "
                  f"{before['median_ratio']}, worst {before['worst_ratio']} "
                  f"({before['worst_shader']}); CPU median {before['median_cpu_ratio']}, "
                  f"worst {before['worst_cpu_ratio']} ({before['worst_cpu_shader']})."]
    return [*lines, ""]


def markdown(out: dict) -> str:
    ex = out["exact"]
    lines = [f"# Shading cost (bench/shading_cost.py), {ex['size']}x{ex['size']}, Cycles CPU",
             "", f"Code: {out['code']}. Load average before {out['loadavg_before']}, after "
             f"{out['loadavg_after']}; {out['cpus']} CPUs; median of {ex['repeat']} "
             "interleaved renders in one process (one warm-up render first).", "",
             "## Exact mode, 1 spp, against a constant emission() shader", "",
             *exact_lines(ex)]
    ph = out.get("physical")
    if ph:
        n = ph["spp"][1]
        lines += [f"## Physical mode (plastic) against SVM Principled BSDF, filter "
                  f"{ph['filter_width']}", "",
                  f"| renderer | 1 spp wall s | {n} spp wall s | per extra spp wall s "
                  "| per extra spp CPU s |", "|---|---|---|---|---|"]
        for name in ("osl_physical", "svm_principled"):
            row = ph[name]
            lines.append(f"| {name} | {row['seconds']['1']} | {row['seconds'][str(n)]} | "
                         f"{row['per_spp_s']} | {row['cpu_per_spp_s']} |")
        lines += ["", f"OSL / SVM: {ph['osl_over_svm_per_spp']} per extra sample (wall), "
                  f"{ph['osl_over_svm_cpu_per_spp']} (CPU), {ph['osl_over_svm_at_spp']} at "
                  f"{n} spp (wall).", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--no-physical", action="store_true")
    ap.add_argument("--before", type=Path, default=None,
                    help="another rsl_bridge checkout (e.g. main's) whose translations "
                         "render in the same run, interleaved, for before/after ratios")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "shading_cost.json")
    args = ap.parse_args(argv)
    out: dict = {"bench": "shading_cost", "code": str(ROOT), "cpus": os.cpu_count(),
                 "loadavg_before": [round(x, 2) for x in os.getloadavg()]}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="rsl_shading_cost_") as tmp:
        out["exact"] = exact_table(args.size, args.repeat, Path(tmp), args.before)
        if not args.no_physical:
            out["physical"] = physical_table(args.size, args.spp, args.repeat, Path(tmp))
    out["loadavg_after"] = [round(x, 2) for x in os.getloadavg()]
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    args.out.with_suffix(".md").write_text(markdown(out), encoding="utf-8")
    ex = out["exact"]
    summary = {"bench": "shading_cost", "median_ratio": ex["median_ratio"],
               "worst_ratio": ex["worst_ratio"], "median_cpu_ratio": ex["median_cpu_ratio"],
               "worst_cpu_ratio": ex["worst_cpu_ratio"]}
    if "physical" in out:
        summary["osl_over_svm_per_spp"] = out["physical"]["osl_over_svm_per_spp"]
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
