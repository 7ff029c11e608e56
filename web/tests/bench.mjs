// The page's speed in headless Chromium next to the same steps natively, in one run:
//   node web/tests/bench.mjs        (after scripts/web.sh --build-only; cargo on the PATH)
// prints Markdown tables: wasm size (raw and gzipped), model bytes, load to ready, encoder,
// geometry preview and learned full-resolution view (network + composite) on the real bedroom
// against native; the same steps and a 2048×1024 panorama with the page's threads, on one thread
// and without cross-origin isolation; straightening a tilted panorama; then the walk view's frame
// time with both meshes and the video's frames per second. ROUNDS (default 2) alternates the configurations.

import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { ROOT, SITE, serve, launch, waitReady, waitView } from './harness.mjs';

const RUNS = Number(process.env.RUNS ?? 5);
const ROUNDS = Number(process.env.ROUNDS ?? 2);
const T = [0, 0.5, 0];
const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

const sizes = (pkg) => {
  const file = path.join(SITE, pkg, 'pnvs_wasm_bg.wasm');
  return [fs.statSync(file).size, zlib.gzipSync(fs.readFileSync(file), { level: 9 }).length];
};
const [raw, gzipped] = sizes('pkg');
const [rawThreads, gzippedThreads] = sizes('pkg-threads');

const native = JSON.parse(execFileSync('cargo', ['run', '--quiet', '--release', '--locked', '-p', 'pnvs-pipeline',
  '--example', 'steps', '--', 'tests/fixtures/bedroom.png', 'tests/fixtures/bedroom.layout.json', T.join(','), String(RUNS)],
{ cwd: ROOT, encoding: 'utf8' }));

// A 2048×1024 panorama: the bedroom upscaled in the page (its own layout then estimated).
async function widePanorama(page) {
  const base64 = await page.evaluate(async () => {
    const blob = await (await fetch('examples/bedroom.png')).blob();
    const bitmap = await createImageBitmap(blob, { resizeWidth: 2048, resizeHeight: 1024, resizeQuality: 'high' });
    const canvas = new OffscreenCanvas(2048, 1024);
    canvas.getContext('2d').drawImage(bitmap, 0, 0);
    const bytes = new Uint8Array(await (await canvas.convertToBlob({ type: 'image/png' })).arrayBuffer());
    let text = '';
    for (let k = 0; k < bytes.length; k += 0x8000) text += String.fromCharCode(...bytes.subarray(k, k + 0x8000));
    return btoa(text);
  });
  return Buffer.from(base64, 'base64');
}

// The worker's steps timed with the page idle, by direct requests: opening again (fit, encoder,
// room, caches; the decoding is the browser's), previews and learned views. Idle, because on
// this machine WebGL draws on the CPU (swiftshader), and the walk view's frames would take the
// cores the worker's threads run on; with a GPU they do not.
async function steps(page) {
  return page.evaluate(async (runs) => {
    const s = window.pnvs;
    await new Promise((r) => setTimeout(r, 1000));
    const out = { opens: [], previews: [], views: [] };
    const cameraHeight = Number(document.getElementById('camera-height').value);
    for (let k = 0; k < runs; k++) {
      out.opens.push((await s.ui.call('reopen', { layout: s.layoutBytes, cameraHeight, generation: s.generation })).ms);
    }
    for (let k = 0; k < 4 * runs; k++) out.previews.push((await s.ui.call('preview', { t: [0.02 * (k % 10), 0.5, 0] })).ms);
    for (let k = 0; k < runs; k++) out.views.push((await s.ui.call('view', { t: [0.05 * (k + 1), 0.5, 0] })).ms);
    return out;
  }, RUNS);
}

// The walk view's frame time with the coarse and the fine mesh, and the video's frames per second.
async function walkAndVideo(page) {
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
  return { frames, video };
}

// The three configurations as pages of one browser, each with its own worker; their steps are
// timed in turn, round after round, so the machine's drift falls on all of them alike.
const configs = [
  { name: 'threads', isolated: true, threads: 0 },
  { name: 'one thread', isolated: true, threads: 1 },
  { name: 'not isolated', isolated: false, threads: 0 },
];
const servers = { true: await serve({}, { isolated: true }), false: await serve({}, { isolated: false }) };
const { browser } = await launch('about:blank');
for (const c of configs) {
  const started = Date.now();
  c.page = await (await browser.newContext({ viewport: { width: 1400, height: 1800 }, acceptDownloads: true })).newPage();
  await c.page.goto(`${servers[c.isolated].url}?threads=${c.threads}`);
  await waitReady(c.page);
  c.ready = Date.now() - started;
  c.info = await c.page.evaluate(() => window.pnvs.ready);
}
const wide = await widePanorama(configs[0].page);
const results = Object.fromEntries(configs.map((c) => [c.name, { opens: [], previews: [], views: [], wideOpens: [], wideViews: [] }]));
const panoramaSize = {};
for (const [key, openIt] of [
  ['', (page) => page.click('[data-example="bedroom"]')],
  ['wide', (page) => page.setInputFiles('#files', { name: 'wide.png', mimeType: 'image/png', buffer: wide })],
]) {
  for (const c of configs) await waitView(c.page, () => openIt(c.page));
  panoramaSize[key] = await configs[0].page.evaluate(() => [window.pnvs.info.width, window.pnvs.info.height]);
  for (let round = 0; round < ROUNDS; round++) {
    for (const c of configs) {
      const r = await steps(c.page);
      const into = results[c.name];
      if (key === 'wide') {
        into.wideOpens.push(...r.opens);
        into.wideViews.push(...r.views.slice(1));
      } else {
        into.opens.push(...r.opens);
        into.previews.push(...r.previews.slice(1));
        into.views.push(...r.views.slice(1));
      }
    }
  }
}
// Straightening the real tilted capture (1024×512, pitched 30°): find the tilt, turn the
// panorama; timed in the worker, then natively by `pnvs upright` on the same file.
await waitView(configs[0].page, () => configs[0].page.click('[data-example="bedroom-tilted"]'));
const uprightMs = await configs[0].page.evaluate(async (runs) => {
  const s = window.pnvs;
  // Idle first, as for the steps above: the walk view's first frames of the new panorama are
  // drawn on the CPU here and would share the cores with the worker.
  await new Promise((r) => setTimeout(r, 1000));
  const cameraHeight = Number(document.getElementById('camera-height').value);
  const out = [];
  for (let k = 0; k < runs; k++) {
    out.push((await s.ui.call('reopen', { layout: null, cameraHeight, generation: s.generation, upright: { off: false } })).upright.ms);
  }
  return out;
}, RUNS);
const nativeUpright = Array.from({ length: RUNS }, () => {
  const text = execFileSync('cargo', ['run', '--quiet', '--release', '--locked', '-p', 'pnvs-cli', '--', 'upright',
    '--image', 'tests/fixtures/bedroom_tilted.png', '-o', path.join(ROOT, 'out/bench_upright.png')], { cwd: ROOT, encoding: 'utf8' });
  return Number(/in (\d+) ms/.exec(text)[1]);
});
// The walk and the video on the threaded page, over the bedroom again.
await waitView(configs[0].page, () => configs[0].page.click('[data-example="bedroom"]'));
const { frames, video } = await walkAndVideo(configs[0].page);
await browser.close();
Object.values(servers).forEach((server) => server.close());
const { info, ready } = configs[0];
const [opened, wideOpened] = [panoramaSize[''], panoramaSize.wide];
const keys = { encoder: 'opens', preview: 'previews', view: 'views', wideEncoder: 'wideOpens', wideView: 'wideViews' };
const of = (name, key) => median(results[name][keys[key]]);
const browserMs = {
  encoder: of('threads', 'encoder'),
  preview: of('threads', 'preview'),
  view: of('threads', 'view'),
};
const row = (name, wasm, nat) => `| ${name} | ${wasm.toFixed(0)} ms | ${nat.toFixed(0)} ms | ${(wasm / nat).toFixed(2)}× |`;
const version = execFileSync('/usr/bin/chromium', ['--version'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }).trim();
console.log(`Real bedroom (${opened[0]}×${opened[1]} output), camera moved by (${T.join(', ')}) m; ${version}, headless, ${info.threads} worker threads, each step timed in the worker with the page idle; medians over ${ROUNDS} rounds of ${RUNS} (previews: ${4 * RUNS}), the configurations in turn.\n`);
console.log(`wasm: ${(raw / 1e6).toFixed(1)} MB raw, ${(gzipped / 1e6).toFixed(1)} MB gzipped (threaded build ${(rawThreads / 1e6).toFixed(1)} MB, ${(gzippedThreads / 1e6).toFixed(1)} MB); networks: ${(info.modelBytes / 1e6).toFixed(1)} MB; load to ready (runtime and networks downloaded from 127.0.0.1, networks optimized, thread pool started): ${ready} ms (native network load ${native.load_ms.toFixed(0)} ms).\n`);
console.log('| step | Chromium (wasm, simd128, threads) | native (same machine, one thread) | wasm / native |');
console.log('|---|---|---|---|');
console.log(row('open: fit, encoder, room, caches', browserMs.encoder, native.open_ms));
console.log(row('geometry preview 512×256 (splat + push–pull)', browserMs.preview, native.preview_ms));
console.log(row(`learned view ${opened[0]}×${opened[1]} (networks + composite)`, browserMs.view, native.view_ms));
console.log(`\nThreads in the page (${configs.map((c) => c.name).join(' / ')}; ratio one thread ÷ threads):\n`);
console.log(`| step | ${configs.map((c) => c.name).join(' | ')} | speed-up |`);
console.log(`|---|${configs.map(() => '---|').join('')}---|`);
for (const [label, key] of [
  [`open ${opened[0]}×${opened[1]}`, 'encoder'], ['preview 512×256', 'preview'],
  [`learned view ${opened[0]}×${opened[1]}`, 'view'],
  [`open ${wideOpened[0]}×${wideOpened[1]}`, 'wideEncoder'], [`learned view ${wideOpened[0]}×${wideOpened[1]}`, 'wideView'],
]) {
  const ms = configs.map((c) => of(c.name, key));
  console.log(`| ${label} | ${ms.map((m) => `${m.toFixed(0)} ms`).join(' | ')} | ${(ms[1] / ms[0]).toFixed(2)}× |`);
}
console.log(`\nStraightening the tilted bedroom (1024×512, pitched 30°; estimate and rotation): ${median(uprightMs).toFixed(0)} ms in Chromium, ${median(nativeUpright).toFixed(0)} ms natively (${(median(uprightMs) / median(nativeUpright)).toFixed(2)}×).`);
console.log(`\nWalk view (${video.canvas} canvas, swiftshader): ${frames[256].toFixed(1)} ms a frame with the 256×512 mesh, ${frames[512].toFixed(1)} ms with the 512×1024 one; video (forward 1 m and back, 1280×720, MP4): ${video.frames} frames in ${video.seconds.toFixed(1)} s, ${(video.frames / video.seconds).toFixed(1)} frames/s.`);
