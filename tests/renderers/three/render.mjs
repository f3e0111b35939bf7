// Renders a glTF scene's particles with three.js, as three's own planar,
// depth-tested billboards (THREE.Sprite), in headless Chromium (WebGL 2 on
// SwiftShader), and writes the alpha it read back from a float render
// target as a PFM file (bottom row first, as OpenGL reads back).
//
// Usage: node render.mjs JOB.json
// JOB: {"chromium": path, "node_modules": with three and puppeteer-core, "scene": .gltf,
//       "view": `sbv camera --json` output, "particles": `sbv camera
//       --particles` output, "time": seconds, "out": .pfm,
//       "slip": "" | "half-pixel" | "radius"}
// The camera is sbv's (its camera_to_world and OpenGL projection, set on
// a THREE.Camera as they are); the meshes are three's GLTFLoader's, drawn
// to depth only; each particle is a Sprite of side 2r at its centre whose
// texture holds sbv's `planar` opacity, 1 - exp(-tau (1 - d/r) 2 sqrt(r^2 - d^2)),
// by d, the distance from the centre in the quad's plane. The alpha
// channel accumulates 1 - prod(1 - alpha_i) (blendSrcAlpha ONE,
// blendDstAlpha ONE_MINUS_SRC_ALPHA), whatever the order. A slip (the
// tests' negative controls) moves the image by half a pixel or draws
// each sprite with side r.
import fs from 'node:fs';
import http from 'node:http';
import {createRequire} from 'node:module';
import path from 'node:path';

const job = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
// three and puppeteer-core from the job's node_modules (pinned by tests/run.sh).
const puppeteer = createRequire(path.join(path.resolve(job.node_modules), 'index.js'))('puppeteer-core');
const view = JSON.parse(fs.readFileSync(job.view, 'utf8'));
const particles = JSON.parse(fs.readFileSync(job.particles, 'utf8'));

// The page: module scripts need http (Chromium refuses them from file://),
// so a server on the loopback serves three, the scene's folder and the job.
const PAGE = `<!doctype html><html><body>
<script type="importmap">{"imports": {"three": "/three/build/three.module.js", "three/addons/": "/three/examples/jsm/"}}</script>
<script type="module">
import * as THREE from 'three';
import {GLTFLoader} from 'three/addons/loaders/GLTFLoader.js';
try {
  const job = await (await fetch('/job.json')).json();
  const [W, H] = job.size;
  const renderer = new THREE.WebGLRenderer({antialias: false, alpha: true});
  renderer.setPixelRatio(1);
  renderer.setSize(W, H, false);
  const gl = renderer.getContext();
  const target = new THREE.WebGLRenderTarget(W, H, {type: THREE.FloatType, format: THREE.RGBAFormat, depthBuffer: true, samples: 0});
  const gltf = await new GLTFLoader().loadAsync('/scene/' + job.scene);
  const scene = new THREE.Scene();
  scene.add(gltf.scene);
  if (gltf.animations.length) {
    const mixer = new THREE.AnimationMixer(gltf.scene);
    for (const clip of gltf.animations) mixer.clipAction(clip).play();
    mixer.setTime(job.time);
  }
  // Opaque meshes: depth only, both sides (sbv's distance map has no culling).
  // The particles' own points (SBV_particles stores them as a POINTS
  // primitive, which GLTFLoader draws as THREE.Points) are left out: the
  // sprites below are the particles.
  gltf.scene.traverse(o => {
    if (o.isPoints || o.isLine) o.visible = false;
    else if (o.isMesh) o.material = new THREE.MeshBasicMaterial({colorWrite: false, side: THREE.DoubleSide});
  });
  // sbv's camera, as it is.
  const camera = new THREE.Camera();
  camera.matrixAutoUpdate = false;
  camera.matrix.set(...job.view.camera_to_world.flat());
  camera.matrixWorldNeedsUpdate = true;
  camera.updateMatrixWorld(true);
  camera.projectionMatrix.set(...job.view.projection.gl.flat());
  if (job.slip === 'half-pixel') camera.projectionMatrix.elements[8] += 1 / W;  // column 2, row 0: x moves by half a pixel
  camera.projectionMatrixInverse.copy(camera.projectionMatrix).invert();
  // One opacity texture per distinct tau r (the profile depends on nothing else).
  const N = 512, textures = new Map();
  const profile = tr => {
    const key = tr.toPrecision(9);
    if (textures.has(key)) return textures.get(key);
    const data = new Float32Array(N * N * 4);
    for (let j = 0; j < N; ++j)
      for (let i = 0; i < N; ++i) {
        const u = 2 * (i + 0.5) / N - 1, v = 2 * (j + 0.5) / N - 1, d = Math.min(1, Math.hypot(u, v));
        const a = d < 1 ? 1 - Math.exp(-tr * (1 - d) * 2 * Math.sqrt(1 - d * d)) : 0;
        data.set([1, 1, 1, a], 4 * (j * N + i));
      }
    const t = new THREE.DataTexture(data, N, N, THREE.RGBAFormat, THREE.FloatType);
    t.minFilter = t.magFilter = THREE.LinearFilter;
    t.generateMipmaps = false;
    t.needsUpdate = true;
    textures.set(key, t);
    return t;
  };
  const toWorld = new THREE.Matrix4().set(...job.view.camera_to_world.flat());
  for (const p of job.particles) {
    const material = new THREE.SpriteMaterial({map: profile(p.tau * p.radius), transparent: true, depthTest: true, depthWrite: false,
      blending: THREE.CustomBlending, blendEquation: THREE.AddEquation, blendSrc: THREE.SrcAlphaFactor, blendDst: THREE.OneMinusSrcAlphaFactor,
      blendSrcAlpha: THREE.OneFactor, blendDstAlpha: THREE.OneMinusSrcAlphaFactor, fog: false, toneMapped: false});
    const s = new THREE.Sprite(material);
    s.position.set(...p.p).applyMatrix4(toWorld);
    const side = (job.slip === 'radius' ? 1 : 2) * p.radius;
    s.scale.set(side, side, 1);
    scene.add(s);
  }
  renderer.setRenderTarget(target);
  renderer.setClearColor(0x000000, 0);
  renderer.clear();
  renderer.render(scene, camera);
  const rgba = new Float32Array(W * H * 4);
  renderer.readRenderTargetPixels(target, 0, 0, W, H, rgba);
  const alpha = new Float32Array(W * H);
  for (let k = 0; k < W * H; ++k) alpha[k] = rgba[4 * k + 3];
  const bytes = new Uint8Array(alpha.buffer);
  let bin = '';
  for (let k = 0; k < bytes.length; k += 0x8000) bin += String.fromCharCode(...bytes.subarray(k, k + 0x8000));
  window.sbvResult = {alpha: btoa(bin), renderer: gl.getParameter(gl.VERSION) + ' / ' +
    (gl.getExtension('WEBGL_debug_renderer_info') ? gl.getParameter(gl.getExtension('WEBGL_debug_renderer_info').UNMASKED_RENDERER_WEBGL) : ''),
    three: THREE.REVISION, sprites: job.particles.length, textures: textures.size, float_linear: !!gl.getExtension('OES_texture_float_linear')};
} catch (e) {
  window.sbvResult = {error: String(e && e.stack || e)};
}
</script></body></html>`;

const sceneDir = path.dirname(path.resolve(job.scene));
const threeDir = path.resolve(job.node_modules, 'three');
const types = {'.js': 'text/javascript', '.json': 'application/json', '.gltf': 'model/gltf+json', '.bin': 'application/octet-stream',
               '.png': 'image/png', '.jpg': 'image/jpeg', '.html': 'text/html'};
const pageJob = {size: view.size, scene: path.basename(job.scene), view, particles, time: job.time || 0, slip: job.slip || ''};
const server = http.createServer((req, res) => {
  const url = decodeURIComponent(new URL(req.url, 'http://localhost').pathname);
  const send = (body, type) => { res.writeHead(200, {'content-type': type}); res.end(body); };
  if (url === '/') return send(PAGE, 'text/html');
  if (url === '/job.json') return send(JSON.stringify(pageJob), 'application/json');
  for (const [prefix, root] of [['/three/', threeDir], ['/scene/', sceneDir]]) {
    if (!url.startsWith(prefix)) continue;
    const file = path.resolve(root, url.slice(prefix.length));
    if (!file.startsWith(root + path.sep) || !fs.existsSync(file)) break;
    return send(fs.readFileSync(file), types[path.extname(file)] || 'application/octet-stream');
  }
  res.writeHead(404);
  res.end();
});
await new Promise(r => server.listen(0, '127.0.0.1', r));
const browser = await puppeteer.launch({executablePath: job.chromium, headless: true,
  args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--ignore-gpu-blocklist']});
let result;
try {
  const page = await browser.newPage();
  const log = [];
  page.on('console', m => log.push(m.text()));
  page.on('pageerror', e => log.push(String(e)));
  await page.goto(`http://127.0.0.1:${server.address().port}/`);
  await page.waitForFunction('window.sbvResult', {timeout: 300000});
  result = await page.evaluate(() => window.sbvResult);
  if (result.error) throw new Error(result.error + '\n' + log.join('\n'));
} finally {
  await browser.close();
  server.close();
}
const alpha = Buffer.from(result.alpha, 'base64');
// PFM: greyscale, little-endian (scale -1), rows bottom-up as read back.
fs.writeFileSync(job.out, Buffer.concat([Buffer.from(`Pf\n${view.size[0]} ${view.size[1]}\n-1.0\n`), alpha]));
delete result.alpha;
console.log(JSON.stringify(result));
