// What the browser renderers share: a page run in headless Chromium
// (puppeteer-core driving the installed browser; it downloads none), its
// files served on the loopback (module scripts need http: Chromium
// refuses them from file://), and the alpha it reads back written as PFM.
import fs from 'node:fs';
import http from 'node:http';
import {createRequire} from 'node:module';
import path from 'node:path';
import {fileURLToPath} from 'node:url';

const TYPES = {'.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json', '.gltf': 'model/gltf+json',
               '.glb': 'model/gltf-binary', '.bin': 'application/octet-stream', '.png': 'image/png', '.jpg': 'image/jpeg',
               '.html': 'text/html', '.wasm': 'application/wasm'};

// Serves `page` at /, `pageJob` at /job.json and each roots[prefix] folder
// below its prefix; loads the page and waits for window.sbvResult, which
// it returns (an error the page reports, or its console, is thrown).
export async function renderPage({chromium, page, pageJob, roots, puppeteer, timeout = 300000}) {
  const server = http.createServer((req, res) => {
    const url = decodeURIComponent(new URL(req.url, 'http://localhost').pathname);
    const send = (body, type) => { res.writeHead(200, {'content-type': type}); res.end(body); };
    if (url === '/') return send(page, 'text/html');
    if (url === '/job.json') return send(JSON.stringify(pageJob), 'application/json');
    for (const [prefix, root] of Object.entries(roots)) {
      if (!url.startsWith(prefix)) continue;
      const file = path.resolve(root, url.slice(prefix.length));
      if (!file.startsWith(root + path.sep) || !fs.existsSync(file)) break;
      return send(fs.readFileSync(file), TYPES[path.extname(file)] || 'application/octet-stream');
    }
    res.writeHead(404);
    res.end();
  });
  await new Promise(r => server.listen(0, '127.0.0.1', r));
  const browser = await puppeteer.launch({executablePath: chromium, headless: true,
    args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--ignore-gpu-blocklist']});
  try {
    const tab = await browser.newPage();
    const log = [];
    tab.on('console', m => log.push(m.text()));
    tab.on('pageerror', e => log.push(String(e)));
    await tab.goto(`http://127.0.0.1:${server.address().port}/`);
    await tab.waitForFunction('window.sbvResult', {timeout});
    const result = await tab.evaluate(() => window.sbvResult);
    if (result.error) throw new Error(result.error + '\n' + log.join('\n'));
    return result;
  } finally {
    await browser.close();
    server.close();
  }
}

// PFM: greyscale float32, little-endian (scale -1), rows bottom-up as a
// GL read-back has them; `alpha` is that read-back in base64.
export function writePfm(file, [width, height], alpha) {
  fs.writeFileSync(file, Buffer.concat([Buffer.from(`Pf\n${width} ${height}\n-1.0\n`), Buffer.from(alpha, 'base64')]));
}

// An engine's render.mjs from its job file (argv[2]): `page` is run with
// the job's view, particles and `extra` fields at /job.json, the engine's
// npm package served at /ENGINE/, the scene's folder at /scene/ and this
// folder at /sbv/; the alpha goes to job.out as PFM and what the page
// reported to stdout as JSON.
export async function runJob(engine, page, extra = job => ({})) {
  const job = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
  const view = JSON.parse(fs.readFileSync(job.view, 'utf8'));
  const particles = JSON.parse(fs.readFileSync(job.particles, 'utf8'));
  // puppeteer-core and the engine from the job's node_modules (pinned by tests/run.sh).
  const puppeteer = createRequire(path.join(path.resolve(job.node_modules), 'index.js'))('puppeteer-core');
  const pageJob = {size: view.size, scene: path.basename(job.scene), view, particles, slip: job.slip || '', ...extra(job)};
  const result = await renderPage({chromium: job.chromium, page, pageJob, puppeteer,
                                   roots: {[`/${engine}/`]: path.resolve(job.node_modules, engine), '/scene/': path.dirname(path.resolve(job.scene)),
                                           '/sbv/': path.dirname(fileURLToPath(import.meta.url))}});
  writePfm(job.out, view.size, result.alpha);
  delete result.alpha;
  console.log(JSON.stringify(result));
}
