// What the browser tests and the benchmark share: a static server for the built page (out/web)
// that records every request, and headless Chromium from Debian driven by playwright-core.

import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const SITE = process.env.PNVS_WEB_OUT ? path.resolve(process.env.PNVS_WEB_OUT) : path.join(ROOT, 'out/web');

const TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript', '.css': 'text/css',
  '.wasm': 'application/wasm', '.json': 'application/json', '.png': 'image/png',
  '.jpg': 'image/jpeg', '.txt': 'text/plain', '.onnx': 'application/octet-stream',
};

/**
 * Serves SITE, and `extra` (url path → file) beside it, on 127.0.0.1; returns { url, close }.
 * Cross-origin isolated (COOP/COEP) as scripts/serve.py serves it, so the page runs its threaded
 * build, unless `isolated` is false.
 */
export async function serve(extra = {}, { isolated = true } = {}) {
  const isolation = isolated
    ? { 'cross-origin-opener-policy': 'same-origin', 'cross-origin-embedder-policy': 'require-corp' }
    : {};
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    const file = extra[url.pathname] ?? path.join(SITE, decodeURIComponent(url.pathname === '/' ? '/index.html' : url.pathname));
    if (!file.startsWith(SITE) && !Object.values(extra).includes(file)) { res.writeHead(403); res.end(); return; }
    fs.stat(file, (err, stat) => {
      if (err || !stat.isFile()) { res.writeHead(404); res.end(); return; }
      res.writeHead(200, {
        'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream',
        'content-length': stat.size,
        'cache-control': 'no-cache',
        ...isolation,
      });
      fs.createReadStream(file).pipe(res);
    });
  });
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  return { url: `http://127.0.0.1:${server.address().port}/`, close: () => server.close() };
}

export const CHROMIUM_ARGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--use-gl=swiftshader', '--enable-unsafe-swiftshader',
  '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
];

/** Launches headless Chromium and opens a page that records console errors and requests. */
export async function launch(url) {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: CHROMIUM_ARGS,
  });
  return { browser, ...(await openPage(browser, url)) };
}

/**
 * A page of its own (a fresh browser context: no cache, no state from other tests) at `url`,
 * recording console errors and requests.
 */
export async function openPage(browser, url, viewport = { width: 1400, height: 1800 }) {
  const context = await browser.newContext({ viewport, acceptDownloads: true });
  const page = await context.newPage();
  const consoleErrors = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  context.on('request', (r) => requests.push(r.url()));
  await page.goto(url);
  return { context, page, consoleErrors, requests };
}

/** Waits until the page's models are loaded. */
export async function waitReady(page, timeout = 120000) {
  await page.waitForFunction(() => window.pnvs?.ready, null, { timeout });
}

/** Waits for a learned view after `action`, returns its timing (ms in the worker). */
export async function waitView(page, action, timeout = 120000) {
  const before = await page.evaluate(() => window.pnvs.timings.view.length);
  await action();
  await page.waitForFunction((n) => window.pnvs.timings.view.length > n && document.body.dataset.view === 'learned' && document.body.dataset.state === 'ready', before, { timeout });
}
