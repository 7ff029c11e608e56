// The wasm bindings' error paths, in Node (the same module the page loads): every bad input is
// a JS Error with the pipeline's message, and the objects keep working afterwards.

import { test, before } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { SITE } from './harness.mjs';

let wasm;
let pipeline;
let panorama;
const read = (f) => new Uint8Array(fs.readFileSync(path.join(SITE, f)));

before(async () => {
  wasm = await import(path.join(SITE, 'pkg/pnvs_wasm.js'));
  await wasm.default({ module_or_path: read('pkg/pnvs_wasm_bg.wasm') });
  const json = new TextDecoder().decode(read('models/model.json'));
  pipeline = new wasm.Pipeline(json, read('models/encoder.onnx'), read('models/depth.onnx'), read('models/upsample.onnx'), read('models/synth.onnx'));
  // A plain grey 2:1 panorama with a box room drawn as layout.txt.
  const [w, h] = [512, 256];
  const rgba = new Uint8Array(w * h * 4).fill(128);
  const layout = [64, 192, 320, 448].flatMap((u) => [`${u} 80`, `${u} 190`]).join('\n');
  panorama = pipeline.open(rgba, w, h, new TextEncoder().encode(layout), 1.6);
});

const throwsWith = (f, pattern) => assert.throws(f, (e) => e instanceof Error && pattern.test(e.message), String(pattern));

test('the networks and their description are checked', () => {
  const json = new TextDecoder().decode(read('models/model.json'));
  throwsWith(() => new wasm.Pipeline('{', read('models/encoder.onnx'), read('models/depth.onnx'), read('models/upsample.onnx'), read('models/synth.onnx')), /model\.json/);
  throwsWith(() => new wasm.Pipeline(json, new Uint8Array([1, 2, 3]), read('models/depth.onnx'), read('models/upsample.onnx'), read('models/synth.onnx')), /encoder\.onnx/);
  throwsWith(() => new wasm.Pipeline(json, read('models/encoder.onnx'), read('models/depth.onnx'), undefined, read('models/synth.onnx')), /upsample/);
  assert.equal(pipeline.networkHeight, 128);
});

test('panoramas that are not 2:1, too large or the wrong length are refused', () => {
  throwsWith(() => pipeline.open(new Uint8Array(300 * 100 * 4), 300, 100, undefined, 1.6), /300×100.*twice as wide/);
  throwsWith(() => pipeline.open(new Uint8Array(16), 20000, 10000, undefined, 1.6), /image|pixels|limit/i);
  throwsWith(() => pipeline.open(new Uint8Array(16), 10000, 5000, undefined, 1.6), /downscale it to at most 4096 wide/);
  throwsWith(() => pipeline.open(new Uint8Array(10), 64, 32, undefined, 1.6), /10 bytes of pixels for a 64×32/);
  throwsWith(() => pipeline.open(new Uint8Array(64 * 32 * 4), 64, 32, undefined, -1), /camera height/);
});

test('bad layout files and corners say why', () => {
  const rgba = new Uint8Array(512 * 256 * 4).fill(100);
  throwsWith(() => pipeline.open(rgba, 512, 256, new TextEncoder().encode('1 2\nthree 4\n'), 1.6), /layout file/);
  throwsWith(() => pipeline.open(rgba, 512, 256, new TextEncoder().encode('10 200\n10 100\n'), 1.6), /room/);
  const points = panorama.points();
  throwsWith(() => panorama.setPoints(points.subarray(0, 5)), /pairs/);
  const bad = Float64Array.from(points);
  bad[1] = 250; // a ceiling point below the horizon
  throwsWith(() => panorama.setPoints(bad), /not a room around the camera/);
  assert.deepEqual(Array.from(panorama.points()), Array.from(points), 'a refused edit changes nothing');
});

test('a move out of the room says the room extent; one inside renders', () => {
  throwsWith(() => panorama.preview(5, 0, 0), /a move by \(5, 0, 0\) m leaves the room: .*x from -?[\d.]+ to [\d.]+ m/);
  throwsWith(() => panorama.view(0, 0, 1e308), /\(0, 0, 1e308\) m leaves the room/);
  throwsWith(() => panorama.preview(Number.NaN, 0, 0), /NaN|finite/);
  const frame = panorama.preview(0.2, 0.1, 0);
  assert.equal(frame.width, 512);
  assert.equal(frame.rgba().length, 512 * 256 * 4);
  const view = panorama.view(0.2, 0.1, 0);
  assert.equal(view.depth().length, 512 * 256);
  assert.equal(view.layout().length, 2 * 512);
});

test('a corrected room re-estimates the depth over its layout', () => {
  const before = panorama.view(0.2, 0.1, 0).depth();
  const points = panorama.points();
  const wider = Float64Array.from(points);
  // Pull the first corner's column (ceiling and floor point) 20 px to the left.
  wider[0] -= 20;
  wider[2] -= 20;
  panorama.setPoints(wider);
  const after = panorama.view(0.2, 0.1, 0).depth();
  let changed = 0;
  for (let k = 0; k < before.length; k += 1) if (Math.abs(before[k] - after[k]) > 0.01) changed += 1;
  assert.ok(changed > before.length / 50, `${changed} of ${before.length} depth pixels changed`);
  panorama.setPoints(points);
  const back = panorama.view(0.2, 0.1, 0).depth();
  assert.deepEqual(Array.from(back), Array.from(before), 'the original room gives the original depth');
});

test('where the camera may stand is the core rule: inside, 0.15 m from walls, 0.2 m from floor and ceiling', () => {
  assert.deepEqual([...wasm.cameraClearance()], [0.15, 0.2, 0.2]);
  // An L-shaped room around the camera (metres, camera frame), floor 1.6 m below, ceiling 1.2 m above.
  const L = [[-2, -1.5], [3, -1.5], [3, 1], [0.5, 1], [0.5, 2.5], [-2, 2.5]];
  const plan = Float64Array.from(L.flat());
  // The definition, written out independently: point in polygon, distance to the nearest wall.
  const inside = (x, y) => {
    let odd = false;
    for (let i = 0, j = L.length - 1; i < L.length; j = i++) {
      const [[xi, yi], [xj, yj]] = [L[i], L[j]];
      if ((yi > y) !== (yj > y) && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) odd = !odd;
    }
    return odd;
  };
  const wall = (x, y) => Math.min(...L.map((a, k) => {
    const b = L[(k + 1) % L.length];
    const [dx, dy] = [b[0] - a[0], b[1] - a[1]];
    const s = Math.max(0, Math.min(1, ((x - a[0]) * dx + (y - a[1]) * dy) / (dx * dx + dy * dy)));
    return Math.hypot(x - a[0] - s * dx, y - a[1] - s * dy);
  }));
  let agree = 0;
  let allowed = 0;
  for (let i = 0; i <= 60; i++) {
    for (let j = 0; j <= 50; j++) {
      for (const z of [-1.5, -1.39, 0, 0.99, 1.1]) {
        // Grid points a millimetre off the walls' lines, so the two floating-point paths never
        // sit on a tie.
        const [x, y] = [-2.5 + i * 0.1 + 0.001, -2 + j * 0.1 + 0.001];
        const expected = inside(x, y) && wall(x, y) >= 0.15 && z > -1.6 + 0.2 && z < 1.2 - 0.2;
        const got = wasm.cameraClear(plan, -1.6, 1.2, x, y, z);
        assert.equal(got, expected, `(${x}, ${y}, ${z})`);
        agree++;
        if (got) allowed++;
      }
    }
  }
  assert.ok(allowed > 1000 && allowed < agree / 2, `${allowed} of ${agree}`);
  // Not a room, or not finite: nowhere.
  assert.equal(wasm.cameraClear(Float64Array.from([0, 0, 1, 0]), -1.6, 1.2, 0, 0, 0), false);
  assert.equal(wasm.cameraClear(plan, -1.6, 1.2, NaN, 0, 0), false);
  assert.equal(wasm.cameraClear(plan.subarray(0, 5), -1.6, 1.2, 0, 0, 0), false);
});

test('camera paths: sampled and written as pnvs render-path samples and reads them, bad ones refused', () => {
  // Forward 1 m and back, 0.5 m/s at 30 fps: two legs of 60 frames and the last pose.
  const keys = new Float64Array([0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0]);
  const poses = wasm.samplePath(keys, false, 30, 0.5);
  assert.equal(poses.length, 121 * 5);
  assert.ok(Math.abs(poses[60 * 5 + 1] - 1) < 1e-12 && poses[120 * 5 + 1] === 0);
  // The yaw turns the short way: from 170° to −170° through 180°.
  const turn = wasm.samplePath(new Float64Array([0, 0, 0, (170 * Math.PI) / 180, 0, 0, 0, 0, (-170 * Math.PI) / 180, 0]), false, 30, 0.5);
  assert.ok(Math.abs(turn.at(-2) - (190 * Math.PI) / 180) < 1e-9, String(turn.at(-2)));
  assert.equal(wasm.formatPath(new Float64Array([0, 0, 0, 0, 0, 0.1 + 0.2, 1, 0, Math.PI / 2, -0.1]), true),
    '# x y z yaw pitch: metres (X right, Y forward, Z up), degrees\n0 0 0 0 0\n0.3 1 0 90 -5.73\nclosed\n');
  throwsWith(() => wasm.samplePath(new Float64Array([0, 0, 0, 0, 0]), false, 30, 0.5), /1 keyframes, a path needs at least two/);
  throwsWith(() => wasm.samplePath(new Float64Array([0, 0, 0, 0]), false, 30, 0.5), /x, y, z, yaw, pitch per keyframe/);
  throwsWith(() => wasm.samplePath(new Float64Array([0, 0, 0, 0, NaN, 0, 1, 0, 0, 0]), false, 30, 0.5), /finite/);
  throwsWith(() => wasm.samplePath(new Float64Array([0, 0, 0, 0, 2, 0, 1, 0, 0, 0]), false, 30, 0.5), /pitch is beyond ±90°/);
  throwsWith(() => wasm.samplePath(new Float64Array([0, 0, 0, 0, 0, 1e300, 0, 0, 0, 0]), false, 30, 0.5), /frames at this speed and frame rate, at most 216000/);
  throwsWith(() => wasm.samplePath(keys, false, 0, 0.5), /positive, finite/);
});

test('the walk mesh: the core mesh over the open panorama, bad sizes and thresholds refused', () => {
  const mesh = panorama.mesh(64, 0.1, 0.5);
  const [positions, uvs, indices] = [mesh.positions(), mesh.uvs(), mesh.indices()];
  assert.equal(positions.length, 3 * 66 * 129);
  assert.equal(uvs.length, 2 * 66 * 129);
  assert.equal(indices.length / 3 + mesh.cut, 2 * 65 * 128);
  assert.ok(positions.every(Number.isFinite) && indices.every((k) => k < 66 * 129));
  mesh.free();
  throwsWith(() => panorama.mesh(0, 0.1, 0.5), /rows|range|size|grid/i);
  throwsWith(() => panorama.mesh(64, -1, 0.5), /mesh edge threshold/);
  throwsWith(() => panorama.mesh(64, NaN, 0.5), /mesh edge threshold/);
  throwsWith(() => panorama.mesh(64, 0.1, 0.05), /mesh strong-edge threshold/);
});

test('straightening: a given tilt turns the panorama, a blank one is taken as it is, bad input is refused', () => {
  const [w, h] = [256, 128];
  const blank = new Uint8Array(w * h * 4).fill(128);
  const none = wasm.straighten(blank, w, h, new Uint8Array(), w, h, false);
  assert.equal(none.source, 'none');
  assert.equal(none.applied, false);
  assert.match(none.note, /too few straight edges/);
  assert.deepEqual(none.rgba(), blank);
  none.free();
  // A gradient from top to bottom, turned upside down by a roll of 180°: its rows reverse.
  const rows = new Uint8Array(w * h * 4);
  for (let k = 0; k < w * h; k++) rows.fill(Math.floor(((k / w) | 0) * 255 / (h - 1)), 4 * k, 4 * k + 4);
  const flipped = wasm.straighten(rows, w, h, new Uint8Array(), w, h, false, 0, 180);
  assert.equal(flipped.source, 'given');
  assert.equal(flipped.applied, true);
  const out = flipped.rgba();
  flipped.free();
  assert.ok(Math.abs(out[0] - 255) <= 2 && Math.abs(out[4 * (w * h - 1)]) <= 2, `${out[0]} ${out[4 * (w * h - 1)]}`);
  // Turned back as the file was taken: the gradient again.
  const back = wasm.turnBack(out, w, h, 0, 180);
  let worst = 0;
  for (let k = 0; k < back.length; k += 4) worst = Math.max(worst, Math.abs(back[k] - rows[k]));
  assert.ok(worst <= 3, `turned back within ${worst}`);
  throwsWith(() => wasm.turnBack(out, w, h, 0, 200), /roll/);
  const off = wasm.straighten(rows, w, h, new Uint8Array(), w, h, true, 10, 10);
  assert.equal(off.source, 'off');
  assert.equal(off.applied, false);
  off.free();
  throwsWith(() => wasm.straighten(rows, w, h, new Uint8Array(), w, h, false, 95, 0), /pitch/);
  // Dragging the horizon ahead up by 2° straightens 2° more pitch; at the side, roll.
  const [p, r] = wasm.correctTilt(-30, 0, 0, 2);
  assert.ok(Math.abs(p + 28) < 1e-9 && Math.abs(r) < 1e-9, `${p} ${r}`);
  const [p2, r2] = wasm.correctTilt(0, 0, 90, 2);
  assert.ok(Math.abs(p2) < 1e-9 && Math.abs(Math.abs(r2) - 2) < 1e-9, `${p2} ${r2}`);
  throwsWith(() => wasm.correctTilt(0, 0, 0, 100), /latitude/);
  throwsWith(() => wasm.straighten(rows.subarray(8), w, h, new Uint8Array(), w, h, false), /bytes of pixels for a 256×128 image/);
  throwsWith(() => wasm.straighten(new Uint8Array(300 * 100 * 4), 300, 100, new Uint8Array(), 300, 100, false), /300×100|grid|2·height/);
});

test('file metadata: hostile XMP and a lying size are refused before decoding, a cropped panorama placed in its sphere', () => {
  const jpeg = (xmp) => {
    const head = new TextEncoder().encode('http://ns.adobe.com/xap/1.0/\0');
    const body = new TextEncoder().encode(xmp);
    const len = 2 + head.length + body.length;
    return new Uint8Array([0xff, 0xd8, 0xff, 0xe1, len >> 8, len & 255, ...head, ...body, 0xff, 0xd9]);
  };
  const gpano = (fields) => jpeg(`<x:xmpmeta><rdf:Description xmlns:GPano="http://ns.google.com/photos/1.0/panorama/" ${fields}/></x:xmpmeta>`);
  wasm.checkPlacement(gpano('GPano:PosePitchDegrees="3"'), 1024, 512);
  wasm.checkPlacement(new Uint8Array([1, 2, 3]), 1024, 512); // not a container it reads: nothing to check
  throwsWith(() => wasm.checkPlacement(gpano('GPano:PoseRollDegrees="1e308"'), 1024, 512), /PoseRollDegrees/);
  throwsWith(() => wasm.checkPlacement(gpano('GPano:FullPanoWidthPixels="1024" GPano:FullPanoHeightPixels="512" GPano:CroppedAreaImageHeightPixels="400" GPano:CroppedAreaImageWidthPixels="1024"'), 1024, 512), /CroppedAreaImageHeightPixels says 400, the image has 512/);
  const cropped = gpano('GPano:FullPanoWidthPixels="1024" GPano:FullPanoHeightPixels="512" GPano:CroppedAreaTopPixels="85" GPano:CroppedAreaImageHeightPixels="342" GPano:CroppedAreaImageWidthPixels="1024"');
  assert.deepEqual(Array.from(wasm.checkPlacement(cropped, 1024, 342)), [0, 85, 1024, 342, 1024, 512]);
  assert.equal(wasm.checkPlacement(gpano('GPano:PosePitchDegrees="3"'), 1024, 512).length, 0);
  // Placed: the sphere's 512 rows, 342 of them known; decoded at half the size, the area halves.
  const band = new Uint8Array(1024 * 342 * 4).fill(128);
  const placed = wasm.place(band, 1024, 342, cropped, 1024, 342);
  assert.deepEqual([placed.width, placed.height, placed.top, placed.rows], [1024, 512, 85, 342]);
  assert.equal(placed.known().reduce((n, k) => n + k, 0), 1024 * 342);
  const half = wasm.place(new Uint8Array(512 * 171 * 4), 512, 171, cropped, 1024, 342);
  assert.deepEqual([half.width, half.height, half.top, half.rows], [512, 256, 43, 171]);
  assert.equal(wasm.place(band, 1024, 342, new Uint8Array(), 1024, 342), undefined);
  throwsWith(() => wasm.place(band.subarray(4), 1024, 342, cropped, 1024, 342), /bytes of pixels/);
  const truncated = jpeg('<x/>').subarray(0, 12);
  throwsWith(() => wasm.checkPlacement(truncated, 1024, 512), /past the end/);
});
