#!/usr/bin/env python3
"""Blender Cycles against sbv's exact reference: a scene of absorbing
spheres over opaque meshes, built in Blender, rendered by Cycles on the
CPU and exported for sbv by the sbv particles add-on
(tests/renderers/cycles/cycles_scene.py), then `sbv check` of Cycles'
transmittance (channel R: every mesh and the world emit 1) against the
reference under the constant density model.

Usage: check_cycles.py SBV OUT_DIR

The spheres Cycles renders are UV spheres of N x N/2 segments inscribed in
the true spheres sbv integrates: the agreement is that of the
tessellation, and it must converge. Asserts:
- at 64 segments, transmittance RMSE at most RMSE_64 and at most
  OVER_PERCENT of the pixels off by more than OVER;
- RMSE falls at least fourfold from 64 to 256 segments, to at most
  RMSE_256 (second order in the segment size, as an inscribed polygon's
  error is);
Negative controls: Cycles with twice the density, the same render checked
under the article's density model, and its rows read in the other order
must each fail those bounds. Writes OUT_DIR/cycles.json and cycles.md
(the table of docs/real-renderers.md). Exits 77 (ctest: skipped) without
blender. Exit 1 on a finding.
The table docs/real-renderers.md shows must be this run's to 5 %
(harness.docs_table_agrees).
"""
import json
import os
import shutil
import subprocess
import sys

import harness
from harness import expect

SBV, OUT = sys.argv[1:3]
HERE = os.path.dirname(os.path.abspath(__file__))
ADDON = os.path.join(HERE, "..", "..", "scenes", "blender", "sbv_particles_export.py")
RMSE_64, RMSE_256, OVER, OVER_PERCENT = 0.003, 3e-4, 0.02, 1.0
blender = shutil.which("blender")
if not blender:
    print("SKIPPED: blender is not installed (Debian's blender package; the README's test command installs it)")
    sys.exit(77)


def cycles(name, *opts):
    out = os.path.join(OUT, name)
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, BLENDER_USER_SCRIPTS=os.path.join(OUT, "scripts"), BLENDER_USER_CONFIG=os.path.join(OUT, "config"))
    env.pop("LD_PRELOAD", None)  # blender is not built with the sanitizers
    r = subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", os.path.join(HERE, "cycles", "cycles_scene.py"),
                        "--", ADDON, out, *opts], capture_output=True, text=True, env=env, timeout=600)
    if r.returncode != 0 or not os.path.isfile(os.path.join(out, "cycles.exr")):
        sys.exit(f"blender {name}: exit {r.returncode}\n{r.stdout[-3000:]}{r.stderr[-2000:]}")
    return out


def check(run, name, *extra, density="constant"):
    """Cycles' transmittance against the reference: its statistics and whether the bounds hold."""
    th = os.path.join(OUT, "cycles-bounds.json")
    with open(th, "w") as f:
        json.dump({"thresholds": [
            {"metric": "pixel.transmittance.rmse", "method": "candidate", "bound": RMSE_64, "reason": "UV spheres of 64 segments"},
            {"metric": "pixel.transmittance", "method": "candidate", "kind": "fraction", "above": OVER, "bound": OVER_PERCENT,
             "reason": "silhouette pixels where the inscribed sphere misses"}]}, f)
    out = os.path.join(OUT, "check-" + name)
    r = subprocess.run([SBV, "--quiet", "check", os.path.join(run, "scene.gltf"), "--candidate", os.path.join(run, "cycles.exr"),
                        "--channel", "transmittance=R", "--density", density, "--thresholds", th, "--no-diagnose", *extra, "--out", out],
                       capture_output=True, text=True)
    if r.returncode not in (0, 2):
        sys.exit(f"sbv check {name}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    res = json.load(open(os.path.join(out, "results.json")))
    t = res["results"]["candidate"]["frames"][0]["pixel"]["transmittance"]
    over = next(g for g in res["gates"] if g.get("kind") == "fraction")["value"]
    return {"rmse": t["rmse"], "max": t["max"], "max_pixel": t["max_pixel"], "p99": t["p99"], "over_percent": over,
            "holds": r.returncode == 0}


os.makedirs(OUT, exist_ok=True)
rows = {}
for n in (32, 64, 128, 256):
    rows[n] = check(cycles(f"segments-{n}", f"segments={n}"), f"segments-{n}")
    print(f"{n} segments: transmittance RMSE {rows[n]['rmse']:.3g}, max {rows[n]['max']:.3g} at {rows[n]['max_pixel']}, "
          f"{rows[n]['over_percent']:.3g}% of pixels over {OVER}")
expect(rows[64]["holds"], f"64 segments: the bounds (RMSE <= {RMSE_64}, <= {OVER_PERCENT}% over {OVER}) fail: {rows[64]}")
expect(rows[256]["rmse"] <= RMSE_256 and rows[256]["rmse"] * 4 <= rows[64]["rmse"],
       f"RMSE should fall at least fourfold from 64 to 256 segments, to <= {RMSE_256}: {rows[64]['rmse']:.3g} -> {rows[256]['rmse']:.3g}")
controls = {
    "twice the density in Cycles": check(cycles("density", "slip=density"), "density"),
    "checked under the article density model": check(os.path.join(OUT, "segments-64"), "article", density="article"),
    "rows read bottom-up": check(os.path.join(OUT, "segments-64"), "flipped", "--flip-y"),
}
for what, c in controls.items():
    print(f"control, {what}: RMSE {c['rmse']:.3g}, {c['over_percent']:.3g}% over {OVER}")
    expect(not c["holds"], f"negative control ({what}): the bounds held: {c}")
with open(os.path.join(OUT, "cycles.json"), "w") as f:
    json.dump({"bounds": {"rmse_64": RMSE_64, "rmse_256": RMSE_256, "over": OVER, "over_percent": OVER_PERCENT},
               "segments": rows, "controls": controls}, f, indent=1)
with open(os.path.join(OUT, "cycles.md"), "w") as f:
    f.write(f"| UV sphere segments | transmittance RMSE | max | % of pixels over {OVER} |\n|---|---|---|---|\n")
    for n, r in rows.items():
        f.write(f"| {n} × {n // 2} | {r['rmse']:.3g} | {r['max']:.3g} | {r['over_percent']:.3g} |\n")
# docs/real-renderers.md states this run's table (to 5 %: Cycles' CPU kernels differ between machines).
harness.docs_table_agrees(open(os.path.join(OUT, "cycles.md")).read(), os.path.join(HERE, "..", "..", "docs", "real-renderers.md"))
sys.exit(harness.finish(OUT, "cycles.md"))
