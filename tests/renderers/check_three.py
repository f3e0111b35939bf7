#!/usr/bin/env python3
"""three.js under `sbv check`: each bundled scene rendered by three.js
(tests/renderers/three/render.mjs: three's GLTFLoader for the meshes,
THREE.Sprite billboards for the particles, sbv's camera, a float
read-back in headless Chromium) and checked against the exact reference,
beside sbv's own `planar` render of the same view.

Usage: check_three.py SBV CHROMIUM NODE_MODULES SOURCE_DIR OUT_DIR

Asserts, per scene:
- three.js agrees with sbv's planar: alpha RMS difference at most
  RMS_DIFF, and at most OVER_PERCENT of the pixels apart by more than OVER
  (texture sampling of the opacity profile is three's only approximation
  of planar's formula; mesh silhouette pixels may be decided the other way);
  (a scene's detail textures are removed first: three's sprites have none;
  with them, the difference must exceed the bound);
- each gate of the scene's thresholds on method `spherical` that check
  can compute (pixel.*, clipping.score) gives three.js the verdict it
  gives sbv's planar, and three.js fails at least one where planar does
  (the seam spherical billboards remove);
Negative controls: the same render half a pixel off, and with sprites of
half the side, must break the agreement.
Writes OUT_DIR/three.json and OUT_DIR/three.md (the table of
docs/real-renderers.md). Exit 1 on a finding.
"""
import json
import os
import re
import shutil
import subprocess
import sys

SBV, CHROMIUM, NODE_MODULES, SRC, OUT = sys.argv[1:6]
HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = ["ground-clip", "duck-smoke", "single-sphere", "flythrough", "explosion"]
ROWS = 64
# Agreement with sbv's planar: alpha RMS, and at most OVER_PERCENT of the
# pixels differing by more than OVER (where a mesh's silhouette edge
# passes a pixel centre, GL's rasterizer and sbv's distance map may decide
# it differently, and a particle behind shows or not).
RMS_DIFF = 0.004
OVER = 0.02
OVER_PERCENT = 0.1
failures = []


def run(args, **kw):
    r = subprocess.run(args, capture_output=True, text=True, **kw)
    if r.returncode not in (0, 2):
        sys.exit(f"{' '.join(args)}: exit {r.returncode}\n{r.stdout[-2000:]}{r.stderr[-2000:]}")
    return r


def expect(cond, what):
    if not cond:
        failures.append(what)


def alpha_diff(a, b):
    """RMS, largest |A_a - A_b| and where, and the percentage of pixels
    differing by more than OVER (oiiotool --diff on channel A)."""
    diff = ["oiiotool", a, "--ch", "A", b, "--ch", "A", "--diff"]
    r = subprocess.run(diff, capture_output=True, text=True)
    rms = re.search(r"RMS error\s*=\s*(\S+)", r.stdout)
    mx = re.search(r"Max error\s*=\s*(\S+)(?: @ \((\d+), (\d+))?", r.stdout)
    # With a threshold oiiotool counts the pixels over it (and prints no count when none is).
    c = subprocess.run(diff[:1] + ["--fail", str(OVER), "--warn", str(OVER)] + diff[1:], capture_output=True, text=True)
    over = re.search(r"(\d+) pixels \((\S+)%\) over", c.stdout)
    if not rms or not mx:
        sys.exit(f"oiiotool --diff {a} {b}: no figures in\n{r.stdout}{r.stderr}")
    at = [int(mx.group(2)), int(mx.group(3))] if mx.group(2) else None
    return {"rms": float(rms.group(1)), "max": float(mx.group(1)), "at": at, "over_percent": float(over.group(2)) if over else 0.0}


def agrees(d):
    return d["rms"] <= RMS_DIFF and d["over_percent"] <= OVER_PERCENT


def three(scene, work, view, particles, slip=""):
    """three.js's alpha for the view, as an EXR with channel A."""
    pfm, exr = f"{work}/three{slip and '-' + slip}.pfm", f"{work}/three{slip and '-' + slip}.exr"
    job = f"{work}/job{slip and '-' + slip}.json"
    with open(job, "w") as f:
        json.dump({"chromium": CHROMIUM, "node_modules": NODE_MODULES, "scene": scene, "view": view, "particles": particles,
                   "time": 0, "out": pfm, "slip": slip}, f)
    r = subprocess.run(["node", f"{HERE}/three/render.mjs", job], capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        sys.exit(f"three.js render of {scene}: exit {r.returncode}\n{r.stdout[-2000:]}{r.stderr[-3000:]}")
    info = json.loads(r.stdout.strip().splitlines()[-1])
    run(["oiiotool", pfm, "--chnames", "A", "-d", "float", "-o", exr])
    return exr, info


def spherical_gates(name, work):
    """The scene's gates on method spherical that check computes, as the candidate's."""
    path = f"{SRC}/scenes/{name}/thresholds.json"
    rows = json.load(open(path))["thresholds"] if os.path.isfile(path) else []
    gates = [dict(g, method="candidate") for g in rows
             if g.get("method") == "spherical" and (g["metric"].startswith("pixel.") or g["metric"] == "clipping.score")]
    if not gates:
        return None, []
    th = f"{work}/spherical-gates.json"
    with open(th, "w") as f:
        json.dump({"thresholds": gates}, f)
    return th, gates


def check(scene, candidate, th, out):
    args = [SBV, "--quiet", "check", scene, "--candidate", candidate, "--no-diagnose", "--out", out]
    run(args + (["--thresholds", th] if th else []))
    r = json.load(open(f"{out}/results.json"))
    f = r["results"]["candidate"]["frames"][0]
    return {"alpha_rmse": f["pixel"]["alpha"]["rmse"], "alpha_max": f["pixel"]["alpha"]["max"], "clipping": f["clipping"]["score"],
            "gates": {g["metric"]: g["status"] for g in r["gates"]} if th else {}}


def without_detail(name, work):
    """The scene in `work`, its particles' detail textures removed (three's
    sprites have none), and whether it had any."""
    shutil.rmtree(f"{work}/scene", ignore_errors=True)
    shutil.copytree(f"{SRC}/scenes/{name}", f"{work}/scene")
    path = f"{work}/scene/{name}.gltf"
    g = json.load(open(path))
    had = False
    for m in g.get("meshes", []):
        for prim in m["primitives"]:
            ext = prim.get("extensions", {}).get("SBV_particles", {})
            had |= ext.pop("detail", None) is not None
            prim["attributes"].pop("_SBV_DETAIL", None)  # the particles' offsets into it
    with open(path, "w") as f:
        json.dump(g, f)
    return path, had


os.makedirs(OUT, exist_ok=True)
table = []
for name in SCENES:
    work = f"{OUT}/{name}"
    os.makedirs(work, exist_ok=True)
    scene, had_detail = without_detail(name, work)
    aspect = json.loads(run([SBV, "camera", scene, "--json"]).stdout)["aspect"]
    size = f"{max(1, round(ROWS * aspect))}x{ROWS}"
    view, particles = f"{work}/view.json", f"{work}/particles.json"
    with open(view, "w") as f:
        f.write(run([SBV, "camera", scene, "--size", size, "--json", "--particles", particles]).stdout)
    exr, info = three(scene, work, view, particles)
    run([SBV, "--quiet", "render", scene, "--size", size, "--method", "planar", "--out", f"{work}/planar"])
    planar = f"{work}/planar/render.exr"
    d = alpha_diff(exr, planar)
    th, gates = spherical_gates(name, work)
    t = check(scene, exr, th, f"{work}/check-three")
    p = check(scene, planar, th, f"{work}/check-planar")
    row = {"scene": name, "size": size, "particles": info["sprites"], "three_vs_planar": d,
           "three": t, "planar": p, "renderer": info["renderer"], "three_revision": info["three"]}
    table.append(row)
    print(f"{name} {size}: three vs planar alpha RMS {d['rms']:.3g}, max {d['max']:.3g} at {d['at']}, {d['over_percent']:.3g}% over {OVER}; "
          f"alpha RMSE vs reference three {t['alpha_rmse']:.4g}, planar {p['alpha_rmse']:.4g}; clipping three {t['clipping']:.4g}, "
          f"planar {p['clipping']:.4g}; spherical gates three {t['gates']}, planar {p['gates']}")
    expect(agrees(d), f"{name}: three.js differs from sbv's planar in alpha by {d['rms']:.4g} RMS (bound {RMS_DIFF}), "
                      f"{d['over_percent']:.3g}% of pixels by more than {OVER} (bound {OVER_PERCENT}%)")
    expect(t["gates"] == p["gates"], f"{name}: the spherical gates' verdicts differ: three.js {t['gates']}, planar {p['gates']}")
    if "failed" in p["gates"].values():
        expect("failed" in t["gates"].values(), f"{name}: three.js passes every spherical gate that planar fails: {t['gates']}")
    if had_detail:
        # The scene as bundled: sbv's planar scales each fragment's density by
        # the detail texture, which three's sprites lack; the check must see it.
        orig = f"{SRC}/scenes/{name}/{name}.gltf"
        run([SBV, "--quiet", "render", orig, "--size", size, "--method", "planar", "--out", f"{work}/planar-detail"])
        dd = alpha_diff(exr, f"{work}/planar-detail/render.exr")
        row["three_vs_planar_with_detail"] = dd
        print(f"{name} with its detail texture: three (none) vs planar alpha RMS {dd['rms']:.3g}, {dd['over_percent']:.3g}% over {OVER}")
        expect(not agrees(dd), f"{name}: three.js without the detail texture should differ from planar with it: {dd}")
    if name == "ground-clip":
        # Controls: a half-pixel offset and sprites of half the side must break the agreement.
        for slip in ("half-pixel", "radius"):
            bad, _ = three(scene, work, view, particles, slip)
            bd = alpha_diff(bad, planar)
            print(f"control {slip}: three vs planar alpha RMS {bd['rms']:.3g}, {bd['over_percent']:.3g}% over {OVER}")
            expect(not agrees(bd), f"negative control {slip}: agreement held: {bd}")
ground = [r for r in table if r["scene"] in ("ground-clip", "duck-smoke")]
expect(all("failed" in r["three"]["gates"].values() for r in ground),
       "three.js should fail a spherical gate on ground-clip and duck-smoke (the clipping seam)")
with open(f"{OUT}/three.json", "w") as f:
    json.dump({"rms_bound": RMS_DIFF, "over": OVER, "over_percent_bound": OVER_PERCENT, "rows": table}, f, indent=1)
with open(f"{OUT}/three.md", "w") as f:
    f.write(f"| scene | size | particles | three vs planar: α RMS / max / % over {OVER} | α RMSE vs reference: three / planar | "
            "clipping: three / planar | spherical gates failed: three / planar |\n|---|---|---|---|---|---|---|\n")
    for r in table:
        nf = lambda g: str(sum(v == "failed" for v in g.values())) + f" of {len(g)}" if g else "none"
        d = r["three_vs_planar"]
        f.write(f"| {r['scene']} | {r['size']} | {r['particles']} | {d['rms']:.2g} / {d['max']:.2g} / {d['over_percent']:.2g} | "
                f"{r['three']['alpha_rmse']:.4g} / {r['planar']['alpha_rmse']:.4g} | {r['three']['clipping']:.3g} / {r['planar']['clipping']:.3g} | "
                f"{nf(r['three']['gates'])} / {nf(r['planar']['gates'])} |\n")
for f in failures:
    print("FAIL", f)
print(f"{len(failures)} finding(s); tables in {OUT}/three.md")
sys.exit(1 if failures else 0)
