// The walk viewer in headless Chromium: the mesh of the real bedroom drawn from a moved camera
// agrees with the core's splat of the same source and depth; the keys move the camera along the
// floor relative to the view and slide it along a wall; at rest the learned view fades in.
//
// Needs the built page (scripts/web.sh --build-only).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, serve, launch, openPage, waitReady, waitView } from './harness.mjs';

const ARTIFACTS = path.join(ROOT, 'out/web-test');
// The fast (mesh) and quality (learned view) videos of one path: alike, not equal (30.9 dB on
// the bedroom's forward path).
const QUALITY_PSNR = [28, 50];
let server;
let browser;

before(async () => {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  server = await serve();
  ({ browser } = await launch('about:blank'));
});

after(async () => {
  await browser?.close();
  server?.close();
});

async function withBedroom(body) {
  const session = await openPage(browser, server.url);
  try {
    await waitReady(session.page);
    await waitView(session.page, () => session.page.click('[data-example="bedroom"]'));
    await session.page.waitForFunction(() => /triangles/.test(document.getElementById('walk-status').textContent));
    await body(session.page);
    assert.deepEqual(session.consoleErrors, []);
  } finally {
    await session.context.close();
  }
}

test('the mesh seen from (0, 0.5, 0) m equals the core splat there (PSNR ≥ 30 dB where both cover)', () => withBedroom(async (page) => {
  // The core's splat of the same source and depth, its occlusions resolved by a depth test
  // (softmax z-buffer, 0.1 m) as the mesh's are: the composite's soft z-buffer blends an object
  // with the floor behind it where both land, which a mesh never does.
  const result = await page.evaluate(async () => {
    const { ui } = window.pnvs;
    const splat = await ui.call('geometry', { t: [0, 0.5, 0], temperature: 0.1 });
    const w = splat.width;
    const mesh = ui.walk.renderEquirect([0, 0.5, 0], w);
    let se = 0;
    let n = 0;
    let covered = 0;
    for (let k = 0; k < w * (w / 2); k++) {
      if (mesh[4 * k + 3] < 255) continue;
      covered++;
      if (splat.rgba[4 * k + 3] === 0) continue;
      for (let c = 0; c < 3; c++) {
        const d = (mesh[4 * k + c] - splat.rgba[4 * k + c]) / 255;
        se += d * d;
      }
      n++;
    }
    return { psnr: 10 * Math.log10(1 / (se / (3 * n))), both: n / (w * w / 2), covered: covered / (w * w / 2), w };
  });
  console.log(`mesh vs splat at (0, 0.5, 0): ${result.psnr.toFixed(2)} dB over ${(100 * result.both).toFixed(1)} % of ${result.w}×${result.w / 2} (mesh covers ${(100 * result.covered).toFixed(1)} %)`);
  assert.ok(result.both > 0.8, `both cover ${result.both}`);
  assert.ok(result.psnr >= 30, `${result.psnr} dB`);
}));

/** Puts the camera at the source and turns it to the first of 16 directions with a metre of room
 * ahead (the forward preset fits); returns that yaw, or null. */
const faceOpenRoom = (page) => page.evaluate(() => {
  const { plan, walk, fly } = window.pnvs.ui;
  plan.move([0, 0, 0], false);
  for (let k = 0; k < 16; k++) {
    walk.yaw = (k * Math.PI) / 8 - Math.PI;
    try { fly.pathFrames('forward'); return walk.yaw; } catch { /* blocked: the next direction */ }
  }
  return null;
});

const holdUntil = async (page, key, moved, arg) => {
  await page.focus('#walk');
  await page.keyboard.down(key);
  try {
    await page.waitForFunction(moved, arg, { timeout: 60000, polling: 50 });
  } finally {
    await page.keyboard.up(key);
  }
};

test('the keys walk along the floor where one looks, slide along a wall, and the learned view fades in at rest', () => withBedroom(async (page) => {
  await page.focus('#walk');
  // Looking along +X (yaw 90°), W walks towards +X only.
  await page.evaluate(() => { window.pnvs.ui.walk.yaw = Math.PI / 2; });
  const start = await page.evaluate(() => window.pnvs.ui.plan.t.slice());
  await holdUntil(page, 'w', (x) => window.pnvs.ui.plan.t[0] > x + 0.1, start[0]);
  const walked = await page.evaluate(() => window.pnvs.ui.plan.t.slice());
  assert.ok(Math.abs(walked[1] - start[1]) < 1e-6 && Math.abs(walked[2] - start[2]) < 1e-6, `${walked}`);
  // Moving hides the learned view; it fades in again once the camera rests there.
  await page.waitForFunction(() => {
    const { walk, view, plan } = window.pnvs.ui.walk ? { ...window.pnvs.ui, view: window.pnvs.view } : {};
    return view?.t.every((v, i) => v === plan.t[i]) && walk.learned.material.uniforms.opacity.value === 1;
  }, null, { timeout: 120000 });
  await page.screenshot({ path: path.join(ARTIFACTS, 'walk-1-rested.png'), fullPage: false, clip: await page.locator('#walk').boundingBox() });
  // E raises the camera.
  await holdUntil(page, 'e', (z) => window.pnvs.ui.plan.t[2] > z + 0.05, walked[2]);
  const raised = await page.evaluate(() => window.pnvs.ui.plan.t.slice());
  assert.ok(Math.abs(raised[0] - walked[0]) < 1e-9 && Math.abs(raised[1] - walked[1]) < 1e-9, `${walked} → ${raised}`);
  assert.ok(await page.evaluate(() => window.pnvs.ui.walk.fade.to === 0), 'moving fades the learned view out');
  await page.screenshot({ path: path.join(ARTIFACTS, 'walk-2-mesh.png'), clip: await page.locator('#walk').boundingBox() });
  // At the wall on the +X side, walking into it at 45°: the camera slides on along it.
  const atWall = await page.evaluate(() => {
    const { plan, walk } = window.pnvs.ui;
    plan.move(plan.clamp([10, 0, 0]), false);
    walk.yaw = Math.PI / 4;
    return plan.t.slice();
  });
  // Forward at 45° is (1, 1)/√2 in x, y: progress along it, with the wall in the way.
  await holdUntil(page, 'w', (t0) => {
    const t = window.pnvs.ui.plan.t;
    return (t[0] - t0[0] + t[1] - t0[1]) * Math.SQRT1_2 > 0.1;
  }, atWall);
  const slid = await page.evaluate(() => window.pnvs.ui.plan.t.slice());
  assert.ok(await page.evaluate((t) => window.pnvs.ui.plan.allowed(t), slid), 'inside the room');
}));

test('a fly-through forward 1 m and back records to an MP4 that ffprobe reads: H.264, 1280×720, 30 fps, every frame', () => withBedroom(async (page) => {
  // A direction with a metre of room ahead of the source camera.
  const yaw = await faceOpenRoom(page);
  assert.notEqual(yaw, null, 'no direction has a metre of room');
  await page.selectOption('#fly-path', 'forward');
  await page.selectOption('#fly-size', '1280x720');
  // The page's preset walks at 0.5 m/s (121 frames); the test records the same path at 2 m/s,
  // 31 frames, to keep the test command short (swiftshader draws a few frames a second).
  const [download] = await Promise.all([
    page.waitForEvent('download', { timeout: 300000 }),
    page.evaluate(async () => {
      const { walk, fly } = window.pnvs.ui;
      const { preset, samplePath } = await import('./video.js');
      const { keys, closed } = preset('forward', walk.pose());
      assert121(samplePath(keys, { closed }).length);
      return fly.recordPath({ frames: samplePath(keys, { closed, speed: 2 }) });
      function assert121(n) { if (n !== 121) throw new Error(`the preset has ${n} frames, expected 121`); }
    }),
  ]);
  const video = path.join(ARTIFACTS, 'walk-forward.mp4');
  await download.saveAs(video);
  const expected = await page.evaluate(() => window.pnvs.video.frames);
  assert.equal(expected, 31, 'two 1 m legs at 2 m/s and 30 fps, and the last pose');
  const probe = JSON.parse(execFileSync('ffprobe', ['-v', 'error', '-count_frames', '-select_streams', 'v:0',
    '-show_entries', 'stream=codec_name,width,height,r_frame_rate,nb_read_frames', '-of', 'json', video]).toString());
  const [stream] = probe.streams;
  assert.deepEqual([stream.codec_name, stream.width, stream.height, stream.r_frame_rate, Number(stream.nb_read_frames)],
    ['h264', 1280, 720, '30/1', expected]);
  // The camera moves: successive frames differ (the turn point repeats a pose once).
  const hashes = execFileSync('ffmpeg', ['-v', 'error', '-i', video, '-f', 'framemd5', '-']).toString()
    .split('\n').filter((l) => l && !l.startsWith('#')).map((l) => l.split(',').at(-1).trim());
  const changes = hashes.slice(1).filter((h, k) => h !== hashes[k]).length;
  assert.ok(changes >= expected - 3, `${changes} of ${expected - 1} successive frames differ`);
  // The same path as a file for pnvs render-path: three keyframes, the middle one a metre ahead.
  const file = await page.evaluate(() => window.pnvs.ui.fly.pathFile('forward'));
  const lines = file.split('\n').filter((l) => l && !l.startsWith('#')).map((l) => l.split(' ').map(Number));
  assert.equal(lines.length, 3);
  assert.ok(Math.abs(Math.hypot(lines[1][0] - lines[0][0], lines[1][1] - lines[0][1]) - 1) < 1e-3, file);
  const made = await page.textContent('#fly-status');
  console.log(made);
  assert.match(made, /walk\.mp4: 31 frames, 1280×720, 30 fps/);
}));

test('a quality fly-through takes the learned view at every position, and looks like the fast one', () => withBedroom(async (page) => {
  assert.notEqual(await faceOpenRoom(page), null);
  await page.selectOption('#fly-size', '1280x720');
  // Forward 1 m and back at 8 m/s: 2 × 4 frames and the last pose, 9 positions.
  const record = (mode) => Promise.all([
    page.waitForEvent('download', { timeout: 300000 }),
    page.evaluate(async (m) => {
      const { walk, fly } = window.pnvs.ui;
      document.getElementById('fly-mode').value = m;
      const { preset, samplePath } = await import('./video.js');
      const { keys, closed } = preset('forward', walk.pose());
      await fly.recordPath({ frames: samplePath(keys, { closed, speed: 8 }) });
      return window.pnvs.video.views;
    }, mode),
  ]);
  const [fastDownload, fastViews] = await record('fast');
  const [qualityDownload, qualityViews] = await record('quality');
  assert.deepEqual([fastViews, qualityViews], [0, 9], 'one learned view per position in quality, none in fast');
  const files = {};
  for (const [name, download] of [['fast', fastDownload], ['quality', qualityDownload]]) {
    files[name] = path.join(ARTIFACTS, `walk-${name}.mp4`);
    await download.saveAs(files[name]);
    const probe = JSON.parse(execFileSync('ffprobe', ['-v', 'error', '-count_frames', '-select_streams', 'v:0',
      '-show_entries', 'stream=width,height,nb_read_frames', '-of', 'json', files[name]]).toString());
    assert.deepEqual([probe.streams[0].width, probe.streams[0].height, Number(probe.streams[0].nb_read_frames)], [1280, 720, 9]);
  }
  // The same path drawn two ways looks alike: ffmpeg's PSNR between the videos, frame by frame.
  const { stderr } = spawnSync('ffmpeg', ['-i', files.fast, '-i', files.quality, '-lavfi', 'psnr', '-f', 'null', '-'], { encoding: 'utf8' });
  const average = Number(/PSNR .*average:([0-9.]+)/.exec(stderr)?.[1]);
  console.log(`fast against quality: ${average} dB`);
  assert.ok(average > QUALITY_PSNR[0] && average < QUALITY_PSNR[1], `fast against quality: ${average} dB`);
}));

test('without WebCodecs the fly-through records a WebM through MediaRecorder', () => withBedroom(async (page) => {
  assert.notEqual(await faceOpenRoom(page), null);
  const [download] = await Promise.all([
    page.waitForEvent('download', { timeout: 300000 }),
    page.evaluate(async () => {
      const { walk, fly } = window.pnvs.ui;
      delete window.VideoEncoder; // as in a browser without WebCodecs
      document.getElementById('fly-mode').value = 'fast';
      const { preset, samplePath } = await import('./video.js');
      const { keys, closed } = preset('forward', walk.pose());
      await fly.recordPath({ frames: samplePath(keys, { closed, speed: 8 }) });
    }),
  ]);
  assert.match(download.suggestedFilename(), /_walk\.webm$/);
  const file = path.join(ARTIFACTS, 'walk-fallback.webm');
  await download.saveAs(file);
  const probe = JSON.parse(execFileSync('ffprobe', ['-v', 'error', '-count_frames', '-select_streams', 'v:0',
    '-show_entries', 'stream=codec_name,width,height,nb_read_frames', '-of', 'json', file]).toString());
  const [stream] = probe.streams;
  console.log(`WebM fallback: ${stream.codec_name}, ${stream.width}×${stream.height}, ${stream.nb_read_frames} frames`);
  assert.match(stream.codec_name, /^vp[89]$/);
  assert.deepEqual([stream.width, stream.height], [1280, 720]);
  // MediaRecorder stamps frames by the clock: most of the 9 drawn, each shown for its 1/30 s.
  assert.ok(Number(stream.nb_read_frames) >= 5, `${stream.nb_read_frames} frames`);
}));

test('Download stereo 360: a top-bottom pair, left eye on top, whose eyes differ by a small shift', () => withBedroom(async (page) => {
  await page.fill('#ipd', '64');
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download-stereo')]);
  assert.match(download.suggestedFilename(), /_stereo_tb_64mm\.png$/);
  const file = path.join(ARTIFACTS, 'stereo_tb.png');
  await download.saveAs(file);
  const result = await page.evaluate(async () => {
    const bitmap = await createImageBitmap(await window.pnvs.ui.stereoPng(64));
    const c = new OffscreenCanvas(bitmap.width, bitmap.height);
    const g = c.getContext('2d');
    g.drawImage(bitmap, 0, 0);
    const { data } = g.getImageData(0, 0, bitmap.width, bitmap.height);
    const [w, h] = [bitmap.width, bitmap.height / 2];
    // Mean absolute difference of the eyes, and of the top eye against the bottom one shifted
    // by s columns: the best shift is small and positive where most of the room is near.
    const diff = (s) => {
      let sum = 0;
      for (let j = h / 4; j < (3 * h) / 4; j += 4) {
        for (let i = 0; i < w; i += 2) {
          const a = 4 * (j * w + ((i + s + w) % w));
          const b = 4 * ((j + h) * w + i);
          sum += Math.abs(data[a] - data[b]);
        }
      }
      return sum;
    };
    const scores = [-4, -2, 0, 2, 4, 6, 8].map((s) => [s, diff(s)]);
    return { w: bitmap.width, h: bitmap.height, scores, ms: window.pnvs.stereo.ms };
  });
  assert.deepEqual([result.w, result.h], [1024, 1024]);
  const [best] = result.scores.reduce((a, b) => (b[1] < a[1] ? b : a));
  assert.ok(result.scores.find(([s]) => s === 0)[1] > 0, 'the eyes differ');
  assert.ok(best > 0, `the left eye sees the room shifted right of the right eye (best shift ${best} px)`);
  console.log(`stereo pair 1024×1024 in ${result.ms.toFixed(0)} ms; best shift between the eyes ${best} px`);
}));

test('Enter VR: absent without immersive VR; the rig puts the headset at the walk pose; a refused session is reported', () => withBedroom(async (page) => {
  assert.equal(await page.isHidden('#enter-vr'), true, 'headless Chromium has no VR headset: no button');
  const checks = await page.evaluate(async () => {
    const THREE = await import('./vendor/three/three.module.js');
    const { rigMatrix, toPanorama } = await import('./xr.js');
    const t = [0.3, -0.4, 0.1];
    const yaw = 0.7;
    const rig = rigMatrix(t, yaw);
    const at = (x, y, z) => toPanorama(new THREE.Vector3(x, y, z).applyMatrix4(rig));
    const ipd = 0.064;
    const right = [Math.cos(yaw), -Math.sin(yaw), 0];
    const ahead = at(0, 0, -1).map((v, i) => v - t[i]);
    return {
      head: at(0, 0, 0).map((v, i) => v - t[i]),
      ahead: ahead.map((v, i) => v - [Math.sin(yaw), Math.cos(yaw), 0][i]),
      left: at(-ipd / 2, 0, 0).map((v, i) => v - (t[i] - (ipd / 2) * right[i])),
      right: at(ipd / 2, 0, 0).map((v, i) => v - (t[i] + (ipd / 2) * right[i])),
      up: at(0, 1, 0).map((v, i) => v - t[i] - [0, 0, 1][i]),
    };
  });
  for (const [name, error] of Object.entries(checks)) {
    assert.ok(error.every((e) => Math.abs(e) < 1e-9), `${name}: ${error}`);
  }
}));

test('Enter VR shows where the browser offers immersive VR, and a session it refuses is an error in the page', async () => {
  const session = await openPage(browser, 'about:blank');
  try {
    await session.context.addInitScript(() => {
      Object.defineProperty(navigator, 'xr', {
        value: {
          isSessionSupported: async (mode) => mode === 'immersive-vr',
          requestSession: async () => { throw new Error('the headset is not connected'); },
        },
      });
    });
    await session.page.goto(server.url);
    await waitReady(session.page);
    await session.page.waitForSelector('#enter-vr:not([hidden])');
    await session.page.click('#enter-vr');
    await session.page.waitForFunction(() => /Cannot enter VR: the headset is not connected/.test(document.getElementById('errors').textContent));
  } finally {
    await session.context.close();
  }
});
