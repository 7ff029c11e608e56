// The page in headless Chromium (WebGL through swiftshader): models load, the real bedroom's
// learned view equals the native pipeline's, the camera and the layout can be dragged, bad files
// are refused with a message and the page goes on working; no console error and no request
// beyond the page's origin, on every page. Each test opens a page of its own (a fresh browser
// context) and sets up what it needs, so it passes alone as well as after the others.
// Screenshots of each step go to out/web-test/.
//
// Needs the built page (scripts/web.sh --build-only) and the release CLI (PNVS_BIN, default
// $CARGO_TARGET_DIR/release/pnvs).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { ROOT, serve, launch, openPage, waitReady, waitView } from './harness.mjs';

const ARTIFACTS = path.join(ROOT, 'out/web-test');
const TARGET = process.env.CARGO_TARGET_DIR ?? path.join(os.homedir(), '.cache/pnvs/target');
const PNVS = process.env.PNVS_BIN ?? path.join(TARGET, 'release/pnvs');
const BEDROOM = path.join(ROOT, 'tests/fixtures/bedroom.png');
const BEDROOM_LAYOUT = path.join(ROOT, 'tests/fixtures/bedroom.layout.json');
const NATIVE = path.join(ARTIFACTS, 'native_bedroom_0_0.5_0.png');

let server;
let plainServer; // without COOP/COEP: the page is not cross-origin isolated
let browser;
const shot = (page, name) => page.screenshot({ path: path.join(ARTIFACTS, `${name}.png`), fullPage: true });
const errorCount = (page) => page.locator('#errors li').count();

/**
 * A fresh page with the networks loaded and, if given, an example open with its learned view;
 * after `body` it checks that the page logged no console error and asked nothing beyond its own
 * origin, and closes it.
 */
async function withPage({ example, query = '', viewport, site = server } = {}, body) {
  const session = await openPage(browser, `${site.url}${query}`, viewport);
  try {
    await waitReady(session.page);
    if (example) await waitView(session.page, () => session.page.click(`[data-example="${example}"]`));
    await body(session.page);
    assert.deepEqual(session.consoleErrors, []);
    const foreign = session.requests.filter((u) => !u.startsWith(site.url) && !u.startsWith('blob:') && !u.startsWith('data:'));
    assert.deepEqual(foreign, []);
  } finally {
    await session.context.close();
  }
}

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  // The native pipeline's view of the same input and translation as the page's first view.
  execFileSync(PNVS, ['synthesize', '--image', BEDROOM, '--layout', BEDROOM_LAYOUT,
    '--translation', '0,0.5,0', '--full-resolution', '-o', NATIVE], { stdio: 'inherit' });
  server = await serve({ '/__native.png': NATIVE });
  plainServer = await serve({}, { isolated: false });
  ({ browser } = await launch('about:blank'));
});

after(async () => {
  await browser?.close();
  server?.close();
  plainServer?.close();
});

test('the networks load and the progress bar reaches 100 %', () => withPage({}, async (page) => {
  assert.equal(await page.getAttribute('#progress', 'aria-valuenow'), '100');
  await shot(page, '1-ready');
}));

test('the real bedroom: the learned view equals the native pipeline (PSNR ≥ 40 dB)', () => withPage({ example: 'bedroom' }, async (page) => {
  await shot(page, '2-bedroom');
  const result = await page.evaluate(async () => {
    const t = window.pnvs.view.t;
    const canvas = document.getElementById('result');
    const mine = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    const blob = await (await fetch('/__native.png')).blob();
    const bitmap = await createImageBitmap(blob, { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
    const c = new OffscreenCanvas(bitmap.width, bitmap.height);
    const g = c.getContext('2d');
    g.drawImage(bitmap, 0, 0);
    const theirs = g.getImageData(0, 0, bitmap.width, bitmap.height).data;
    let sq = 0;
    let n = 0;
    let sum = 0;
    let spread = 0;
    for (let k = 0; k < mine.length; k += 4) {
      for (let c = 0; c < 3; c++) {
        const d = mine[k + c] - theirs[k + c];
        sq += d * d;
        n++;
        sum += mine[k + c];
        spread += Math.abs(mine[k + c] - mine[c]);
      }
    }
    return {
      t, size: [canvas.width, canvas.height, bitmap.width, bitmap.height],
      psnr: 10 * Math.log10((255 * 255) / Math.max(sq / n, 1e-12)), mean: sum / n, spread: spread / n,
    };
  });
  console.log(`bedroom at (${result.t}) m: ${result.size[0]}×${result.size[1]}, PSNR ${result.psnr.toFixed(2)} dB against the native pipeline`);
  assert.deepEqual(result.t, [0, 0.5, 0]);
  assert.deepEqual(result.size, [1024, 512, 1024, 512]);
  assert.ok(result.mean > 20 && result.spread > 10, `the view is not blank (mean ${result.mean}, spread ${result.spread})`);
  assert.ok(result.psnr >= 40, `PSNR ${result.psnr} dB`);
}));

async function resultHash(page) {
  return page.evaluate(() => {
    const c = document.getElementById('result');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let h = 0;
    for (let k = 0; k < d.length; k += 97) h = (h * 31 + d[k]) >>> 0;
    return h;
  });
}

test('threads where the page is cross-origin isolated, one thread elsewhere, the same view bit for bit', async () => {
  // FNV-1a over the learned view's RGBA bytes and its holes.
  const learned = (page) => page.evaluate(() => {
    let h = 0x811c9dc5;
    for (const bytes of [window.pnvs.view.rgba, window.pnvs.view.holes]) {
      for (let k = 0; k < bytes.length; k++) h = Math.imul(h ^ bytes[k], 0x01000193) >>> 0;
    }
    return { hash: h, t: window.pnvs.view.t, width: window.pnvs.view.width };
  });
  const run = async (site, query) => {
    let result;
    await withPage({ example: 'bedroom', site, query }, async (page) => {
      const ready = await page.evaluate(() => ({ ...window.pnvs.ready, isolated: crossOriginIsolated, cores: navigator.hardwareConcurrency }));
      result = { ready, note: await page.textContent('#threads'), view: await learned(page) };
    });
    return result;
  };
  const threaded = await run(server, '');
  assert.equal(threaded.ready.isolated, true);
  assert.equal(threaded.ready.threads, threaded.ready.cores);
  assert.match(threaded.note, new RegExp(`^Running on ${threaded.ready.cores} threads?\\.$`));
  const one = await run(server, '?threads=1');
  assert.equal(one.ready.threads, 1);
  const plain = await run(plainServer, '');
  assert.equal(plain.ready.isolated, false);
  assert.equal(plain.ready.threads, 1);
  assert.match(plain.note, /one thread: this page is not cross-origin isolated.*Cross-Origin-Opener-Policy: same-origin.*Cross-Origin-Embedder-Policy: require-corp/);
  assert.equal(threaded.view.width, 1024);
  assert.deepEqual(one.view, threaded.view);
  assert.deepEqual(plain.view, threaded.view);
});

test('dragging the camera on the floor plan changes the preview, then the learned view', () => withPage({ example: 'bedroom' }, async (page) => {
  const before = await resultHash(page);
  const previews = await page.evaluate(() => window.pnvs.timings.preview.length);
  const [from, to] = await page.evaluate(() => {
    const plan = document.getElementById('plan');
    const rect = plan.getBoundingClientRect();
    const { to } = window.pnvs.ui.plan.transform();
    const t = window.pnvs.t;
    const a = to(t);
    const b = to([t[0] + 0.4, t[1] + 0.3, t[2]]);
    return [[rect.left + a[0], rect.top + a[1]], [rect.left + b[0], rect.top + b[1]]];
  });
  await waitView(page, async () => {
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    for (let k = 1; k <= 8; k++) {
      await page.mouse.move(from[0] + ((to[0] - from[0]) * k) / 8, from[1] + ((to[1] - from[1]) * k) / 8);
      await page.waitForTimeout(60);
    }
    await page.waitForFunction((n) => window.pnvs.timings.preview.length > n, previews);
    await shot(page, '3-dragging');
    await page.mouse.up();
  });
  const t = await page.evaluate(() => window.pnvs.t);
  assert.ok(Math.abs(t[0] - 0.4) < 0.05 && Math.abs(t[1] - 0.8) < 0.05, `camera at ${t}`);
  assert.notEqual(await resultHash(page), before);
  await shot(page, '4-moved');
}));

test('dragging a layout corner changes the room and the view follows', () => withPage({ example: 'bedroom' }, async (page) => {
  const info = await page.evaluate(() => window.pnvs.info);
  const views = await page.evaluate(() => window.pnvs.timings.view.length);
  const [x, y, scale] = await page.evaluate(() => {
    const c = document.getElementById('source');
    const rect = c.getBoundingClientRect();
    const p = window.pnvs.info.points;
    const s = rect.width / c.width;
    return [rect.left + p[2] * s, rect.top + p[3] * s, s]; // the first corner's floor point
  });
  await page.mouse.move(x, y);
  await page.mouse.down();
  await page.mouse.move(x + 12 * scale, y + 6 * scale, { steps: 4 });
  await page.mouse.up();
  await page.waitForFunction((n) => window.pnvs.timings.view.length > n && document.body.dataset.state === 'ready' && document.body.dataset.view === 'learned', views, { timeout: 120000 });
  const after = await page.evaluate(() => window.pnvs.info);
  assert.ok(Math.abs(after.points[2] - info.points[2] - 12) < 1, `corner u ${info.points[2]} → ${after.points[2]}`);
  assert.equal(after.points[0], after.points[2], 'the ceiling point follows its floor point');
  assert.notDeepEqual(after.plan, info.plan);
  // Only the depth network re-ran, over the new room's layout depth.
  const depthRuns = await page.evaluate(() => window.pnvs.timings.depth.length);
  assert.ok(depthRuns >= 1, 'the depth was re-estimated');
  assert.match(await page.textContent('#source-info'), /depth network re-ran over the new room in \d+ ms/);
  assert.equal(await errorCount(page), 0);
  await shot(page, '5-corner');
}));

function pngHeader(width, height) {
  const ihdr = Buffer.alloc(25);
  ihdr.writeUInt32BE(13, 0);
  ihdr.write('IHDR', 4, 'latin1');
  ihdr.writeUInt32BE(width, 8);
  ihdr.writeUInt32BE(height, 12);
  ihdr.set([8, 6, 0, 0, 0], 16);
  const iend = Buffer.from([0, 0, 0, 0, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82]);
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), ihdr, iend]);
}

/** PSNR (dB) of the page's source picture (the straightened panorama) against a file it serves. */
function sourcePsnr(page, url) {
  return page.evaluate(async (url) => {
    const pixels = async (bitmap) => {
      const c = new OffscreenCanvas(bitmap.width, bitmap.height);
      const g = c.getContext('2d');
      g.drawImage(bitmap, 0, 0);
      return g.getImageData(0, 0, bitmap.width, bitmap.height).data;
    };
    const mine = await pixels(window.pnvs.sourceBitmap);
    const theirs = await pixels(await createImageBitmap(await (await fetch(url)).blob(), { colorSpaceConversion: 'none' }));
    let sq = 0;
    let n = 0;
    for (let k = 0; k < mine.length; k += 4) {
      for (let c = 0; c < 3; c++) {
        const d = mine[k + c] - theirs[k + c];
        sq += d * d;
        n++;
      }
    }
    return 10 * Math.log10((255 * 255) / Math.max(sq / n, 1e-12));
  }, url);
}

test('a tilted panorama is straightened, and can be left as it is or straightened by given angles', () => withPage({ example: 'bedroom-tilted' }, async (page) => {
  await shot(page, 'upright-1-tilted');
  const info = () => page.locator('#upright-info').textContent();
  assert.match(await info(), /^Straightened: pitch -29\.9\d°, roll 0\.\d\d° \(estimated from its straight edges\) \(\d+ ms\)\.$/);
  const upright = await page.evaluate(() => window.pnvs.upright);
  console.log(`tilted bedroom straightened in ${upright.ms.toFixed(0)} ms (pitch ${upright.pitch.toFixed(2)}°, roll ${upright.roll.toFixed(2)}°)`);
  assert.equal(upright.applied, true);
  // The page's straightening is HorizonNet's alignment of the same capture, as the native one is.
  const psnr = await sourcePsnr(page, 'examples/bedroom.png');
  assert.ok(psnr > 35, `${psnr} dB against the aligned bedroom`);
  // The downloaded view goes back into the file's orientation, as pnvs synthesize writes it.
  assert.equal(await page.locator('#turn-back-label').isVisible(), true);
  const downloaded = async (name) => {
    const [saved] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
    const file = path.join(ARTIFACTS, name);
    await saved.saveAs(file);
    return file;
  };
  const turned = await downloaded('tilted_page_turned_0_0.5_0.png');
  await page.uncheck('#turn-back');
  const kept = await downloaded('tilted_page_upright_0_0.5_0.png');
  await page.check('#turn-back');
  const native = (name, extra) => {
    const file = path.join(ARTIFACTS, name);
    execFileSync(PNVS, ['synthesize', '--image', path.join(ROOT, 'tests/fixtures/bedroom_tilted.png'),
      '--translation', '0,0.5,0', '--full-resolution', '-o', file, ...extra]);
    return file;
  };
  const score = (a, b) => JSON.parse(execFileSync(PNVS, ['metrics', '--reference', a, '--image', b]).toString()).psnr;
  const nativeTurned = native('tilted_native_turned_0_0.5_0.png', []);
  const nativeUpright = native('tilted_native_upright_0_0.5_0.png', ['--keep-upright']);
  const [both, up, crossed] = [score(nativeTurned, turned), score(nativeUpright, kept), score(nativeUpright, turned)];
  console.log(`tilted bedroom's view: turned back ${both.toFixed(2)} dB, upright ${up.toFixed(2)} dB against native; turned against upright ${crossed.toFixed(2)} dB`);
  assert.ok(both >= 35 && up >= 35 && crossed < 20, `${both}, ${up}, ${crossed}`);
  // Off: the panorama as it is.
  await waitView(page, () => page.click('#straighten'));
  assert.match(await info(), /^Taken as upright\.$/);
  assert.equal(await page.evaluate(() => window.pnvs.upright.applied), false);
  assert.ok((await sourcePsnr(page, 'examples/bedroom_tilted.png')) > 45);
  // Given angles.
  await page.fill('#pitch', '-30');
  await page.fill('#roll', '0');
  await waitView(page, () => page.click('#apply-tilt'));
  assert.match(await info(), /^Straightened: pitch -30\.00°, roll 0\.00° \(as given\)/);
  assert.equal(await page.locator('#straighten').isChecked(), true);
  // Dragging the horizon: grabbed ahead (the image centre, away from every corner) and moved
  // up by a sixtieth of the height (3°), the camera is pitched up by 3° more than it was taken
  // to be.
  const box = await page.locator('#source').boundingBox();
  const [cx, cy] = [box.x + box.width / 2, box.y + box.height * 0.5];
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx, cy - box.height / 60, { steps: 4 });
  await waitView(page, () => page.mouse.up());
  const dragged = /^Straightened: pitch (-?[\d.]+)°, roll (-?[\d.]+)° \(as given\)/.exec(await info());
  assert.ok(dragged && Math.abs(Number(dragged[1]) + 27) < 0.1 && Math.abs(Number(dragged[2])) < 0.1, await info());
  await shot(page, 'upright-horizon-dragged');
  // A file with the camera's pose in its photo-sphere XMP is straightened by it.
  const gpano = fs.readFileSync(path.join(ROOT, 'tests/fixtures/bedroom_tilted_gpano.jpg'));
  await waitView(page, () => page.setInputFiles('#files', { name: 'tilted.jpg', mimeType: 'image/jpeg', buffer: gpano }));
  assert.match(await info(), /^Straightened: pitch -30\.10°, roll 0\.00° \(the file's GPano pose\)/);
  // The same capture as WebP (what the web serves): decoded by the browser, straightened alike.
  const webp = Buffer.from(await page.evaluate(async () => {
    const bitmap = await createImageBitmap(await (await fetch('examples/bedroom_tilted.png')).blob());
    const c = new OffscreenCanvas(bitmap.width, bitmap.height);
    c.getContext('2d').drawImage(bitmap, 0, 0);
    return Array.from(new Uint8Array(await (await c.convertToBlob({ type: 'image/webp', quality: 0.95 })).arrayBuffer()));
  }));
  assert.equal(webp.subarray(8, 12).toString(), 'WEBP');
  await waitView(page, () => page.setInputFiles('#files', { name: 'tilted.webp', mimeType: 'image/webp', buffer: webp }));
  assert.match(await info(), /^Straightened: pitch -29\.\d\d°/);
  assert.match(await page.locator('#source-info').textContent(), /^tilted\.webp: 1024×512.*layout estimated by the networks \(its three readings of the panorama agree to \d+ %\)/);
  // A level panorama with its layout file is taken as it is.
  await waitView(page, () => page.click('[data-example="bedroom"]'));
  assert.match(await info(), /^Taken as upright, as its layout file describes it\.$/);
  await shot(page, 'upright-2-level');
}));

test('an HDR panorama opens tone-mapped and its view downloads as HDR, as the native one', () => withPage({ example: 'synthetic-hdr' }, async (page) => {
  await shot(page, 'hdr-1-open');
  const info = await page.locator('#source-info').textContent();
  assert.match(info, /HDR \(Radiance HDR, brightest value 4\.\d+\): the networks see it tone-mapped \(exposure ×[\d.]+\)/, info);
  const button = page.locator('#download-hdr');
  assert.equal(await button.isVisible(), true);
  const [saved] = await Promise.all([page.waitForEvent('download'), button.click()]);
  assert.match(saved.suggestedFilename(), /^Synthetic_room_1_HDR_0\.00_0\.50_0\.00\.hdr$/);
  const file = path.join(ARTIFACTS, 'hdr_page_0_0.5_0.hdr');
  await saved.saveAs(file);
  const bytes = fs.readFileSync(file);
  assert.equal(bytes.subarray(0, 10).toString('latin1'), '#?RADIANCE');
  assert.ok(bytes.includes(Buffer.from('-Y 512 +X 1024')));
  // The native pipeline's HDR view of the same file: the same radiance (compared tone-mapped).
  const native = path.join(ARTIFACTS, 'hdr_native_0_0.5_0.hdr');
  execFileSync(PNVS, ['synthesize', '--image', path.join(ROOT, 'tests/fixtures/synthetic_90000_627665.hdr'),
    '--layout', path.join(ROOT, 'tests/fixtures/synthetic_90000_627665.layout.txt'), '--camera-height', '1.3463',
    '--translation', '0,0.5,0', '--full-resolution', '-o', native]);
  const { psnr } = JSON.parse(execFileSync(PNVS, ['metrics', '--reference', native, '--image', file]).toString());
  console.log(`HDR view: page against native ${psnr.toFixed(2)} dB (tone-mapped)`);
  assert.ok(psnr >= 40, `${psnr} dB`);
  // A broken HDR file gets a message; a PNG panorama has no HDR download.
  const before = await errorCount(page);
  const whole = fs.readFileSync(path.join(ROOT, 'tests/fixtures/synthetic_90000_627665.hdr'));
  await page.setInputFiles('#files', { name: 'broken.hdr', mimeType: 'application/octet-stream', buffer: whole.subarray(0, whole.length >> 2) });
  await page.waitForFunction((n) => document.querySelectorAll('#errors li').length > n, before);
  assert.match(await page.locator('#errors li').last().textContent(), /^broken\.hdr: cannot decode this Radiance HDR file/);
  await waitView(page, () => page.click('[data-example="synthetic-1"]'));
  assert.equal(await button.isVisible(), false);
}));

test('a panorama that covers part of the sphere is placed in it, its unseen part marked', () => withPage({}, async (page) => {
  const cropped = fs.readFileSync(path.join(ROOT, 'tests/fixtures/bedroom_cropped_gpano.jpg'));
  await waitView(page, () => page.setInputFiles('#files', { name: 'cropped.jpg', mimeType: 'image/jpeg', buffer: cropped }));
  const info = await page.locator('#source-info').textContent();
  assert.match(info, /^cropped\.jpg: 1024×342, output 1024×512; covers rows 85–427 of a 1024×512 sphere \(its GPano XMP\)/, info);
  const share = await page.evaluate(() => {
    const u = window.pnvs.view.unseen;
    return u.reduce((n, k) => n + k, 0) / u.length;
  });
  // The 170 unknown rows are a third of the sphere; from 0.5 m forward the view sees a little
  // more of what the camera saw.
  console.log(`cropped bedroom: ${(100 * share).toFixed(1)} % of the view at (0, 0.5, 0) m unseen`);
  assert.ok(share > 0.25 && share < 0.34, `${share}`);
  await page.check('input[name="mode"][value="holes"]');
  await shot(page, 'cropped-1-unseen');
  // A layout file describes a whole panorama: with a cropped one it is refused.
  const before = await errorCount(page);
  await page.setInputFiles('#files', [
    { name: 'cropped.jpg', mimeType: 'image/jpeg', buffer: cropped },
    { name: 'cropped.layout.json', mimeType: 'application/json', buffer: fs.readFileSync(BEDROOM_LAYOUT) },
  ]);
  await page.waitForFunction((n) => document.querySelectorAll('#errors li').length > n, before);
  assert.match(await page.locator('#errors li').last().textContent(), /layout file for a panorama that covers part of the sphere/);
}));

test('bad files get a message each and the page still works', () => withPage({ example: 'bedroom' }, async (page) => {
  const made = await page.evaluate(async () => {
    const c = new OffscreenCanvas(300, 100);
    const g = c.getContext('2d');
    g.fillStyle = '#48c';
    g.fillRect(0, 0, 300, 100);
    const wide = new Uint8Array(await (await c.convertToBlob({ type: 'image/png' })).arrayBuffer());
    const bitmap = await createImageBitmap(await (await fetch('examples/bedroom.png')).blob());
    const j = new OffscreenCanvas(bitmap.width, bitmap.height);
    j.getContext('2d').drawImage(bitmap, 0, 0);
    const jpeg = new Uint8Array(await (await j.convertToBlob({ type: 'image/jpeg', quality: 0.9 })).arrayBuffer());
    return { wide: Array.from(wide), jpeg: Array.from(jpeg.subarray(0, jpeg.length >> 1)) };
  });
  const cases = [
    ['corrupt.png', 'image/png', Buffer.from(Array.from({ length: 4096 }, (_, i) => (i * 7919) % 251)), /not a PNG, JPEG, WebP, Radiance HDR or OpenEXR/],
    ['truncated.jpg', 'image/jpeg', Buffer.from(made.jpeg), /truncated/],
    ['wide.png', 'image/png', Buffer.from(made.wide), /300×100 \(3\.00:1\).*CroppedAreaTopPixels/],
    ['huge.png', 'image/png', pngHeader(20000, 10000), /20000×10000.*up to 16384×8192/],
  ];
  for (const [name, mimeType, buffer, expected] of cases) {
    const before = await errorCount(page);
    await page.setInputFiles('#files', { name, mimeType, buffer });
    await page.waitForFunction((n) => document.querySelectorAll('#errors li').length > n, before);
    const message = await page.locator('#errors li').last().textContent();
    assert.match(message, expected, `${name}: ${message}`);
    assert.ok(message.startsWith(name), message);
    await shot(page, `6-refused-${name.replace('.', '-')}`);
  }
  // A move out of the room typed into the fields is refused with a message, the camera stays in.
  const before = await errorCount(page);
  await page.fill('#tx', '25');
  await page.press('#tx', 'Enter');
  await page.waitForFunction((n) => document.querySelectorAll('#errors li').length > n, before);
  assert.match(await page.locator('#errors li').last().textContent(), /outside the room/);
  assert.ok((await page.evaluate(() => window.pnvs.t[0])) < 10);
  // Still working: a synthetic room opens and its view appears.
  await waitView(page, () => page.click('[data-example="synthetic-1"]'));
  assert.equal(await page.evaluate(() => window.pnvs.name), 'Synthetic room 1');
  await shot(page, '7-still-working');
}));

test('the 360° viewer shows the result and the source', () => withPage({ example: 'bedroom' }, async (page) => {
  const status = await page.textContent('#viewer-status');
  assert.match(status, /^\d+×\d+/);
  await page.check('input[name="look"][value="source"]');
  await page.waitForFunction(() => /^\d+×\d+/.test(document.getElementById('viewer-status').textContent));
  const lit = await page.evaluate(() => {
    const c = document.getElementById('viewer');
    const g = document.createElement('canvas');
    g.width = 64;
    g.height = 32;
    const x = g.getContext('2d');
    x.drawImage(c, 0, 0, 64, 32);
    const d = x.getImageData(0, 0, 64, 32).data;
    let spread = 0;
    for (let k = 0; k < d.length; k += 4) spread += Math.abs(d[k] - d[0]);
    return spread / (d.length / 4);
  });
  assert.ok(lit > 5, `the viewer is not blank (${lit})`);
  await shot(page, '8-viewer');
}));

test('once loaded, the page works offline: the examples open without the network', () => withPage({}, async (page) => {
  await page.waitForFunction(() => window.pnvs.examplesFetched, null, { timeout: 120000 });
  await page.context().setOffline(true);
  try {
    await waitView(page, () => page.click('[data-example="synthetic-2"]'));
    assert.equal(await page.evaluate(() => window.pnvs.name), 'Synthetic room 2');
  } finally {
    await page.context().setOffline(false);
  }
}));


test('panoramas wider than the GPU texture limit are split into tiles', () => withPage({ query: '?maxTexture=256', viewport: { width: 1200, height: 1400 }, example: 'bedroom' }, async (page) => {
  const status = await page.textContent('#viewer-status');
  assert.match(status, /1024×512 shown as 4×2 textures/);
  await page.screenshot({ path: path.join(ARTIFACTS, '9-tiled-viewer.png'), fullPage: true });
}));
