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
import {runJob} from '../chromium_page.mjs';

// The page (run by ../chromium_page.mjs, which serves three, the scene's
// folder and the job on the loopback).
const PAGE = `<!doctype html><html><body>
<script type="importmap">{"imports": {"three": "/three/build/three.module.js", "three/addons/": "/three/examples/jsm/"}}</script>
<script type="module">
import * as THREE from 'three';
import {GLTFLoader} from 'three/addons/loaders/GLTFLoader.js';
import {alphaBase64, planarProfile} from '/sbv/page_util.js';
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
    const t = new THREE.DataTexture(planarProfile(tr, N), N, N, THREE.RGBAFormat, THREE.FloatType);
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
  window.sbvResult = {alpha: alphaBase64(rgba), renderer: gl.getParameter(gl.VERSION) + ' / ' +
    (gl.getExtension('WEBGL_debug_renderer_info') ? gl.getParameter(gl.getExtension('WEBGL_debug_renderer_info').UNMASKED_RENDERER_WEBGL) : ''),
    three: THREE.REVISION, sprites: job.particles.length, textures: textures.size, float_linear: !!gl.getExtension('OES_texture_float_linear')};
} catch (e) {
  window.sbvResult = {error: String(e && e.stack || e)};
}
</script></body></html>`;

await runJob('three', PAGE, job => ({time: job.time || 0}));
