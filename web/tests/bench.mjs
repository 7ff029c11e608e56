// The page's speed in headless Chromium next to the same steps natively, in one run:
//   node web/tests/bench.mjs        (after scripts/web.sh --build-only; cargo on the PATH)
// prints a Markdown table: wasm size (raw and gzipped), model bytes, load to ready, encoder,
// geometry preview and learned full-resolution view (network + composite) on the real bedroom.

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
