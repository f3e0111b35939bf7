"""python.gl: sbv.render(backend="gl") is `sbv render --backend gl`: the
same GL renderer, the same bits, on every method; and the GL image agrees
with the CPU renderer's (α RMSE within 1e-3; rasterisation may differ at
quad edges). The
control: an unknown backend raises sbv.Error naming `backend`, and the
CPU render of another method differs from the GL one.

Usage: test_gl_module.py SBV_BINARY SOURCE_DIR OUT_DIR   (PYTHONPATH: the module)
"""
import os
import subprocess
import sys

import numpy as np

import sbv

SBV, SRC, OUT = sys.argv[1:4]
os.makedirs(OUT, exist_ok=True)
scene_file = os.path.join(SRC, "scenes", "ground-clip", "ground-clip.gltf")
scene = sbv.load(scene_file)
failures = []
if not sbv.has_gl:
    sys.exit("the module was built without the OpenGL backend, but the GL tests are built")
for method in ["spherical", "planar", "spherical-exact"]:
    img = sbv.render(scene, method=method, size=(64, 64), backend="gl")
    out = os.path.join(OUT, method)
    subprocess.run([SBV, "--quiet", "render", scene_file, "--backend", "gl", "--method", method, "--size", "64x64", "--out", out],
                   check=True, capture_output=True)
    cli = sbv.read_image(os.path.join(out, "render.exr"))
    # By name: an EXR keeps R G B A first and the rest in name order.
    same = sorted(img.channels) == sorted(cli.channels) and all(np.array_equal(img[c], cli[c]) for c in img.channels)
    if not same:
        failures.append(f"{method}: the module's GL render differs from the CLI's")
    cpu = sbv.render(scene, method=method, size=(64, 64))
    d = img["A"] - cpu["A"]
    rmse, worst = float(np.sqrt(np.mean(d * d))), float(np.abs(d).max())
    print(f"{method}: GL = CLI bit for bit: {same}; A_gl - A_cpu: RMSE {rmse:.3g}, max {worst:.3g}")
    if rmse > 1e-3:
        failures.append(f"{method}: GL and CPU alpha differ by RMSE {rmse}")
# Controls.
try:
    sbv.render(scene, size=(64, 64), backend="gpu")
    failures.append("backend='gpu' was accepted")
except sbv.Error as e:
    if e.pointer != "backend":
        failures.append(f"backend='gpu' raised at {e.pointer!r}, not 'backend'")
gl_planar = sbv.render(scene, method="planar", size=(64, 64), backend="gl")
cpu_spherical = sbv.render(scene, method="spherical", size=(64, 64))
if float(np.abs(gl_planar["A"] - cpu_spherical["A"]).max()) < 0.1:
    failures.append("the control: GL planar and CPU spherical agree, so the comparison cannot fail")
print("\n".join(failures) or "ok")
sys.exit(1 if failures else 0)
