"""What the checks of outside renderers share (check_three.py,
check_playcanvas.py): the bundled scenes' views from `sbv camera`, a
browser engine's render (ENGINE/render.mjs) as an EXR, sbv's own render
of the same view, the agreement of two alpha images, `sbv check` of a
candidate with a scene's spherical gates, and the findings."""
import json
import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = ["ground-clip", "duck-smoke", "single-sphere", "flythrough", "explosion"]
ROWS = 64
# Agreement of an engine with the sbv method it implements: alpha RMS, and
# at most OVER_PERCENT of the pixels differing by more than OVER (where a
# mesh's silhouette edge passes a pixel centre, GL's rasterizer and sbv's
# distance map may decide it differently, and a particle behind shows or not).
RMS_DIFF = 0.004
OVER = 0.02
OVER_PERCENT = 0.1
CFG = {}  # sbv, chromium, node_modules, src: set by the script
FAILURES = []


def run(args, **kw):
    r = subprocess.run(args, capture_output=True, text=True, **kw)
    if r.returncode not in (0, 2):
        sys.exit(f"{' '.join(args)}: exit {r.returncode}\n{r.stdout[-2000:]}{r.stderr[-2000:]}")
    return r


def expect(cond, what):
    if not cond:
        FAILURES.append(what)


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


def agrees(d, over_percent=OVER_PERCENT):
    return d["rms"] <= RMS_DIFF and d["over_percent"] <= over_percent


def browser_render(engine, scene, work, view, particles, slip="", **job):
    """An engine's alpha for the view (tests/renderers/ENGINE/render.mjs), as
    an EXR with channel A, and what the page reported."""
    stem = f"{work}/{engine}{slip and '-' + slip}"
    with open(stem + ".job.json", "w") as f:
        json.dump(dict(job, chromium=CFG["chromium"], node_modules=CFG["node_modules"], scene=meshes_for_engines(scene), view=view,
                       particles=particles,
                       out=stem + ".pfm", slip=slip), f)
    r = subprocess.run(["node", f"{HERE}/{engine}/render.mjs", stem + ".job.json"], capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        sys.exit(f"{engine} render of {scene}: exit {r.returncode}\n{r.stdout[-2000:]}{r.stderr[-3000:]}")
    info = json.loads(r.stdout.strip().splitlines()[-1])
    run(["oiiotool", stem + ".pfm", "--chnames", "A", "-d", "float", "-o", stem + ".exr"])
    return stem + ".exr", info


def spherical_gates(name, work):
    """The scene's gates on method spherical that check computes, as the candidate's."""
    path = f"{CFG['src']}/scenes/{name}/thresholds.json"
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
    args = [CFG["sbv"], "--quiet", "check", scene, "--candidate", candidate, "--no-diagnose", "--out", out]
    run(args + (["--thresholds", th] if th else []))
    r = json.load(open(f"{out}/results.json"))
    f = r["results"]["candidate"]["frames"][0]
    return {"alpha_rmse": f["pixel"]["alpha"]["rmse"], "alpha_max": f["pixel"]["alpha"]["max"], "clipping": f["clipping"]["score"],
            "gates": {g["metric"]: g["status"] for g in r["gates"]} if th else {}}


def without_detail(name, work):
    """The scene in `work`, its particles' detail textures removed (the
    engines' billboards have none), and whether it had any."""
    shutil.rmtree(f"{work}/scene", ignore_errors=True)
    shutil.copytree(f"{CFG['src']}/scenes/{name}", f"{work}/scene")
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


def meshes_for_engines(scene):
    """A copy of `scene` (beside it, .engines.gltf) for the engines' glTF
    loaders: the particles' POINTS primitives lose their morph targets and
    the animations that drive them (the engines draw the particles from
    `sbv camera --particles`, at the view's time, and hide those points)."""
    g = json.load(open(scene))
    nodes = set()
    for m in g.get("meshes", []):
        if any("SBV_particles" in p.get("extensions", {}) for p in m["primitives"]):
            for p in m["primitives"]:
                p.pop("targets", None)
            m.pop("weights", None)
            nodes |= {i for i, n in enumerate(g.get("nodes", [])) if n.get("mesh") == g["meshes"].index(m)}
    for a in g.get("animations", []):
        a["channels"] = [c for c in a["channels"] if c["target"].get("node") not in nodes]
    g["animations"] = [a for a in g.get("animations", []) if a["channels"]]
    if not g["animations"]:
        del g["animations"]
    out = os.path.splitext(scene)[0] + ".engines.gltf"
    with open(out, "w") as f:
        json.dump(g, f)
    return out


def view_of(name, work):
    """A bundled scene (detail textures removed) at ROWS rows: its path,
    whether it had detail textures, the size, and `sbv camera`'s view and
    particle files."""
    scene, had_detail = without_detail(name, work)
    aspect = json.loads(run([CFG["sbv"], "camera", scene, "--json"]).stdout)["aspect"]
    size = f"{max(1, round(ROWS * aspect))}x{ROWS}"
    view, particles = f"{work}/view.json", f"{work}/particles.json"
    with open(view, "w") as f:
        f.write(run([CFG["sbv"], "camera", scene, "--size", size, "--json", "--particles", particles]).stdout)
    return scene, had_detail, size, view, particles


def scenes(out):
    """Each bundled scene's name, work folder (made) and view_of()."""
    os.makedirs(out, exist_ok=True)
    for name in SCENES:
        work = f"{out}/{name}"
        os.makedirs(work, exist_ok=True)
        yield name, work, view_of(name, work)


def sbv_render(scene, size, method, out, *extra):
    run([CFG["sbv"], "--quiet", "render", scene, "--size", size, "--method", method, *extra, "--out", out])
    return f"{out}/render.exr"


def docs_table_agrees(table, docs, rel=0.05, eps=1e-4):
    """The table of `docs` (a Markdown file) whose header is `table`'s holds
    the same rows with numbers within `rel` (or `eps`) of `table`'s: the
    page states what the test measures, to rounding and to the few last
    bits another CPU's SwiftShader or Cycles kernels may change. A finding
    names the first cell that differs."""
    number = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")
    lines = [l for l in table.splitlines() if l.startswith("|")]
    page = open(docs).read().splitlines()
    if lines[0] not in page:
        expect(False, f"{docs}: no table with the header {lines[0]!r}")
        return
    start = page.index(lines[0])
    shown = [l for l in page[start:start + len(lines)] if l.startswith("|")]
    for want, got in zip(lines[2:], shown[2:]):
        a, b = want.split("|"), got.split("|")
        same = len(a) == len(b) and all(
            len(number.findall(x)) == len(number.findall(y)) and
            all(abs(float(u) - float(v)) <= max(eps, rel * abs(float(u))) for u, v in zip(number.findall(x), number.findall(y)))
            and number.sub("", x) == number.sub("", y)
            for x, y in zip(a, b))
        expect(same, f"{docs}: the table row {got!r} differs from this run's {want!r}")
    expect(len(shown) == len(lines), f"{docs}: the table has {len(shown) - 2} rows, this run {len(lines) - 2}")


def docs_table_control(table, docs):
    """docs_table_agrees must catch a table whose last row's first number
    is 20 % off (the negative control of the docs comparison)."""
    lines = table.splitlines()
    cells = lines[-1].split("|")
    k = next(i for i, c in enumerate(cells) if re.search(r"\d", c) and i > 2)
    m = re.search(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", cells[k])
    cells[k] = cells[k][:m.start()] + repr(float(m.group()) * 1.2 + 1e-3) + cells[k][m.end():]
    before = len(FAILURES)
    docs_table_agrees("\n".join(lines[:-1] + ["|".join(cells)]), docs)
    caught = len(FAILURES) > before
    del FAILURES[before:]
    expect(caught, f"negative control: a table cell 20 % off was not caught in {docs}")


def finish(out, table_name):
    for f in FAILURES:
        print("FAIL", f)
    print(f"{len(FAILURES)} finding(s); table in {out}/{table_name}")
    return 1 if FAILURES else 0
