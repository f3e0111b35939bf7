#!/usr/bin/env python3
"""Opens sbv's HTML reports in headless Chromium and checks them from the DOM.

Usage: check_reports.py SBV CHROMIUM SOURCE_DIR OUT_DIR

Makes a validate report with failing and holding gates (and its --embed
twin, moved to another folder), a check report and a pareto report; for
each, a copy of the page with a small script is loaded by Chromium
(--dump-dom after the load event), and the script's findings are read
back: every <img> and every magnified crop decodes, every plot the run
should have is there, the gate table lists failures first, the
shared-scale tick swaps every method's own |alpha error| picture for its
shared-scale one, no text of a plot overprints another, and each frame's
point sits on the tick that names its time; on the pareto page every
point names its configuration and fps on hover and has a min-max
whisker, and a click on a legend item hides its series; a failed popping
gate shows crops of both frames of its worst pair; the image viewer,
pointed at each method's worst alpha pixel (results.json), shows the
magnifier and a difference equal to pixel.alpha.max, and its slider lays
the reference over the render (also in the --embed page, moved away,
where exposure +2 stops must brighten the render and 0 restore it). A copy of the validate report
with one image deleted, two overprinting labels and the tick wrapped out
of its CSS rule's reach must be caught (negative controls).
A screenshot of each page is left in OUT_DIR as the test's artifact.
Exit 1 on a finding.
"""
import json
import os
import re
import shutil
import subprocess
import sys

SBV, CHROMIUM, SRC, OUT = sys.argv[1:5]
PROBE = r"""
<script>
window.addEventListener('load', async () => {
  const imgs = [...document.images];
  const broken = imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => (i.getAttribute('src') || '').slice(0, 60));
  const crops = [...document.querySelectorAll('.zoom')].map(z => getComputedStyle(z).backgroundImage.replace(/^url\("?|"?\)$/g, ''));
  const crop_ok = await Promise.all(crops.map(u => new Promise(r => { const i = new Image(); i.onload = () => r(i.naturalWidth > 0); i.onerror = () => r(false); i.src = u; })));
  const out = {
    images: imgs.length,
    broken,
    crops: crops.length,
    broken_crops: crop_ok.filter(ok => !ok).length,
    gate_status: [...document.querySelectorAll('#gates tr[data-status]')].map(r => +r.dataset.status),
    plots: [...document.querySelectorAll('svg')].map(s => s.id || s.getAttribute('class') || 'svg'),
    external: imgs.filter(i => !(i.getAttribute('src') || '').startsWith('data:')).length,
    h1: (document.querySelector('h1') || {}).textContent || '',
    verdict: (document.getElementById('verdict') || {}).textContent || '',
    command: !!document.getElementById('command'),
    build: (document.getElementById('build') || {}).textContent || '',
    run: (document.getElementById('run') || {}).textContent || '',
    no_gates: !!document.getElementById('no-gates'),
    // U+A7FB (the reversed F of FLIP) lacks a glyph in the fonts here.
    reversed_f: document.body.innerText.includes('\uA7FB'),
    mirrored_f: document.querySelectorAll('.mirror').length,
    stage_colours: Object.fromEntries([...document.querySelectorAll('rect[data-stage]')].map(r => [r.dataset.stage, r.getAttribute('fill')])),
    warnings: !!document.getElementById('warnings'),
    pop_pairs: document.querySelectorAll('figure.pop-pair .zoom').length,
  };
  // The per-method |alpha error| scales: own pictures shown, shared ones a click away.
  const shown = sel => [...document.querySelectorAll(sel)].filter(e => e.offsetParent !== null).length;
  const toggle = document.getElementById('shared-scale');
  out.scales = {own: shown('.pics img.own'), shared: shown('.pics img.shared')};
  if (toggle) {
    toggle.click();
    out.scales.own_ticked = shown('.pics img.own');
    out.scales.shared_ticked = shown('.pics img.shared');
    toggle.click();
  }
  // Text in a plot must not overprint other text.
  out.overlaps = [];
  for (const svg of document.querySelectorAll('svg')) {
    const boxes = [...svg.querySelectorAll('text')].filter(t => t.textContent.trim()).map(t => [t.textContent, t.getBoundingClientRect()]);
    for (let i = 0; i < boxes.length; ++i)
      for (let j = i + 1; j < boxes.length; ++j) {
        const [a, p] = boxes[i], [b, q] = boxes[j];
        if (Math.min(p.right, q.right) - Math.max(p.left, q.left) > 1 && Math.min(p.bottom, q.bottom) - Math.max(p.top, q.top) > 1)
          out.overlaps.push(`${svg.id || 'svg'}: "${a}" / "${b}"`);
      }
  }
  // Each frame's point on the per-frame plot sits on the tick naming its time, where there is one.
  out.on_tick = 0;
  out.off_tick = [];
  for (const c of document.querySelectorAll('#frame-curves circle[data-t]')) {
    const tick = [...document.querySelectorAll('#frame-curves text.xtick')].find(x => Math.abs(+x.dataset.v - +c.dataset.t) < 1e-9);
    if (!tick) continue;
    if (Math.abs(+tick.getAttribute('x') - +c.getAttribute('cx')) < 0.5) ++out.on_tick;
    else out.off_tick.push(c.dataset.t);
  }
  // Plot points name themselves; a click on a legend item hides its series.
  out.points = document.querySelectorAll('g.point').length;
  out.titled = [...document.querySelectorAll('g.point')].filter(g => /fps/.test((g.querySelector('title') || {}).textContent || '')).length;
  out.whiskers = document.querySelectorAll('g.point line').length;
  const item = document.querySelector('.legend-item');
  if (item) {
    const svg = item.ownerSVGElement;
    const vis = () => [...svg.querySelectorAll('[data-series]:not(.legend-item)')].filter(e => getComputedStyle(e).display !== 'none').length;
    const before = vis();
    item.dispatchEvent(new MouseEvent('click', {bubbles: true}));
    out.toggle = [before, vis()];
    item.dispatchEvent(new MouseEvent('click', {bubbles: true}));
    out.toggle.push(vis());
  }
  // The viewer: the pointer at a method's worst alpha pixel shows the magnifier
  // and a difference equal to results.json's pixel.alpha.max; the slider lays
  // the reference over the render.
  out.viewer = [];
  for (const v of document.querySelectorAll('.viewer')) {
    const m = v.dataset.method, px = (window.sbvProbeAt || {})[m], img = v.querySelector('.stack .main');
    if (!px || !img) continue;
    const r = img.getBoundingClientRect();
    img.dispatchEvent(new MouseEvent('mousemove', {bubbles: true, clientX: r.left + (px[0] + 0.5) * r.width / img.naturalWidth,
                                                   clientY: r.top + (px[1] + 0.5) * r.height / img.naturalHeight}));
    const slider = v.querySelector('.swipe-pos'), top = v.querySelector('.stack .ref');
    slider.value = 100;
    slider.dispatchEvent(new Event('input'));
    out.viewer.push({method: m, text: v.querySelector('.probe').textContent, lens: getComputedStyle(document.getElementById('lens')).display,
                     refs: v.querySelectorAll('img.ref-copy').length, swiped: top.style.clipPath});
  }
  // Exposure +2 stops brightens the first render (read back where the page's images are data: URIs).
  const ex = document.getElementById('exposure'), first = document.querySelector('.viewer .stack .main');
  out.exposure = {enabled: !!ex && !ex.disabled};
  if (ex && !ex.disabled && first) {
    const mean = async img => {
      // Waits on the load event (virtual time waits for it; decode() it does not).
      if (!(img.complete && img.naturalWidth)) await new Promise(r => { img.addEventListener('load', r, {once: true}); img.addEventListener('error', r, {once: true}); });
      const c = document.createElement('canvas'); c.width = img.naturalWidth; c.height = img.naturalHeight;
      const g = c.getContext('2d'); g.drawImage(img, 0, 0);
      try { const d = g.getImageData(0, 0, c.width, c.height).data; let s = 0; for (let i = 0; i < d.length; i += 4) s += d[i] + d[i + 1] + d[i + 2]; return s / (d.length / 4); }
      catch (err) { return null; }  // a file:// image: unreadable, as browsers keep it
    };
    try {
      const before = await mean(first);
      ex.value = 2; ex.dispatchEvent(new Event('input'));
      const after = await mean(first);
      ex.value = 0; ex.dispatchEvent(new Event('input'));
      out.exposure.means = [before, after, await mean(first)];
    } catch (err) { out.exposure.error = String(err); }
  }
  const pre = document.createElement('pre');
  pre.id = 'sbv-dom-check';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>
"""
CHROME = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--allow-file-access-from-files",
          "--no-first-run", "--user-data-dir=" + os.path.join(OUT, "chromium-profile")]
failures = []


def sbv(*args):
    r = subprocess.run([SBV, *args], capture_output=True, text=True)
    if r.returncode > 2:
        sys.exit(f"sbv {' '.join(args)}: exit {r.returncode}\n{r.stderr}")


def dom_check(page, probe_at=None):
    """The probe's findings on `page` (a report.html), and its screenshot;
    probe_at: {method: [x, y]}, where the viewer is pointed at."""
    probe = os.path.join(os.path.dirname(page), "report_probe.html")
    with open(page) as f:
        html = f.read()
    with open(probe, "w") as f:
        f.write(html.replace("</body>", "<script>window.sbvProbeAt = " + json.dumps(probe_at or {}) + ";</script>" + PROBE + "</body>"))
    r = subprocess.run(CHROME + ["--virtual-time-budget=20000", "--dump-dom", "file://" + probe], capture_output=True, text=True, timeout=120)
    m = re.search(r'<pre id="sbv-dom-check">(.*?)</pre>', r.stdout, re.S)
    if not m:
        failures.append(f"{page}: the probe did not run (chromium exit {r.returncode}): {r.stderr[-500:]}")
        return None
    shot = os.path.join(OUT, os.path.basename(os.path.dirname(page)) + ".png")
    subprocess.run(CHROME + ["--window-size=1200,3000", "--screenshot=" + shot, "file://" + page], capture_output=True, timeout=120)
    return json.loads(m.group(1).replace("&quot;", '"').replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">"))


def expect(cond, what):
    if not cond:
        failures.append(what)


os.makedirs(OUT, exist_ok=True)
scene = os.path.join(SRC, "scenes/ground-clip/ground-clip.gltf")
# Thresholds: one gate that must fail (a bound no method meets), others that hold.
th = os.path.join(OUT, "thresholds.json")
with open(th, "w") as f:
    json.dump({"thresholds": [
        {"metric": "pixel.alpha.rmse", "method": "spherical-exact", "bound": 1e-3, "reason": "holds"},
        {"metric": "clipping.score", "method": "planar", "bound": 1e-6, "reason": "fails on purpose: planar billboards show the seam"},
        {"metric": "pixel.alpha.max", "method": "spherical-exact", "bound": 1e-3, "reason": "holds"}]}, f)
runs = {
    "validate": ["validate", scene, "--size", "48x48", "--frames", "0:0.02:0.02", "--metrics", "pixel,clipping,popping,flip,budget",
                 "--thresholds", th, "--out", os.path.join(OUT, "validate")],
    "embedded": ["validate", scene, "--size", "48x48", "--metrics", "pixel,clipping", "--thresholds", th, "--embed",
                 "--out", os.path.join(OUT, "embedded")],
    "check": ["check", scene, "--candidate", os.path.join(OUT, "validate", "planar", "render.exr"), "--time", "0",
              "--out", os.path.join(OUT, "check")],
}
# No thresholds, other methods (the budget's stages first seen in another
# order): the page says there are no gates, and each stage keeps its colour.
runs["nogates"] = ["validate", scene, "--size", "32x32", "--methods", "spherical,planar", "--metrics", "pixel,budget,flip",
                   "--out", os.path.join(OUT, "nogates")]
# A popping failure: its crops are of the worst frame pair.
runs["popping"] = ["validate", os.path.join(SRC, "scenes/flythrough/flythrough.gltf"), "--size", "32x32", "--frames", "1:1.1:0.05",
                   "--methods", "planar", "--metrics", "pixel,popping", "--gate", "planar:popping.score<=1e-9",
                   "--out", os.path.join(OUT, "popping")]
for args in runs.values():
    sbv(*args)
sbv("pareto", scene, "--size", "32x32", "--methods", "planar,spherical", "--scales", "1,2", "--repeats", "1",
    "--out", os.path.join(OUT, "pareto"))
# The embedded page must stand alone: moved away from its images.
alone = os.path.join(OUT, "embedded-alone")
shutil.rmtree(alone, ignore_errors=True)
os.makedirs(alone)
shutil.copy(os.path.join(OUT, "embedded", "report.html"), alone)

def worst_alpha(run):
    """Each method's first-frame worst alpha pixel and error, from results.json."""
    r = json.load(open(os.path.join(OUT, run, "results.json")))
    return {m: (f["frames"][0]["pixel"]["alpha"]["max_pixel"], f["frames"][0]["pixel"]["alpha"]["max"]) for m, f in r["results"].items()}


def check_viewer(name, found, worst):
    expect(len(found["viewer"]) == len(worst), f"{name}: the viewer answered for {len(found['viewer'])} of {len(worst)} methods")
    for w in found["viewer"]:
        (x, y), err = worst[w["method"]]
        m = re.search(r"pixel \((\d+), (\d+)\): alpha reference \S+, \S+ \S+, difference (\S+)$", w["text"])
        ok = m and (int(m.group(1)), int(m.group(2))) == (x, y) and abs(abs(float(m.group(3))) - err) <= 1e-3 * err + 1e-12
        expect(ok and w["lens"] == "block" and w["refs"] == 1 and w["swiped"] == "inset(0px 0% 0px 0px)",
               f"{name}: viewer of {w['method']} at its worst pixel ({x}, {y}), |error| {err}: {w}")


vw = worst_alpha("validate")
v = dom_check(os.path.join(OUT, "validate", "report.html"), {m: p for m, (p, e) in vw.items()})
if v:
    expect(v["images"] >= 10 and not v["broken"], f"validate: {v['images']} images, broken {v['broken']}")
    expect(v["crops"] >= 1 and v["broken_crops"] == 0, f"validate: magnified crops {v['crops']}, broken {v['broken_crops']}")
    for plot in ("method-errors", "frame-curves", "frame-temporal-flip", "frame-popping", "budget-bars", "flip-histogram"):
        expect(plot in v["plots"], f"validate: plot {plot} missing (have {v['plots']})")
    s = v["gate_status"]
    expect(len(s) == 3 and s == sorted(s) and s[0] == 0, f"validate: gate rows not failures first: {s}")
    expect(v["h1"] == "sbv validation report" and v["verdict"].startswith("FAIL") and v["command"],
           f"validate: header {v['h1']!r}, verdict {v['verdict']!r}, command line shown: {v['command']}")
    expect(re.match(r"sbv \d+\.\d+\.\d+\+g[0-9a-f]+", v["build"]) and re.match(r"Run 20\d\d-\d\d-\d\dT.* threads\) in \d+\.\d s", v["run"]),
           f"validate: header's version {v['build']!r} and run {v['run']!r}")
    expect(not v["reversed_f"] and v["mirrored_f"] >= 2, f"validate: U+A7FB in the text {v['reversed_f']}, mirrored F {v['mirrored_f']}")
    sc = v["scales"]
    expect(sc["own"] >= 1 and sc["shared"] == 0 and sc.get("own_ticked") == 0 and sc.get("shared_ticked") == sc["own"],
           f"validate: per-method scales and the shared-scale tick: {sc}")
    expect(v["on_tick"] >= 2 and not v["off_tick"], f"validate: frame points on their ticks {v['on_tick']}, off {v['off_tick']}")
    expect(not v["warnings"], "validate: a warning on a scene with visible particles")
    expect("toggle" in v and v["toggle"][1] < v["toggle"][0] == v["toggle"][2], f"validate: legend click hides and shows: {v.get('toggle')}")
    check_viewer("validate", v, vw)
    # Control: the same answers against a pixel one to the right must be refused.
    before = len(failures)
    check_viewer("control", v, {m: ((x + 1, y), err) for m, ((x, y), err) in vw.items()})
    caught = len(failures) > before
    del failures[before:]
    expect(caught, "negative control: the viewer check accepted answers for the wrong pixel")
n = dom_check(os.path.join(OUT, "nogates", "report.html"))
if n and v:
    expect(not any(x.startswith("frame-") for x in n["plots"]), f"nogates: one frame, yet per-frame plots {n['plots']}")
    expect(n["no_gates"] and n["verdict"].startswith("No gates") and not n["gate_status"],
           f"nogates: no-gates note {n['no_gates']}, verdict {n['verdict']!r}, gate rows {n['gate_status']}")
    shared = set(n["stage_colours"]) & set(v["stage_colours"])
    expect("coverage" in shared and all(n["stage_colours"][k] == v["stage_colours"][k] for k in shared),
           f"budget stage colours differ between reports: {n['stage_colours']} vs {v['stage_colours']}")
for name, r in (("validate", v), ("nogates", n)):
    expect(r is None or not r["overlaps"], f"{name}: text overprints in a plot: {r and r['overlaps'][:5]}")
pp = dom_check(os.path.join(OUT, "popping", "report.html"))
if pp:
    expect(pp["pop_pairs"] == 2 and pp["broken_crops"] == 0 and pp["verdict"].startswith("FAIL"),
           f"popping: crops of the frame pair {pp['pop_pairs']}, broken {pp['broken_crops']}, verdict {pp['verdict']!r}")
ew = worst_alpha("embedded")
e = dom_check(os.path.join(alone, "report.html"), {m: p for m, (p, err) in ew.items()})
if e:
    expect(e["images"] >= 5 and not e["broken"] and e["external"] == 0, f"embedded: {e['images']} images, broken {e['broken']}, external {e['external']}")
    expect(e["crops"] >= 1 and e["broken_crops"] == 0, f"embedded: crops {e['crops']}, broken {e['broken_crops']}")
    check_viewer("embedded", e, ew)
    mb = e["exposure"].get("means")
    expect(e["exposure"]["enabled"] and mb and None not in mb and mb[1] > 1.2 * mb[0] and abs(mb[2] - mb[0]) < 1e-9,
           f"embedded: exposure +2 should brighten the render and 0 restore it: {e['exposure']}")
c = dom_check(os.path.join(OUT, "check", "report.html"))
if c:
    expect(c["images"] >= 3 and not c["broken"], f"check: {c['images']} images, broken {c['broken']}")
    expect(c["gate_status"] and c["gate_status"] == sorted(c["gate_status"]), f"check: gate rows not failures first: {c['gate_status']}")
    expect(c["h1"] == "sbv check report" and c["verdict"].startswith("FAIL"), f"check: header {c['h1']!r}, verdict {c['verdict']!r}")
p = dom_check(os.path.join(OUT, "pareto", "pareto.html"))
if p:
    measures = json.load(open(os.path.join(OUT, "pareto", "pareto.json")))["measures"]
    expect(len(p["plots"]) == len(measures), f"pareto: {len(p['plots'])} plots for {len(measures)} measures")
    expect(p["points"] > 0 and p["titled"] == p["points"] and p["whiskers"] == p["points"],
           f"pareto: {p['points']} points, {p['titled']} with a title naming fps, {p['whiskers']} whiskers")
    expect("toggle" in p and p["toggle"][1] < p["toggle"][0] == p["toggle"][2], f"pareto: legend click hides and shows: {p.get('toggle')}")
    expect(not p["overlaps"], f"pareto: text overprints in a plot: {p['overlaps'][:5]}")
# Negative control: the probe must see an image that does not load.
bad = os.path.join(OUT, "validate-broken")
shutil.rmtree(bad, ignore_errors=True)
shutil.copytree(os.path.join(OUT, "validate"), bad)
os.remove(os.path.join(bad, "planar", "alpha_error.png"))
# ... and two overprinting labels, and the scale tick wrapped where its CSS
# rule cannot reach the pictures (the slip the tick once had).
with open(os.path.join(bad, "report.html")) as f:
    page = f.read()
page = page.replace('<input type="checkbox" id="shared-scale">', '<p><input type="checkbox" id="shared-scale"></p>')
page = page.replace("</body>", '<svg id="overlap-control" width="200" height="40"><text x="10" y="20">label one</text>'
                    '<text x="30" y="22">label two</text></svg></body>')
with open(os.path.join(bad, "report.html"), "w") as f:
    f.write(page)
b = dom_check(os.path.join(bad, "report.html"))
expect(b is not None and len(b["broken"]) == 1, f"negative control: the probe should report 1 broken image, got {b and b['broken']}")
expect(b is not None and any(o.startswith("overlap-control:") for o in b["overlaps"]),
       f"negative control: the probe should report the overprinting labels, got {b and b['overlaps']}")
expect(b is not None and b["scales"].get("shared_ticked") == 0,
       f"negative control: the wrapped tick should show no shared picture, got {b and b['scales']}")
for f in failures:
    print("FAIL", f)
print(f"{len(failures)} finding(s); screenshots in {OUT}")
sys.exit(1 if failures else 0)
