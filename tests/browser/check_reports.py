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
  // Layout, before anything is clicked: no text, picture, crop or plot of
  // the page lies over another (a plot's own text is checked below), and
  // nothing lies off the page or is clipped by its box.
  const boxes = [];
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let t = walker.nextNode(); t; t = walker.nextNode()) {
    const el = t.parentElement;
    if (!t.textContent.trim() || !el || el.closest('svg, script, style, #sbv-dom-check') || el.offsetParent === null) continue;
    const range = document.createRange(); range.selectNodeContents(t);
    for (const r of range.getClientRects()) if (r.width > 0 && r.height > 0) boxes.push([el, t.textContent.trim().slice(0, 40), r]);
  }
  for (const el of document.querySelectorAll('img, svg, .zoom'))
    if (el.offsetParent !== null && !el.matches('.stack .ref') && !el.closest('svg svg'))
      boxes.push([el, el.tagName.toLowerCase() + ':' + (el.id || el.getAttribute('alt') || el.getAttribute('class') || ''), el.getBoundingClientRect()]);
  const layout = {boxes: boxes.length, overlaps: [], cut: []};
  for (let i = 0; i < boxes.length; ++i) {
    const [e, a, p] = boxes[i];
    if (p.left + scrollX < -1 || p.top + scrollY < -1) layout.cut.push(`off the page: "${a}"`);
    for (let j = i + 1; j < boxes.length; ++j) {
      const [f, b, q] = boxes[j];
      if (e.contains(f) || f.contains(e)) continue;
      if (Math.min(p.right, q.right) - Math.max(p.left, q.left) > 1 && Math.min(p.bottom, q.bottom) - Math.max(p.top, q.top) > 1)
        layout.overlaps.push(`"${a}" / "${b}"`);
    }
  }
  for (const el of document.body.querySelectorAll('*')) {
    const st = getComputedStyle(el);
    if (el.offsetParent === null || el.closest('svg')) continue;
    if ((st.overflowX !== 'visible' && el.scrollWidth > el.clientWidth + 1) || (st.overflowY !== 'visible' && el.scrollHeight > el.clientHeight + 1))
      layout.cut.push(`clipped by its box: ${el.tagName.toLowerCase()}.${el.className} "${el.textContent.trim().slice(0, 40)}"`);
  }
  // Flex rows of tick labels (colour bars): a label past its row's end runs into the next thing.
  for (const row of document.querySelectorAll('.ticks')) {
    const r = row.getBoundingClientRect();
    for (const span of row.children) {
      const q = span.getBoundingClientRect();
      if (q.right > r.right + 1 || q.left < r.left - 1) layout.cut.push(`past its colour bar: "${span.textContent}"`);
    }
  }
  const out = {
    layout,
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
    run_differences: [...document.querySelectorAll('#run-differences li')].map(li => li.textContent),
    // Each ring on a per-frame curve that links: to a figure of that frame whose pictures load.
    worst_links: [...document.querySelectorAll('a.worst-link')].map(a => {
      const id = (a.getAttribute('href') || '').slice(1), t = document.getElementById(id), ring = a.querySelector('circle.worst');
      const pics = t ? [...t.querySelectorAll('img')] : [];
      return {id, found: !!t, images: pics.length, loaded: pics.filter(i => i.complete && i.naturalWidth > 0).length,
              ring_t: ring ? +ring.dataset.t : null, time: t ? +t.dataset.time : null};
    }),
    // Each method's own |alpha error| colour bar (shown by default): its ticks.
    colour_bars: Object.fromEntries([...document.querySelectorAll('.viewer')].map(v => [v.dataset.method,
      [...v.querySelectorAll('.cbar')].filter(c => c.offsetParent !== null).map(c => [...c.querySelectorAll('.ticks span')].map(x => x.textContent))])),
  };
  // Plots with points (pareto): every point inside its plot's frame, and
  // the axes fitted to them: on each axis the room beside the outermost
  // points and whisker ends (read back through the frame's ranges) is at most a tenth of a
  // decade on a log axis or 5 % of the points' span, whichever is larger.
  out.fit = [];
  for (const svg of document.querySelectorAll('svg')) {
    const pts = [...svg.querySelectorAll('g.point circle')];
    const frame = svg.querySelector('rect.frame');
    if (!pts.length || !frame) continue;
    const fx = +frame.getAttribute('x'), fy = +frame.getAttribute('y'), fw = +frame.getAttribute('width'), fh = +frame.getAttribute('height');
    const axis = (attr, px, lo_px, len, flip) => {
      const [lo, hi, kind] = frame.getAttribute(attr).split(' ');
      const u = px.map(p => +lo + (flip ? lo_px + len - p : p - lo_px) / len * (hi - lo));
      const a = Math.min(...u), b = Math.max(...u), slack = Math.max(kind === 'log' ? 0.1 : 0, 0.05 * (b - a)) + (hi - lo) / len;
      return {room: [a - lo, hi - b], allowed: slack, fits: a - lo <= slack && hi - b <= slack};
    };
    const xs = pts.map(c => +c.getAttribute('cx')), ys = pts.map(c => +c.getAttribute('cy'));
    // A point's min-max whisker is part of what the axis must show.
    const wx = [], wy = [];
    for (const l of svg.querySelectorAll('g.point line')) {
      wx.push(+l.getAttribute('x1'), +l.getAttribute('x2'));
      wy.push(+l.getAttribute('y1'), +l.getAttribute('y2'));
    }
    const outside = pts.filter((c, k) => xs[k] < fx - 0.5 || xs[k] > fx + fw + 0.5 || ys[k] < fy - 0.5 || ys[k] > fy + fh + 0.5).length;
    out.fit.push({plot: svg.querySelector('title') ? svg.querySelector('title').textContent : 'svg', points: pts.length, outside,
                  x: axis('data-x', xs.concat(wx), fx, fw, false), y: axis('data-y', ys.concat(wy), fy, fh, true)});
  }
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
    if r.returncode > 2 or r.returncode < 0:  # a crash (a signal: ASan aborts) as well as bad input
        sys.exit(f"sbv {' '.join(args)}: exit {r.returncode}\n{r.stderr}")


def dom_check(page, probe_at=None):
    """The probe's findings on `page` (a report.html), and its screenshot;
    probe_at: {method: [x, y]}, where the viewer is pointed at."""
    probe = os.path.join(os.path.dirname(page), "report_probe.html")
    with open(page) as f:
        html = f.read()
    with open(probe, "w") as f:
        f.write(html.replace("</body>", "<script>window.sbvProbeAt = " + json.dumps(probe_at or {}) + ";</script>" + PROBE + "</body>"))
    r = subprocess.run(CHROME + ["--window-size=1200,3000", "--virtual-time-budget=20000", "--dump-dom", "file://" + probe], capture_output=True, text=True, timeout=120)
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
# Thresholds set on the nogates run, used on a run of another size: the
# page must say, at the top, how this run differs from theirs.
if os.path.exists(os.path.join(OUT, "baseline.json")):
    os.remove(os.path.join(OUT, "baseline.json"))
sbv("baseline", os.path.join(OUT, "nogates"), "--out", os.path.join(OUT, "baseline.json"))
sbv("validate", scene, "--size", "24x24", "--methods", "spherical,planar", "--metrics", "pixel,budget,flip",
    "--thresholds", os.path.join(OUT, "baseline.json"), "--out", os.path.join(OUT, "differs"))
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


def check_worst_links(name, found, run):
    """Each method's worst frames (results.json) are ringed and linked to a
    figure of that frame whose pictures load."""
    r = json.load(open(os.path.join(OUT, run, "results.json")))
    want = {}
    for m, res in r["results"].items():
        rmse = [f["pixel"]["alpha"]["rmse"] for f in res["frames"]]
        w = res["pixel"]["worst_frame"]
        expect(w["time"] == res["frames"][rmse.index(max(rmse))]["time"],
               f"{name}: {m}'s pixel.worst_frame {w} is not the frame of its largest alpha RMSE {rmse}")
        want["worst-pixel-" + m] = w["time"]
        if "pictures" in res.get("popping", {}):
            want["worst-popping-" + m] = res["popping"]["where"]["time"]
    got = {x["id"]: x for x in found["worst_links"]}
    expect(set(got) == set(want), f"{name}: worst-frame links {sorted(got)}, expected {sorted(want)}")
    for k, t in want.items():
        x = got.get(k)
        expect(x and x["found"] and x["images"] >= 1 and x["loaded"] == x["images"] and x["ring_t"] == t == x["time"],
               f"{name}: the ring for {k} (t = {t}) should link to a figure of that frame whose pictures load: {x}")


def check_fit(name, found):
    expect(found["fit"], f"{name}: no plot with points")
    for f in found["fit"]:
        ok = f["outside"] == 0 and f["x"]["fits"] and f["y"]["fits"]
        expect(ok, f"{name}: axes should fit the points (all inside the frame, little room beside them): {f}")


def check_layout(name, found):
    lay = found["layout"]
    expect(lay["boxes"] > 10 and not lay["overlaps"] and not lay["cut"],
           f"{name}: layout of {lay['boxes']} boxes: overlapping {lay['overlaps'][:5]}, cut off {lay['cut'][:5]}")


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
    check_worst_links("validate", v, "validate")
    results = json.load(open(os.path.join(OUT, "validate", "results.json")))
    for m, (_, _) in vw.items():
        top = results["heatmaps"]["alpha_error_by_method"][m]["max"]
        bars = v["colour_bars"].get(m, [])
        expect(bars and bars[0][-1] == "%.2g" % top and len(bars[0]) == 5,
               f"validate: {m}'s own colour bar should end at its scale's top {top:.2g} over 4 decades: {bars}")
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
d = dom_check(os.path.join(OUT, "differs", "report.html"))
if d:
    expect(any("size" in x for x in d["run_differences"]), f"differs: the page should list the size among the run's differences: {d['run_differences']}")
    check_layout("differs", d)
pp = dom_check(os.path.join(OUT, "popping", "report.html"))
if pp:
    expect(pp["pop_pairs"] == 2 and pp["broken_crops"] == 0 and pp["verdict"].startswith("FAIL"),
           f"popping: crops of the frame pair {pp['pop_pairs']}, broken {pp['broken_crops']}, verdict {pp['verdict']!r}")
    check_worst_links("popping", pp, "popping")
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
    check_fit("pareto", p)
for name, r in (("validate", v), ("nogates", n), ("popping", pp), ("embedded", e), ("check", c), ("pareto", p)):
    if r:
        check_layout(name, r)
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
# ... text laid over the title, text off the page's left edge, and a worst
# frame's figure that its ring no longer reaches.
page = page.replace("</body>", '<div style="position:absolute;left:30px;top:25px">layout control</div>'
                    '<div style="position:absolute;left:-90px;top:300px">cut control</div></body>')
page = page.replace('id="worst-pixel-planar"', 'id="renamed-planar"')
with open(os.path.join(bad, "report.html"), "w") as f:
    f.write(page)
b = dom_check(os.path.join(bad, "report.html"))
expect(b is not None and len(b["broken"]) == 1, f"negative control: the probe should report 1 broken image, got {b and b['broken']}")
expect(b is not None and any(o.startswith("overlap-control:") for o in b["overlaps"]),
       f"negative control: the probe should report the overprinting labels, got {b and b['overlaps']}")
expect(b is not None and b["scales"].get("shared_ticked") == 0,
       f"negative control: the wrapped tick should show no shared picture, got {b and b['scales']}")
expect(b is not None and any("layout control" in o for o in b["layout"]["overlaps"]) and any("cut control" in c for c in b["layout"]["cut"]),
       f"negative control: the probe should report the text over the title and the text off the page, got {b and b['layout']}")
if b:
    before = len(failures)
    check_worst_links("control", b, "validate")
    caught = any("worst-pixel-planar" in f for f in failures[before:])
    del failures[before:]
    expect(caught, "negative control: a ring whose figure is gone was not reported")
# ... and a pareto point outside its plot's frame.
badp = os.path.join(OUT, "pareto-broken")
shutil.rmtree(badp, ignore_errors=True)
shutil.copytree(os.path.join(OUT, "pareto"), badp)
with open(os.path.join(badp, "pareto.html")) as f:
    page = f.read()
page = page.replace("</svg>", '<g class="point"><circle cx="2" cy="2" r="3"/></g></svg>', 1)
# ... and, in the second plot, an x axis that claims two more decades than it shows.
k = page.index('class="frame"', page.index("</svg>"))
lo, hi, kind = re.search(r'data-x="(\S+) (\S+) (\w+)"', page[k:]).groups()
page = page[:k] + page[k:].replace(f'data-x="{lo} {hi} {kind}"', f'data-x="{float(lo) - 2} {hi} {kind}"', 1)
with open(os.path.join(badp, "pareto.html"), "w") as f:
    f.write(page)
bp = dom_check(os.path.join(badp, "pareto.html"))
if bp:
    before = len(failures)
    check_fit("control", bp)
    caught = failures[before:]
    del failures[before:]
    expect(len(caught) == 2, f"negative control: a pareto point outside its frame and a widened axis should be reported: {caught}")
for f in failures:
    print("FAIL", f)
print(f"{len(failures)} finding(s); screenshots in {OUT}")
sys.exit(1 if failures else 0)
