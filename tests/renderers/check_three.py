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
The table docs/real-renderers.md shows must be this run's to 5 %
(harness.docs_table_agrees).
"""
import json
import sys

import harness
from harness import OVER, OVER_PERCENT, RMS_DIFF, agrees, alpha_diff, browser_render, check, expect, sbv_render, spherical_gates

SBV, CHROMIUM, NODE_MODULES, SRC, OUT = sys.argv[1:6]
harness.CFG.update(sbv=SBV, chromium=CHROMIUM, node_modules=NODE_MODULES, src=SRC)

table = []
for name, work, view_parts in harness.scenes(OUT):
    scene, had_detail, size, view, particles = view_parts
    exr, info = browser_render("three", scene, work, view, particles, time=0)
    planar = sbv_render(scene, size, "planar", f"{work}/planar")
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
        dd = alpha_diff(exr, sbv_render(f"{SRC}/scenes/{name}/{name}.gltf", size, "planar", f"{work}/planar-detail"))
        row["three_vs_planar_with_detail"] = dd
        print(f"{name} with its detail texture: three (none) vs planar alpha RMS {dd['rms']:.3g}, {dd['over_percent']:.3g}% over {OVER}")
        expect(not agrees(dd), f"{name}: three.js without the detail texture should differ from planar with it: {dd}")
    if name == "ground-clip":
        # Controls: a half-pixel offset and sprites of half the side must break the agreement.
        for slip in ("half-pixel", "radius"):
            bad, _ = browser_render("three", scene, work, view, particles, slip, time=0)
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
harness.docs_table_agrees(open(f"{OUT}/three.md").read(), f"{SRC}/docs/real-renderers.md")
harness.docs_table_control(open(f"{OUT}/three.md").read(), f"{SRC}/docs/real-renderers.md")
sys.exit(harness.finish(OUT, "three.md"))
