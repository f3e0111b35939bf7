// Shared by the browser renderers' pages (served at /sbv/page_util.js).

// sbv's planar opacity over a billboard, N x N RGBA float texels (white,
// alpha = 1 - exp(-tau (1 - d/r) 2 sqrt(r^2 - d^2)) at each texel centre,
// d the distance from the centre in the quad's plane), for a particle of
// optical depth tau per unit length and radius r (tauR = tau r).
export function planarProfile(tauR, N) {
  const data = new Float32Array(N * N * 4);
  for (let j = 0; j < N; ++j)
    for (let i = 0; i < N; ++i) {
      const u = 2 * (i + 0.5) / N - 1, v = 2 * (j + 0.5) / N - 1, d = Math.min(1, Math.hypot(u, v));
      const a = d < 1 ? 1 - Math.exp(-tauR * (1 - d) * 2 * Math.sqrt(1 - d * d)) : 0;
      data.set([1, 1, 1, a], 4 * (j * N + i));
    }
  return data;
}

// One channel of an RGBA float read-back (default alpha), as float32 in base64.
export function alphaBase64(rgba, channel = 3) {
  const alpha = new Float32Array(rgba.length / 4);
  for (let k = 0; k < alpha.length; ++k) alpha[k] = rgba[4 * k + channel];
  const bytes = new Uint8Array(alpha.buffer);
  let bin = '';
  for (let k = 0; k < bytes.length; k += 0x8000) bin += String.fromCharCode(...bytes.subarray(k, k + 0x8000));
  return btoa(bin);
}
