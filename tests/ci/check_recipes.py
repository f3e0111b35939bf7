#!/usr/bin/env python3
"""The CI recipes in docs/ci run: both workflow files parse and hold what
their CI system needs, and every sbv command in them is run for real (the
clone of sbv replaced by this build); the CTest project and the pytest
file gate a good candidate (pass) and a planar one (fail: the controls).

Usage: check_recipes.py SBV SOURCE_DIR OUT_DIR (PYTHONPATH holds the module)."""
import os, re, shlex, shutil, subprocess, sys

import yaml

SBV, SRC, OUT = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
CI = os.path.join(SRC, "docs", "ci")
shutil.rmtree(OUT, ignore_errors=True)
os.makedirs(OUT)


def check(ok, what):
    if not ok:
        print("FAIL", what)
        sys.exit(1)
    print("ok  ", what)


def sbv_commands(lines):
    """The sbv invocations in a list of shell lines (continuations joined)."""
    text = "\n".join(lines).replace("\\\n", " ")
    return [l.strip() for l in text.splitlines() if l.strip().startswith("sbv/build/validate/sbv ")]


def run_recipe(name, commands):
    """Each command with this build and this checkout's scenes, in a fresh folder."""
    work = os.path.join(OUT, name)
    os.makedirs(work)
    for c in commands:
        argv = shlex.split(c)
        argv = [SBV if a == "sbv/build/validate/sbv" else a.replace("sbv/scenes/", SRC + "/scenes/") for a in argv]
        r = subprocess.run(argv, cwd=work, capture_output=True, text=True)
        check(r.returncode == 0, f"{name}: {c[:90]}... exits 0 ({r.stderr.strip()[-200:]})")
    return work


# ---- GitHub Actions ----------------------------------------------------------
gh = yaml.safe_load(open(os.path.join(CI, "github-actions.yml")))
steps = gh["jobs"]["sbv"]["steps"]
check(gh[True] if True in gh else gh["on"], "github: triggers")  # YAML 1.1 reads the key `on` as True
check(any(s.get("uses", "").startswith("actions/checkout") for s in steps), "github: checks out the repository")
runs = [s["run"] for s in steps if "run" in s]
check(any("GITHUB_STEP_SUMMARY" in r for r in runs), "github: appends the summary to the step summary")
work = run_recipe("github", sbv_commands("\n".join(runs).splitlines()))
check(os.path.exists(os.path.join(work, "junit.xml")) and open(os.path.join(work, "summary.md")).read().startswith("### sbv: pass"),
      "github: junit.xml written, summary.md says pass")

# ---- GitLab CI ---------------------------------------------------------------
gl = yaml.safe_load(open(os.path.join(CI, "gitlab-ci.yml")))
job = gl["sbv-accuracy"]
check(job["artifacts"]["reports"]["junit"] == "junit.xml" and job["allow_failure"]["exit_codes"] == [1],
      "gitlab: the JUnit report and exit 1 as an allowed warning")
work = run_recipe("gitlab", sbv_commands(job["script"]))
check(os.path.exists(os.path.join(work, "junit.xml")), "gitlab: junit.xml written")

# Candidates for the other two: the recipe's render (spherical) and a planar one.
good = os.path.join(OUT, "github", "frames", "render.exr")
scene = os.path.join(SRC, "scenes", "ground-clip", "ground-clip.gltf")
r = subprocess.run([SBV, "render", scene, "--size", "128x128", "--method", "planar", "--out", os.path.join(OUT, "planar")], capture_output=True)
bad = os.path.join(OUT, "planar", "render.exr")
check(r.returncode == 0, "a planar candidate for the controls")

# ---- CTest -------------------------------------------------------------------
# cmake and ctest are not built with the sanitizers: no preloaded ASan.
plain = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
for label, cand, want in (("good", good, 0), ("planar", bad, 8)):
    b = os.path.join(OUT, "ctest-" + label)
    c = subprocess.run(["cmake", "-S", os.path.join(CI, "ctest"), "-B", b, f"-DSBV={SBV}", f"-DSCENE={scene}", f"-DCANDIDATE={cand}"],
                       capture_output=True, text=True, env=plain)
    check(c.returncode == 0, f"ctest ({label}): configures")
    t = subprocess.run(["ctest", "--test-dir", b], capture_output=True, text=True, env=plain)
    check((t.returncode == 0) == (want == 0), f"ctest ({label}): {'passes' if want == 0 else 'fails (control)'}")

# ---- pytest ------------------------------------------------------------------
for label, cand, ok in (("good", good, True), ("planar", bad, False)):
    env = dict(os.environ, SBV_SCENE=scene, SBV_CANDIDATE=cand)
    p = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", os.path.join(CI, "test_renderer_accuracy.py")],
                       capture_output=True, text=True, env=env, cwd=OUT)
    print(p.stdout.strip().splitlines()[-1] if p.stdout.strip() else p.stderr[-300:])
    check((p.returncode == 0) == ok, f"pytest ({label}): {'passes' if ok else 'fails (control)'}")
print("all CI recipes checked")
