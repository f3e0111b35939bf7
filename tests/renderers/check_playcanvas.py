#!/usr/bin/env python3
"""An engine's own soft particles under `sbv check`: PlayCanvas
(tests/renderers/playcanvas/render.mjs: its glTF container for the meshes,
one ParticleSystemComponent with depthSoftening per particle, sbv's view,
a float read-back in headless Chromium) on each bundled scene, against the
exact reference and beside sbv's `soft` and `depth-fade` of the same view
and fade distance.

Usage: check_playcanvas.py SBV CHROMIUM NODE_MODULES SOURCE_DIR OUT_DIR

PlayCanvas fades alpha by saturate(|scene view depth - particle view
depth| / fade): linear, like sbv's soft (which fades on the distance along
the ray, Ds - |Q|, that is view depth times the ray's secant), where
depth-fade uses smoothstep. Asserts, per scene:
- PlayCanvas agrees with sbv's soft: alpha RMS at most 0.004, at most
  1 % of the pixels apart by more than 0.02;
- each spherical gate of the scene gives PlayCanvas the verdict it gives
  sbv's soft;
and on ground-clip and duck-smoke, where surfaces cut particles, that it
is closer to soft than to depth-fade. Negative control: PlayCanvas without
depthSoftening must not agree with soft on ground-clip. Writes
OUT_DIR/playcanvas.json and playcanvas.md. Exit 1 on a finding.
The table docs/real-renderers.md shows must be this run's to 5 %
(harness.docs_table_agrees).
"""
import json
import sys

import harness
from harness import agrees, alpha_diff, browser_render, check, expect, sbv_render, spherical_gates

SBV, CHROMIUM, NODE_MODULES, SRC, OUT = sys.argv[1:6]
harness.CFG.update(sbv=SBV, chromium=CHROMIUM, node_modules=NODE_MODULES, src=SRC)
FADE = 0.25  # scene units: sbv's default --fade
# PlayCanvas's fade is not soft's to the pixel where a surface cuts the
# particles (docs/real-renderers.md): up to 1 % of the pixels may differ by
# more than harness.OVER.
OVER_PERCENT = 1.0

table = []
for name, work, view_parts in harness.scenes(OUT):
    scene, _, size, view, particles = view_parts
    exr, info = browser_render("playcanvas", scene, work, view, particles, fade=FADE)
    soft = sbv_render(scene, size, "soft", f"{work}/soft", "--fade", str(FADE))
    fade = sbv_render(scene, size, "depth-fade", f"{work}/depth-fade", "--fade", str(FADE))
    ds, df = alpha_diff(exr, soft), alpha_diff(exr, fade)
    th, _ = spherical_gates(name, work)
    c = check(scene, exr, th, f"{work}/check-playcanvas")
    s = check(scene, soft, th, f"{work}/check-soft")
    table.append({"scene": name, "size": size, "particles": info["emitters"], "vs_soft": ds, "vs_depth_fade": df, "playcanvas": c,
                  "soft": s, "engine": info["engine"]})
    print(f"{name} {size}: PlayCanvas vs soft alpha RMS {ds['rms']:.3g}, max {ds['max']:.3g}, {ds['over_percent']:.3g}% over "
          f"{harness.OVER}; vs depth-fade RMS {df['rms']:.3g}; alpha RMSE vs reference PlayCanvas {c['alpha_rmse']:.4g}, soft "
          f"{s['alpha_rmse']:.4g}; spherical gates PlayCanvas {c['gates']}, soft {s['gates']}")
    expect(agrees(ds, OVER_PERCENT), f"{name}: PlayCanvas differs from sbv's soft: {ds}")
    expect(c["gates"] == s["gates"], f"{name}: the spherical gates' verdicts differ: PlayCanvas {c['gates']}, soft {s['gates']}")
    if name in ("ground-clip", "duck-smoke"):
        expect(ds["rms"] < df["rms"], f"{name}: PlayCanvas should be closer to soft ({ds['rms']:.3g}) than to depth-fade ({df['rms']:.3g})")
    if name == "ground-clip":
        bad, _ = browser_render("playcanvas", scene, work, view, particles, "no-softening", fade=FADE)
        bd = alpha_diff(bad, soft)
        print(f"control no-softening: PlayCanvas vs soft alpha RMS {bd['rms']:.3g}, {bd['over_percent']:.3g}% over {harness.OVER}")
        expect(not agrees(bd, OVER_PERCENT), f"negative control no-softening: agreement with soft held: {bd}")
with open(f"{OUT}/playcanvas.json", "w") as f:
    json.dump({"fade": FADE, "rows": table}, f, indent=1)
with open(f"{OUT}/playcanvas.md", "w") as f:
    f.write(f"| scene | size | particles | PlayCanvas vs soft: α RMS / max / % over {harness.OVER} | vs depth-fade: α RMS | "
            "α RMSE vs reference: PlayCanvas / soft |\n|---|---|---|---|---|---|\n")
    for r in table:
        d = r["vs_soft"]
        f.write(f"| {r['scene']} | {r['size']} | {r['particles']} | {d['rms']:.2g} / {d['max']:.2g} / {d['over_percent']:.2g} | "
                f"{r['vs_depth_fade']['rms']:.2g} | {r['playcanvas']['alpha_rmse']:.4g} / {r['soft']['alpha_rmse']:.4g} |\n")
harness.docs_table_agrees(open(f"{OUT}/playcanvas.md").read(), f"{SRC}/docs/real-renderers.md")
sys.exit(harness.finish(OUT, "playcanvas.md"))
