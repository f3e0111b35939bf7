"""The Blender add-on (scenes/blender/sbv_particles_export.py) under
Blender's own glTF exporter: a scene built by script is exported, passes
the Khronos validator, holds Blender's particles at the first and last
frame, and sbv validate measures it.

Usage: test_blender_export.py SBV OUT_DIR [VALIDATOR_NODE_MODULES]
(PYTHONPATH holds the module). Exits 77 (ctest: skipped) where blender is
not installed, saying so."""
import json, os, shutil, subprocess, sys

import numpy as np
import sbv

SBV, OUT = sys.argv[1], sys.argv[2]
VALIDATOR = sys.argv[3] if len(sys.argv) > 3 else ""
HERE = os.path.dirname(os.path.abspath(__file__))
ADDON = os.path.join(HERE, "..", "..", "scenes", "blender", "sbv_particles_export.py")
blender = shutil.which("blender")
if not blender:
    print("SKIPPED: blender is not installed (Debian's blender package; the README's test command installs it)")
    sys.exit(77)
os.makedirs(OUT, exist_ok=True)


def check(ok, what):
    if not ok:
        print("FAIL", what)
        sys.exit(1)
    print("ok  ", what)


out = os.path.join(OUT, "blender-scene.gltf")
if os.path.exists(out):
    os.remove(out)
# The add-on is installed into a scripts folder of the test's own, not the user's.
env = dict(os.environ, BLENDER_USER_SCRIPTS=os.path.join(OUT, "scripts"), BLENDER_USER_CONFIG=os.path.join(OUT, "config"))
env.pop("LD_PRELOAD", None)  # blender is not built with the sanitizers
r = subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", os.path.join(HERE, "export_scene.py"),
                    "--", ADDON, out], capture_output=True, text=True, env=env, timeout=600)
print(r.stdout[-1500:])
check(r.returncode == 0 and os.path.exists(out), "blender exported the scene: " + r.stderr[-500:])
if VALIDATOR:
    v = subprocess.run(["node", os.path.join(HERE, "..", "gltf_validate.js"), VALIDATOR, out], capture_output=True, text=True, env=env)
    print(v.stdout.strip())
    check(v.returncode == 0, "the Khronos glTF-Validator reports no errors")

expected = json.load(open(os.path.splitext(out)[0] + ".expected.json"))
scene = sbv.load(out)
systems = {s["name"]: s for s in scene.particle_systems}
check(sorted(systems) == ["cloud.points", "emitter.smoke", "host.puff"], "three systems: " + ", ".join(sorted(systems)))
s = systems["emitter.smoke"]
check(s["kind"] == "smoke" and len(s["radius"]) == 25, "the particle system: 25 smoke particles")
# The point cloud and the instances on points hold still: no targets, and
# their spheres are where Blender's vertices are (in any order).
for name, key, kind, tau in (("cloud.points", "cloud", "dust", 0.5), ("host.puff", "host", "smoke", 3.0)):
    sys_, e = systems[name], np.array(expected[key])
    got = np.column_stack([sys_["positions"], sys_["radius"]])
    order = lambda a: a[np.lexsort(a.T[::-1])]
    check(sys_["kind"] == kind and np.allclose(sys_["density"], tau) and not sys_["targets"], f"{name}: {kind}, density {tau}, static")
    check(got.shape == e.shape and np.abs(order(got) - order(e)).max() < 1e-5, f"{name}: {len(e)} spheres at Blender's points, radius {e[0, 3]}")
check(np.allclose(s["density"], 2.0) and np.allclose(s["albedo"], 0.6), "density and albedo from the custom properties")
info = scene.info()
check(any(c["name"] == "Camera" for c in info["cameras"]) and info["triangles"] > 0, "the exporter's camera and meshes are there")


def at_frame(k):
    """Positions and radii of keyframe k: the base plus target k (its weight 1)."""
    t = s["targets"][k]
    return s["positions"] + t["positions"], s["radius"] + t["radius"]


last = len(s["targets"]) - 1
for k, key in ((0, "1"), (last, "5")):
    p, r = at_frame(k)
    e = np.array(expected[key])
    check(np.abs(p - e[:, :3]).max() < 1e-5 and np.abs(r - e[:, 3]).max() < 1e-6, f"frame {key}: Blender's positions and sizes")
moved = np.abs(at_frame(0)[0] - np.array(expected["5"])[:, :3]).max()
check(moved > 1e-3, f"control: frame 1's particles are not frame 5's (they move {moved:.3g})")

t_end = 4 / expected["fps"]
vout = os.path.join(OUT, "validate")
v = subprocess.run([SBV, "validate", out, "--camera", "Camera", "--size", "48x32", "--time", f"{t_end:.9g}", "--metrics", "pixel",
                    "--methods", "spherical-exact,planar", "--out", vout], capture_output=True, text=True)
check(v.returncode == 0, "sbv validate runs on Blender's export: " + v.stderr[-300:])
res = json.load(open(os.path.join(vout, "results.json")))
exact = res["results"]["spherical-exact"]["frames"][0]["pixel"]["alpha"]["max"]
planar = res["results"]["planar"]["frames"][0]["pixel"]["alpha"]["max"]
print(f"validate at t = {t_end:.4g} s: alpha max error spherical-exact {exact:.3g}, planar {planar:.3g}")
check(exact < 1e-4 and planar > exact, "spherical-exact is exact on it, planar is not")
print("all blender checks passed")
