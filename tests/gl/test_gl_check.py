"""`sbv check` on the OpenGL backend's renders: the first outside client of
the harness. For every bundled scene the GL backend draws and every method,
`sbv render --backend gl` and `--backend cpu` are checked against the exact
reference with check's default bounds (docs/checking-a-renderer.md, "Checking a GPU renderer"):
every gate must get the same verdict for both renderers and the same value
to float rounding; spherical-exact must pass every gate on every scene, and
planar must fail pixel.alpha.max on ground-clip at its seam.

usage: test_gl_check.py SBV SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile

SBV, SRC = sys.argv[1], sys.argv[2]
SCENES = ["single-sphere", "ground-clip", "duck-smoke", "flythrough", "explosion"]
# Under the sanitizers (SBV_SANITIZED=1), two scenes: the clipped ground and
# the detailed, layered explosion; the Release run covers all five.
if os.environ.get("SBV_SANITIZED") == "1":
    SCENES = ["ground-clip", "explosion"]
TIME = {"flythrough": "1.5", "explosion": "0.5"}
SIZE = {"single-sphere": "80x80", "ground-clip": "80x80", "duck-smoke": "96x64", "flythrough": "80x80", "explosion": "80x80"}


def methods():
    out = subprocess.run([SBV, "methods", "--format", "json"], check=True, capture_output=True, text=True).stdout
    rows = json.loads(out)
    return [r["name"] for r in (rows["methods"] if isinstance(rows, dict) else rows)]


def run(*args):
    return subprocess.run([SBV, "--quiet", *args], capture_output=True, text=True)


def gates(results):
    return {(g["metric"], g.get("method")): g for g in results["gates"]}


failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


with tempfile.TemporaryDirectory() as tmp:
    for scene in SCENES:
        path = os.path.join(SRC, "scenes", scene, scene + ".gltf")
        t = TIME.get(scene, "0.25")
        for m in methods():
            verdicts = {}
            for backend in ("cpu", "gl"):
                out = os.path.join(tmp, f"{scene}-{m}-{backend}")
                r = run("render", path, "--backend", backend, "--method", m, "--size", SIZE.get(scene, "96x72"), "--time", t, "--out", out)
                expect(r.returncode == 0, f"{scene} {m} {backend}: render exit {r.returncode}: {r.stderr.strip()}")
                chk = out + "-check"
                # The verdicts are compared, not the slips (test_check_slips).
                c = run("check", path, "--candidate", out + "/render.exr", "--time", t, "--no-diagnose", "--out", chk)
                res = json.load(open(chk + "/results.json"))
                expect((c.returncode == 0) == res["pass"], f"{scene} {m} {backend}: exit {c.returncode} against pass {res['pass']}")
                verdicts[backend] = gates(res)
            cpu, gl = verdicts["cpu"], verdicts["gl"]
            expect(cpu.keys() == gl.keys(), f"{scene} {m}: the same gates")
            for k in cpu:
                a, b = cpu[k], gl.get(k, {})
                expect(a["status"] == b.get("status"), f"{scene} {m} {k}: cpu {a['status']} gl {b.get('status')}")
                va, vb = a.get("value"), b.get("value")
                if isinstance(va, (int, float)) and isinstance(vb, (int, float)):
                    expect(abs(va - vb) <= 1e-4 + 1e-4 * abs(va), f"{scene} {m} {k}: cpu {va} gl {vb}")
            summary = " ".join(f"{k[0]}={gl[k].get('value'):.3g}:{gl[k]['status']}" for k in sorted(gl) if isinstance(gl[k].get("value"), (int, float)))
            print(f"{scene:14s} {m:18s} {summary}")
            if m == "spherical-exact":
                expect(all(g["status"] == "held" for g in gl.values()), f"{scene} spherical-exact (gl) must pass every default gate")
            if m == "planar" and scene == "ground-clip":
                g = gl[("pixel.alpha.max", "candidate")]
                expect(g["status"] == "failed" and g["value"] > 0.3, f"ground-clip planar (gl) must fail pixel.alpha.max at its seam: {g}")

    # Nothing is written when the environment has no EGL.
    env = dict(os.environ, __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent")
    out = os.path.join(tmp, "no-egl")
    r = subprocess.run([SBV, "render", os.path.join(SRC, "scenes/ground-clip/ground-clip.gltf"), "--backend", "gl", "--out", out],
                       env=env, capture_output=True, text=True)
    expect(r.returncode == 4 and "no EGL display" in r.stderr, f"no EGL: exit {r.returncode}, {r.stderr.strip()}")
    expect(not os.path.exists(out), "no EGL: no output folder")

print(f"{len(failures)} failures")
sys.exit(1 if failures else 0)
