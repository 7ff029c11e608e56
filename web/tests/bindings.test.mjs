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
  throwsWith(() => pipeline.open(new Uint8Array(16), 10000, 5000, undefined, 1.6), /downscale it to at most 8192 wide/);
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
