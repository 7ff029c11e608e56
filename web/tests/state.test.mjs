// The page's state has one owner: requests carry the generation of the panorama and room they were
// made for, and replies of a superseded request are dropped. Each test opens its own page, so it
// passes alone as well as after the others. Screenshots go to out/web-test/state-*.png.
//
// Needs the built page (scripts/web.sh --build-only).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, serve, launch, waitReady, waitView } from './harness.mjs';

const ARTIFACTS = path.join(ROOT, 'out/web-test');
let server;

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  server = await serve();
});
after(() => server?.close());

/** A fresh page with the networks loaded; closed after `body` (with a screenshot). */
async function withPage(name, body) {
  const session = await launch(server.url);
  try {
    await waitReady(session.page);
    await body(session.page);
    await session.page.screenshot({ path: path.join(ARTIFACTS, `state-${name}.png`), fullPage: true });
    assert.deepEqual(session.consoleErrors, []);
  } finally {
    await session.browser.close();
  }
}

const errors = (page) => page.locator('#errors li').allTextContents();
const settle = (page, ms) => page.waitForTimeout(ms);

test('the last panorama chosen wins, however long the one before takes to decode', async () => {
  await withPage('last-wins', async (page) => {
    // An 8192×4096 PNG (the bedroom scaled up) takes seconds to decode and downscale; a small
    // synthetic room chosen 100 ms later must be the one that stays.
    const big = await page.evaluate(async () => {
      const bitmap = await createImageBitmap(await (await fetch('examples/bedroom.png')).blob());
      const c = new OffscreenCanvas(8192, 4096);
      c.getContext('2d').drawImage(bitmap, 0, 0, 8192, 4096);
      const bytes = new Uint8Array(await (await c.convertToBlob({ type: 'image/png' })).arrayBuffer());
      let text = '';
      for (let k = 0; k < bytes.length; k += 0x8000) text += String.fromCharCode(...bytes.subarray(k, k + 0x8000));
      return btoa(text);
    });
    const small = fs.readFileSync(path.join(ROOT, 'tests/fixtures/synthetic_90001_053730.png'));
    await page.setInputFiles('#files', { name: 'big.png', mimeType: 'image/png', buffer: Buffer.from(big, 'base64') });
    await settle(page, 100);
    await waitView(page, () => page.setInputFiles('#files', { name: 'small.png', mimeType: 'image/png', buffer: small }));
    // Until the worker has answered every request, the big one's too (dropped), and a little
    // longer for anything it might still do.
    await page.waitForFunction(() => window.pnvs.inFlight === 0, null, { timeout: 120000 });
    await settle(page, 500);
    await page.waitForFunction(() => document.body.dataset.state === 'ready');
    const shown = await page.evaluate(() => ({
      name: window.pnvs.name,
      width: window.pnvs.info.width,
      info: document.getElementById('source-info').textContent,
    }));
    assert.equal(shown.name, 'small.png');
    assert.equal(shown.width, 1024);
    assert.match(shown.info, /^small\.png: 1024×512/);
    assert.deepEqual(await errors(page), []);
  });
});

test('a move valid in the old room, then a new panorama: no stale banner', async () => {
  await withPage('no-stale-banner', async (page) => {
    await waitView(page, () => page.click('[data-example="synthetic-1"]'));
    const small = await page.evaluate(() => window.pnvs.info);
    await waitView(page, () => page.click('[data-example="bedroom"]'));
    // A camera position the bedroom allows and the synthetic room does not.
    const target = await page.evaluate(async (other) => {
      const { cameraClear } = await import('./pkg/pnvs_wasm.js');
      const info = window.pnvs.info;
      for (let x = -4; x <= 4; x += 0.1) {
        for (let y = -4; y <= 4; y += 0.1) {
          if (cameraClear(Float64Array.from(info.plan), info.floorZ, info.ceilingZ, x, y, 0)
            && !cameraClear(Float64Array.from(other.plan), other.floorZ, other.ceilingZ, x, y, 0)) return [x, y];
        }
      }
      return null;
    }, small);
    assert.ok(target, 'some point is inside the bedroom and outside the synthetic room');
    await page.fill('#tx', target[0].toFixed(2));
    await page.press('#tx', 'Enter');
    await page.fill('#ty', target[1].toFixed(2));
    await page.press('#ty', 'Enter');
    // Within the 150 ms before the learned view is asked for, another panorama.
    await waitView(page, () => page.click('[data-example="synthetic-1"]'));
    await settle(page, 1500);
    assert.deepEqual(await errors(page), []);
    assert.deepEqual(await page.evaluate(() => window.pnvs.t), [0, 0.5, 0]);
  });
});

test('the camera fields always show the camera, and an edit changes only its coordinate', async () => {
  await withPage('fields', async (page) => {
    await waitView(page, () => page.click('[data-example="bedroom"]'));
    // Typed but not committed, then another panorama: the fields show its camera.
    await page.fill('#ty', '1');
    await waitView(page, () => page.click('[data-example="synthetic-2"]'));
    const fields = () => page.evaluate(() => ['tx', 'ty', 'tz'].map((id) => document.getElementById(id).value));
    assert.deepEqual(await fields(), ['0.00', '0.50', '0.00']);
    // Editing x moves along x only: the y typed before does not come back.
    await waitView(page, async () => {
      await page.fill('#tx', '0.3');
      await page.press('#tx', 'Enter');
    });
    const t = await page.evaluate(() => window.pnvs.t);
    assert.ok(Math.abs(t[0] - 0.3) < 1e-9 && t[1] === 0.5 && t[2] === 0, String(t));
    assert.deepEqual(await fields(), ['0.30', '0.50', '0.00']);
  });
});

test('a keyboard alone reaches the file picker and opens it', async () => {
  await withPage('keyboard', async (page) => {
    // The chooser listener is in place before any key is pressed: Playwright starts intercepting
    // file choosers when the first listener is added, and a chooser opened before that is missed.
    const choosers = [];
    page.on('filechooser', (c) => choosers.push(c));
    const reached = new Set();
    for (let k = 0; k < 60 && !(reached.has('drop') && reached.has('files')); k++) {
      await page.keyboard.press('Tab');
      reached.add(await page.evaluate(() => document.activeElement?.id ?? ''));
    }
    assert.ok(reached.has('drop') && reached.has('files'), [...reached].join(', '));
    // Each key opens the chooser; picking through it opens the panorama (and closes the
    // chooser, so the next key can open it again).
    for (const [key, file] of [['Enter', 'synthetic_90001_053730.png'], [' ', 'synthetic_90002_995688.png']]) {
      await page.focus('#drop');
      const before = choosers.length;
      await page.keyboard.press(key);
      for (let k = 0; k < 300 && choosers.length === before; k++) await settle(page, 100);
      assert.equal(choosers.length, before + 1, `${key} opens the file chooser`);
      const chooser = choosers[before];
      assert.ok(chooser.isMultiple());
      await waitView(page, () => chooser.setFiles(path.join(ROOT, 'tests/fixtures', file)));
      assert.equal(await page.evaluate(() => window.pnvs.name), file);
    }
  });
});
