// Renders a glTF scene's particles with PlayCanvas's own soft particles
// (a ParticleSystemComponent with depthSoftening) in headless Chromium,
// and writes the alpha it read back from a float render target as PFM.
//
// Usage: node render.mjs JOB.json
// JOB: {"chromium": path, "node_modules": with playcanvas and puppeteer-core,
//       "scene": .gltf, "view": `sbv camera --json` output, "particles":
//       `sbv camera --particles` output, "fade": scene units, "out": .pfm,
//       "slip": "" | "no-softening"}
// The meshes are PlayCanvas's glTF container's, drawn to depth only. The
// camera is sbv's view: its camera_to_world as the entity's transform, its
// vertical field of view, aspect ratio and near plane (PlayCanvas builds
// the projection, with a far plane of its own, for its depth
// linearisation). Each particle is an emitter of one particle at its
// centre (prewarmed, looping, living 1e6 s), never moving, of scale r (a billboard quad of side 2r), its
// colour map sbv's planar opacity (../page_util.js); depthSoftening is
// set so that PlayCanvas's fade distance, 100 depthSoftening^2, is
// `fade`. PlayCanvas then multiplies alpha by saturate(|scene view depth -
// particle view depth| / fade) and discards fragments with alpha below
// 0.01 (its BLEND_NORMAL). Its particles do not write alpha (the emitter's
// material has alphaWrite false), so the particles are white over black,
// without gamma or tone mapping: blended src-alpha over, red is then
// 1 - prod(1 - alpha_i), the particles' alpha. Slip "no-softening" (a
// negative control) renders with depthSoftening 0.
import {runJob} from '../chromium_page.mjs';

const PAGE = `<!doctype html><html><body>
<script type="module">
import * as pc from '/playcanvas/build/playcanvas.mjs';
import {alphaBase64, planarProfile} from '/sbv/page_util.js';
try {
  const job = await (await fetch('/job.json')).json();
  const [W, H] = job.size;
  const canvas = document.createElement('canvas');
  canvas.width = W;
  canvas.height = H;
  document.body.appendChild(canvas);
  const app = new pc.Application(canvas, {graphicsDeviceOptions: {antialias: false, alpha: true, preferWebGl2: true}});
  app.setCanvasFillMode(pc.FILLMODE_NONE);
  app.setCanvasResolution(pc.RESOLUTION_FIXED, W, H);
  const device = app.graphicsDevice;
  // The scene's meshes, depth only; the particles' own POINTS hidden.
  const asset = await new Promise((res, rej) => app.assets.loadFromUrl('/scene/' + job.scene, 'container', (e, a) => e ? rej(e) : res(a)));
  const world = asset.resource.instantiateRenderEntity();
  app.root.addChild(world);
  const depthOnly = new pc.StandardMaterial();
  depthOnly.blendState = new pc.BlendState(false, pc.BLENDEQUATION_ADD, pc.BLENDMODE_ONE, pc.BLENDMODE_ZERO, pc.BLENDEQUATION_ADD,
                                           pc.BLENDMODE_ONE, pc.BLENDMODE_ZERO, false, false, false, false);
  depthOnly.cull = pc.CULLFACE_NONE;
  depthOnly.update();
  for (const r of world.findComponents('render'))
    for (const mi of r.meshInstances) {
      if (mi.mesh.primitive[0].type === pc.PRIMITIVE_POINTS) mi.visible = false;
      else mi.material = depthOnly;
    }
  // sbv's view.
  const M = job.view.camera_to_world;
  const m = new pc.Mat4().set([0, 1, 2, 3].flatMap(c => [0, 1, 2, 3].map(r => M[r][c])));
  const camera = new pc.Entity('camera');
  camera.addComponent('camera', {fov: job.view.yfov * 180 / Math.PI, horizontalFov: false, aspectRatioMode: pc.ASPECT_MANUAL,
                                 aspectRatio: W / H, nearClip: job.view.near, farClip: 1000, clearColor: new pc.Color(0, 0, 0, 0),
                                 gammaCorrection: pc.GAMMA_NONE, toneMapping: pc.TONEMAP_LINEAR});
  camera.setPosition(m.getTranslation());
  camera.setRotation(new pc.Quat().setFromMat4(m));
  app.root.addChild(camera);
  const target = new pc.Texture(device, {width: W, height: H, format: pc.PIXELFORMAT_RGBA32F, mipmaps: false,
                                         minFilter: pc.FILTER_NEAREST, magFilter: pc.FILTER_NEAREST});
  camera.camera.renderTarget = new pc.RenderTarget({colorBuffer: target, depth: true});
  camera.camera.requestSceneDepthMap(true);
  // One emitter of one still particle per sbv particle.
  const N = 256, maps = new Map();
  const map = tr => {
    const key = tr.toPrecision(9);
    if (!maps.has(key)) {
      const t = new pc.Texture(device, {width: N, height: N, format: pc.PIXELFORMAT_RGBA32F, mipmaps: false,
                                        minFilter: pc.FILTER_LINEAR, magFilter: pc.FILTER_LINEAR, addressU: pc.ADDRESS_CLAMP_TO_EDGE,
                                        addressV: pc.ADDRESS_CLAMP_TO_EDGE, levels: [planarProfile(tr, N)]});
      maps.set(key, t);
    }
    return maps.get(key);
  };
  const toWorld = new pc.Mat4().set([0, 1, 2, 3].flatMap(c => [0, 1, 2, 3].map(r => M[r][c])));
  const softening = job.slip === 'no-softening' ? 0 : Math.sqrt(job.fade / 100);
  const still = new pc.CurveSet([[0, 0], [0, 0], [0, 0]]);
  for (const p of job.particles) {
    const e = new pc.Entity();
    e.setPosition(toWorld.transformPoint(new pc.Vec3(...p.p)));
    e.addComponent('particlesystem', {
      numParticles: 1, lifetime: 1e6, rate: 0.01, rate2: 0.01, loop: true, preWarm: true, autoPlay: true,
      emitterShape: pc.EMITTERSHAPE_BOX, emitterExtents: new pc.Vec3(0, 0, 0), initialVelocity: 0,
      velocityGraph: still, velocityGraph2: still, localVelocityGraph: still, localVelocityGraph2: still,
      radialSpeedGraph: new pc.Curve([0, 0]), rotationSpeedGraph: new pc.Curve([0, 0]), startAngle: 0, startAngle2: 0,
      scaleGraph: new pc.Curve([0, p.radius]), alphaGraph: new pc.Curve([0, 1]), colorGraph: new pc.CurveSet([[0, 1], [0, 1], [0, 1]]),
      colorMap: map(p.tau * p.radius), blendType: pc.BLEND_NORMAL, depthWrite: false, lighting: false, sort: pc.PARTICLESORT_NONE,
      depthSoftening: softening, orientation: pc.PARTICLEORIENTATION_SCREEN, noFog: true});
    app.root.addChild(e);
  }
  app.start();
  // A few frames (the emitters' first particle is born on the first), then the read-back.
  for (let k = 0; k < 4; ++k) await new Promise(r => requestAnimationFrame(r));
  app.autoRender = false;
  app.render();
  const rgba = await target.read(0, 0, W, H, {renderTarget: camera.camera.renderTarget, immediate: true});
  window.sbvResult = {alpha: alphaBase64(rgba, 0), engine: 'PlayCanvas ' + pc.version, emitters: job.particles.length,
                      webgl2: !!device.isWebGL2, softening};
} catch (e) {
  window.sbvResult = {error: String(e && e.stack || e)};
}
</script></body></html>`;

await runJob('playcanvas', PAGE, job => ({fade: job.fade}));
