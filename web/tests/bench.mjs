// The page's speed in headless Chromium next to the same steps natively, in one run:
//   node web/tests/bench.mjs        (after scripts/web.sh --build-only; cargo on the PATH)
// prints a Markdown table: wasm size (raw and gzipped), model bytes, load to ready, encoder,
// geometry preview and learned full-resolution view (network + composite) on the real bedroom,
// then the walk view's frame time with both meshes and the video's frames per second.

import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { ROOT, SITE, serve, launch, waitReady, waitView } from './harness.mjs';

const RUNS = Number(process.env.RUNS ?? 5);
const T = [0, 0.5, 0];
const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

const wasmFile = path.join(SITE, 'pkg/pnvs_wasm_bg.wasm');
const raw = fs.statSync(wasmFile).size;
const gzipped = zlib.gzipSync(fs.readFileSync(wasmFile), { level: 9 }).length;

const native = JSON.parse(execFileSync('cargo', ['run', '--quiet', '--release', '--locked', '-p', 'pnvs-pipeline',
  '--example', 'steps', '--', 'tests/fixtures/bedroom.png', 'tests/fixtures/bedroom.layout.json', T.join(','), String(RUNS)],
{ cwd: ROOT, encoding: 'utf8' }));

const server = await serve();
const started = Date.now();
const { browser, page } = await launch(server.url);
await waitReady(page);
const ready = Date.now() - started;
const info = await page.evaluate(() => window.pnvs.ready);
await waitView(page, () => page.click('[data-example="bedroom"]'));
// Previews along a drag, each waited for.
for (let k = 0; k < 4 * RUNS; k++) {
  const n = await page.evaluate(() => window.pnvs.timings.preview.length);
  await page.evaluate((x) => window.pnvs.ui.plan.move([x, 0.5, 0], false), 0.02 * (k % 10));
  await page.waitForFunction((m) => window.pnvs.timings.preview.length > m && !window.pnvs.previewBusy, n);
}
for (let k = 0; k < RUNS; k++) {
  await waitView(page, () => page.evaluate((x) => window.pnvs.ui.plan.move([x, 0.5, 0], true), 0.05 * (k + 1)));
}
const timings = await page.evaluate(() => window.pnvs.timings);
// The walk view's frame time with the coarse and the fine mesh, and the video's frames per second.
await page.waitForFunction(() => /a frame/.test(document.getElementById('walk-status').textContent));
const frames = {};
for (const rows of [256, 512]) {
  await page.evaluate((r) => window.pnvs.ui.refreshMesh(r), rows);
  frames[rows] = await page.evaluate(() => window.pnvs.ui.walk.frameTime(5));
}
await page.evaluate(() => window.pnvs.ui.refreshMesh(256));
const video = await page.evaluate(async () => {
  const { plan, walk, fly } = window.pnvs.ui;
  plan.move([0, 0, 0], false);
  for (let k = 0; k < 16; k++) {
    walk.yaw = (k * Math.PI) / 8 - Math.PI;
    try { fly.pathFrames('forward'); break; } catch { /* blocked: the next direction */ }
  }
  document.getElementById('fly-path').value = 'forward';
  document.getElementById('fly-size').value = '1280x720';
  const started = performance.now();
  await fly.recordPath();
  const canvas = document.getElementById('walk');
  return { frames: window.pnvs.video.frames, seconds: (performance.now() - started) / 1000, canvas: `${canvas.width}×${canvas.height}` };
});
const opened = await page.evaluate(() => [window.pnvs.info.width, window.pnvs.info.height]);
await browser.close();
server.close();

const browserMs = {
  encoder: median(timings.encoder),
  preview: median(timings.preview.slice(1)),
  view: median(timings.view.slice(1)),
};
const row = (name, wasm, nat) => `| ${name} | ${wasm.toFixed(0)} ms | ${nat.toFixed(0)} ms | ${(wasm / nat).toFixed(2)}× |`;
const version = execFileSync('/usr/bin/chromium', ['--version'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }).trim();
console.log(`Real bedroom (${opened[0]}×${opened[1]} output), camera moved by (${T.join(', ')}) m; ${version}, headless, one worker thread; medians of ${RUNS} (previews: ${4 * RUNS}).\n`);
console.log(`wasm: ${(raw / 1e6).toFixed(1)} MB raw, ${(gzipped / 1e6).toFixed(1)} MB gzipped; networks: ${(info.modelBytes / 1e6).toFixed(1)} MB; load to ready (runtime and networks downloaded from 127.0.0.1, networks optimized): ${ready} ms (native network load ${native.load_ms.toFixed(0)} ms).\n`);
console.log('| step | Chromium (wasm, simd128) | native (same machine) | wasm / native |');
console.log('|---|---|---|---|');
console.log(row('open: fit, encoder, room, caches', browserMs.encoder, native.open_ms));
console.log(row('geometry preview 512×256 (splat + push–pull)', browserMs.preview, native.preview_ms));
console.log(row(`learned view ${opened[0]}×${opened[1]} (networks + composite)`, browserMs.view, native.view_ms));
console.log(`\nWalk view (${video.canvas} canvas, swiftshader): ${frames[256].toFixed(1)} ms a frame with the 256×512 mesh, ${frames[512].toFixed(1)} ms with the 512×1024 one; video (forward 1 m and back, 1280×720, MP4): ${video.frames} frames in ${video.seconds.toFixed(1)} s, ${(video.frames / video.seconds).toFixed(1)} frames/s.`);
