// The page: panorama input, the layout editor, the floor plan, the new view and the 360° viewer.
// All inference runs in worker.js; this thread only draws.

import initBindings, { cameraClear, cameraClearance } from './pkg/pnvs_wasm.js';
import { inspectImage } from './imagesize.js';
import { FloorPlan } from './floorplan.js';
import { PanoViewer } from './viewer.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);

// ---- Errors: every failure is shown in the page -------------------------------------------

function showError(message) {
  const item = document.createElement('li');
  item.setAttribute('role', 'alert');
  item.textContent = message;
  const close = document.createElement('button');
  close.textContent = '×';
  close.setAttribute('aria-label', 'Dismiss');
  close.onclick = () => item.remove();
  item.append(close);
  $('errors').append(item);
}
window.addEventListener('error', (e) => showError(`Unexpected error: ${e.message}`));
window.addEventListener('unhandledrejection', (e) => showError(`Unexpected error: ${e.reason?.message ?? e.reason}`));

// ---- The worker -------------------------------------------------------------------------

const worker = new Worker('worker.js', { type: 'module' });
let nextId = 1;
const waiting = new Map();
worker.onmessage = ({ data }) => {
  if (data.type === 'progress') return onProgress(data);
  const pending = waiting.get(data.id);
  waiting.delete(data.id);
  if (data.ok) pending.resolve(data.result); else pending.reject(new Error(data.error));
};
worker.onerror = (e) => showError(`The pipeline stopped: ${e.message || 'the worker failed to start'}`);

function call(type, args = {}, transfer = []) {
  const id = nextId++;
  return new Promise((resolve, reject) => {
    waiting.set(id, { resolve, reject });
    worker.postMessage({ id, type, ...args }, transfer);
  });
}

// ---- Progress -------------------------------------------------------------------------

const progress = $('progress');
function setProgress(fraction, label, { busy = false, done = false } = {}) {
  progress.classList.toggle('busy', busy);
  progress.classList.toggle('done', done);
  const percent = Math.round(100 * Math.max(0, Math.min(1, fraction)));
  progress.querySelector('.bar').style.width = `${percent}%`;
  progress.setAttribute('aria-valuenow', String(percent));
  progress.querySelector('.label').textContent = label;
}
const mb = (bytes) => `${(bytes / 1e6).toFixed(1)} MB`;
function onProgress({ phase, loaded, total }) {
  if (phase === 'runtime') setProgress(total ? loaded / total : 0, `Downloading the runtime: ${mb(loaded)} of ${mb(total)}`);
  if (phase === 'models') setProgress(total ? loaded / total : 0, `Downloading the networks: ${mb(loaded)} of ${mb(total)}`);
  if (phase === 'encoder' && loaded < total) setProgress(0.5, 'Running the encoder and fitting the room…', { busy: true });
}

// ---- State -----------------------------------------------------------------------------

const state = {
  info: null, // what the worker said of the open panorama
  name: '',
  layoutBytes: null, // the layout file given with the panorama, if any
  sourceBitmap: null,
  t: [0, 0, 0],
  preview: null, // the last preview frame
  view: null, // the last learned frame
  shown: null, // 'preview' | 'view'
  previewBusy: false,
  previewWanted: null,
  viewGeneration: 0,
  viewTimer: 0,
  timings: { encoder: [], depth: [], preview: [], view: [] },
};
window.pnvs = state; // for the page's tests and benchmark

const busy = (on) => { document.body.dataset.state = on ? 'busy' : 'ready'; };

// The bindings on this thread too, for the rules the page asks synchronously while a person drags
// (where the camera may stand); the networks stay in the worker.
const bindings = initBindings({ module_or_path: 'pkg/pnvs_wasm_bg.wasm' });
bindings.catch((e) => showError(`Cannot load the WebAssembly module: ${e.message ?? e}`));
const plan = new FloorPlan($('plan'), (t, final) => onMove(t, final), cameraClear);
let viewer = null;
try {
  viewer = new PanoViewer($('viewer'), {
    maxTexture: Number(params.get('maxTexture')) || Infinity,
    status: (text) => { $('viewer-status').textContent = text; },
  });
} catch (e) {
  showError(e.message);
}
state.ui = { plan, viewer };

// ---- Opening panoramas ---------------------------------------------------------------------

async function openPanorama(bytes, layoutBytes, name, cameraHeight) {
  try {
    inspectImage(bytes); // refuse at once what the worker would refuse
  } catch (e) {
    showError(`${name}: ${e.message}`);
    return;
  }
  busy(true);
  const previousLabel = progress.querySelector('.label').textContent;
  try {
    const info = await call('open', {
      bytes: bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength),
      layout: layoutBytes,
      cameraHeight,
    });
    await bindings;
    state.timings.encoder.push(info.ms);
    state.name = name;
    state.layoutBytes = layoutBytes;
    if (state.sourceBitmap) state.sourceBitmap.close();
    state.sourceBitmap = await createImageBitmap(new Blob([bytes]), { colorSpaceConversion: 'none' });
    setInfo(info);
    const notes = [];
    if (info.downscaled) notes.push(`downscaled from ${info.originalWidth}×${info.originalHeight} to 4096×2048 for processing`);
    notes.push(info.estimated ? 'layout estimated by the networks' : 'layout from the file');
    $('source-info').textContent = `${name}: ${info.originalWidth}×${info.originalHeight}, output ${info.width}×${info.height}; ${notes.join('; ')}. Encoded in ${info.ms.toFixed(0)} ms. Drag a corner to correct the layout.`;
    setProgress(1, 'Ready', { done: true });
    for (const id of ['tx', 'ty', 'tz', 'height-slider', 'download-layout', 'estimate']) $(id).disabled = false;
    state.t = [0, 0, 0];
    plan.t = [0, 0, 0];
    plan.move([0, 0.5, 0], true);
    showLook();
  } catch (e) {
    showError(`${name}: ${e.message}`);
    setProgress(1, previousLabel, { done: true });
  } finally {
    busy(false);
  }
}

function setInfo(info) {
  state.info = info;
  plan.setRoom(info.plan, info.floorZ, info.ceilingZ);
  const slider = $('height-slider');
  const [, floorMargin, ceilingMargin] = cameraClearance();
  slider.min = (info.floorZ + floorMargin).toFixed(2);
  slider.max = (info.ceilingZ - ceilingMargin).toFixed(2);
  const source = $('source');
  source.width = info.width;
  source.height = info.height;
  drawSource();
}

async function readFiles(files) {
  const list = [...files];
  const bytesOf = async (f) => new Uint8Array(await f.arrayBuffer());
  const isLayout = (f) => /\.(txt|json)$/i.test(f.name);
  const images = list.filter((f) => !isLayout(f));
  const layouts = list.filter(isLayout);
  if (images.length !== 1) {
    showError(images.length ? 'Drop one panorama at a time (with at most one layout file).' : 'A layout file needs its panorama: drop both together.');
    return;
  }
  const layout = layouts.length ? await bytesOf(layouts[0]) : null;
  await openPanorama(await bytesOf(images[0]), layout, images[0].name, Number($('camera-height').value));
}

const drop = $('drop');
drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
drop.addEventListener('dragleave', () => drop.classList.remove('over'));
drop.addEventListener('drop', (e) => {
  e.preventDefault();
  drop.classList.remove('over');
  readFiles(e.dataTransfer.files);
});
$('files').addEventListener('change', (e) => { readFiles(e.target.files); e.target.value = ''; });

// The examples are fetched once, right after the networks, so they open offline too.
const fetched = new Map();
function fetchBytes(url) {
  if (!fetched.has(url)) {
    const bytes = fetch(url).then(async (response) => {
      if (!response.ok) throw new Error(`cannot load ${url}: HTTP ${response.status}`);
      return new Uint8Array(await response.arrayBuffer());
    });
    bytes.catch(() => fetched.delete(url));
    fetched.set(url, bytes);
  }
  return fetched.get(url).then((b) => b.slice());
}

let examples = [];
async function loadExamples() {
  examples = await (await fetch('examples/examples.json')).json();
  for (const ex of examples) {
    const button = document.createElement('button');
    button.type = 'button';
    button.textContent = ex.name;
    button.dataset.example = ex.id;
    button.disabled = true;
    button.onclick = async () => {
      try {
        const [image, layout] = await Promise.all([fetchBytes(ex.image), ex.layout ? fetchBytes(ex.layout) : null]);
        $('camera-height').value = String(ex.cameraHeight);
        $('credit').textContent = `Example: ${ex.credit}.`;
        await openPanorama(image, layout, ex.name, ex.cameraHeight);
      } catch (e) {
        showError(`${ex.name}: ${e.message}`);
      }
    };
    $('examples').append(button);
  }
}

async function reopen(layoutBytes) {
  busy(true);
  try {
    const info = await call('reopen', { layout: layoutBytes, cameraHeight: Number($('camera-height').value) });
    state.layoutBytes = layoutBytes;
    setInfo(info);
    plan.move(plan.t, true);
  } catch (e) {
    showError(e.message);
  } finally {
    busy(false);
  }
}

$('camera-height').addEventListener('change', async () => {
  if (!state.info) return;
  // Keep the layout the page shows (a file or the user's corrections) at the new scale.
  const layout = state.info.estimated ? null : new TextEncoder().encode(await call('layoutJson'));
  reopen(layout);
});
$('estimate').addEventListener('click', () => reopen(null));
$('download-layout').addEventListener('click', async () => {
  try {
    const json = await call('layoutJson');
    download(new Blob([json], { type: 'application/json' }), `${baseName()}.layout.json`);
  } catch (e) {
    showError(e.message);
  }
});

// ---- The layout editor on the source panorama -------------------------------------------

const sourceCanvas = $('source');
let dragPoint = null;

function drawLayout(g, boundary, corners, width, colour, handles) {
  g.lineWidth = Math.max(1.5, width / 512);
  g.strokeStyle = colour;
  for (const row of [0, 1]) {
    g.beginPath();
    for (let i = 0; i < width; i++) {
      const v = boundary[2 * i + row];
      if (i === 0) g.moveTo(i + 0.5, v); else g.lineTo(i + 0.5, v);
    }
    g.stroke();
  }
  for (let k = 0; k < corners.length; k += 4) {
    g.beginPath();
    g.moveTo(corners[k], corners[k + 1]);
    g.lineTo(corners[k + 2], corners[k + 3]);
    g.stroke();
  }
  if (!handles) return;
  g.fillStyle = colour;
  for (let k = 0; k < corners.length; k += 2) {
    g.beginPath();
    g.arc(corners[k], corners[k + 1], Math.max(5, width / 160), 0, 2 * Math.PI);
    g.fill();
  }
}

function drawSource() {
  const info = state.info;
  const g = sourceCanvas.getContext('2d');
  if (!info || !state.sourceBitmap) return;
  g.drawImage(state.sourceBitmap, 0, 0, info.width, info.height);
  const corners = dragPoint ? dragPoint.points : info.points;
  if (dragPoint) {
    // While dragging only the corners move; the boundary follows when the room is rebuilt.
    g.globalAlpha = 0.35;
    drawLayout(g, info.boundary, info.points, info.width, '#4dd0e1', false);
    g.globalAlpha = 1;
    drawLayout(g, [], corners, 0, '#ffd54f', false);
    g.fillStyle = '#ffd54f';
    for (let k = 0; k < corners.length; k += 2) {
      g.beginPath();
      g.arc(corners[k], corners[k + 1], Math.max(5, info.width / 160), 0, 2 * Math.PI);
      g.fill();
    }
  } else {
    drawLayout(g, info.boundary, corners, info.width, '#4dd0e1', true);
  }
}

function canvasPoint(canvas, e) {
  const rect = canvas.getBoundingClientRect();
  return [((e.clientX - rect.left) / rect.width) * canvas.width, ((e.clientY - rect.top) / rect.height) * canvas.height];
}

sourceCanvas.addEventListener('pointerdown', (e) => {
  if (!state.info || document.body.dataset.state === 'busy') return;
  const [x, y] = canvasPoint(sourceCanvas, e);
  const points = state.info.points;
  const radius = (12 * sourceCanvas.width) / sourceCanvas.getBoundingClientRect().width;
  let best = -1;
  let bestDistance = radius;
  for (let k = 0; k < points.length / 2; k++) {
    const d = Math.hypot(points[2 * k] - x, points[2 * k + 1] - y);
    if (d < bestDistance) { best = k; bestDistance = d; }
  }
  if (best < 0) return;
  sourceCanvas.setPointerCapture(e.pointerId);
  dragPoint = { index: best, points: points.slice() };
});
sourceCanvas.addEventListener('pointermove', (e) => {
  if (!dragPoint) return;
  const [x, y] = canvasPoint(sourceCanvas, e);
  const { index, points } = dragPoint;
  const partner = index % 2 === 0 ? index + 1 : index - 1; // ceiling and floor share the column
  const w = state.info.width;
  const u = ((x % w) + w) % w;
  points[2 * index] = u;
  points[2 * partner] = u;
  points[2 * index + 1] = Math.max(0.5, Math.min(state.info.height - 0.5, y));
  drawSource();
});
sourceCanvas.addEventListener('pointerup', async () => {
  if (!dragPoint) return;
  const { points } = dragPoint;
  busy(true);
  try {
    const info = await call('setPoints', { points });
    dragPoint = null;
    state.timings.depth.push(info.depthMs);
    setInfo({ ...state.info, ...info });
    $('source-info').textContent = `Layout edited: the depth network re-ran over the new room in ${info.depthMs.toFixed(0)} ms (the encoder's outputs are kept).`;
    plan.move(plan.t, true);
  } catch (e) {
    dragPoint = null;
    drawSource();
    showError(`That corner position was refused: ${e.message}`);
  } finally {
    busy(false);
  }
});

// ---- The camera --------------------------------------------------------------------------

const fields = ['tx', 'ty', 'tz'].map($);
function onMove(t, final) {
  state.t = t;
  fields.forEach((f, i) => { if (document.activeElement !== f) f.value = t[i].toFixed(2); });
  if (document.activeElement !== $('height-slider')) $('height-slider').value = String(t[2]);
  if (!state.info) return;
  requestPreview(t);
  clearTimeout(state.viewTimer);
  state.viewGeneration++;
  if (final) state.viewTimer = setTimeout(() => requestView(t), 150);
}
fields.forEach((f) => f.addEventListener('change', () => {
  const wanted = fields.map((x) => Number(x.value));
  if (!wanted.every(Number.isFinite)) { showError('x, y and z must be numbers (metres).'); return; }
  if (!plan.allowed(wanted)) {
    showError(`(${wanted.map((v) => +v.toFixed(3)).join(', ')}) m is outside the room or too close to a wall, the floor or the ceiling; the camera stays inside.`);
  }
  plan.move(plan.allowed(wanted) ? wanted : plan.clamp(wanted), true);
}));
$('height-slider').addEventListener('input', (e) => plan.move([plan.t[0], plan.t[1], Number(e.target.value)], false));
$('height-slider').addEventListener('change', (e) => plan.move([plan.t[0], plan.t[1], Number(e.target.value)], true));

async function requestPreview(t) {
  if (state.previewBusy) { state.previewWanted = t; return; }
  state.previewBusy = true;
  try {
    const frame = await call('preview', { t });
    state.timings.preview.push(frame.ms);
    state.preview = frame;
    if (state.shown !== 'view' || state.view?.t !== t) {
      state.shown = 'preview';
      drawResult();
      $('view-label').textContent = `geometry preview ${frame.width}×${frame.height}, ${frame.ms.toFixed(0)} ms — the learned view follows when the camera stops`;
    }
  } catch (e) {
    showError(e.message);
  } finally {
    state.previewBusy = false;
    const wanted = state.previewWanted;
    state.previewWanted = null;
    if (wanted) requestPreview(wanted);
  }
}

async function requestView(t) {
  const generation = state.viewGeneration;
  document.body.dataset.view = 'pending';
  setProgress(0.5, 'Synthesizing the learned view…', { busy: true });
  try {
    const frame = await call('view', { t });
    state.timings.view.push(frame.ms);
    if (generation !== state.viewGeneration) return; // the camera moved on
    frame.t = t;
    state.view = frame;
    state.shown = 'view';
    drawResult();
    $('download').disabled = false;
    $('view-label').textContent = `learned view ${frame.width}×${frame.height} at (${t.map((v) => +v.toFixed(3)).join(', ')}) m, ${frame.ms.toFixed(0)} ms`;
    document.body.dataset.view = 'learned';
    showLook();
  } catch (e) {
    showError(e.message);
    document.body.dataset.view = 'failed';
  } finally {
    setProgress(1, 'Ready', { done: true });
  }
}

// ---- The new view ------------------------------------------------------------------------

function turbo(x) {
  // A compact approximation of the Turbo colour map (near: warm, far: cool).
  const r = 0.1357 + x * (4.5974 - x * (42.3277 - x * (130.5887 - x * (150.5666 - x * 58.1375))));
  const g = 0.0914 + x * (2.1856 + x * (4.8052 - x * (14.0195 - x * (4.2109 + x * 2.7747))));
  const b = 0.1067 + x * (12.5925 - x * (60.1097 - x * (109.0745 - x * (88.5066 - x * 26.8183))));
  return [r, g, b].map((c) => Math.round(255 * Math.max(0, Math.min(1, c))));
}

function frameImage(frame, mode) {
  const { width, height } = frame;
  const out = new Uint8ClampedArray(width * height * 4);
  const base = mode === 'geometry' && frame.geometry ? frame.geometry : frame.rgba;
  if (mode === 'depth' && frame.depth) {
    let max = 0;
    for (const d of frame.depth) max = Math.max(max, d);
    for (let k = 0; k < width * height; k++) {
      const d = frame.depth[k];
      const [r, g, b] = d > 0 ? turbo(1 - Math.min(1, d / max)) : [0, 0, 0];
      out.set([r, g, b, 255], 4 * k);
    }
  } else if (mode === 'holes') {
    for (let k = 0; k < width * height; k++) {
      if (frame.holes[k]) out.set([255, 0, 200, 255], 4 * k);
      else out.set([base[4 * k] >> 1, base[4 * k + 1] >> 1, base[4 * k + 2] >> 1, 255], 4 * k);
    }
  } else {
    out.set(base);
  }
  return new ImageData(out, width, height);
}

const resultCanvas = $('result');
function drawResult() {
  const frame = state.shown === 'view' ? state.view : state.preview;
  if (!frame) return;
  const mode = document.querySelector('input[name="mode"]:checked').value;
  resultCanvas.width = frame.width;
  resultCanvas.height = frame.height;
  const g = resultCanvas.getContext('2d');
  g.putImageData(frameImage(frame, mode), 0, 0);
  if ($('overlay').checked) drawLayout(g, frame.layout, frame.corners, frame.width, '#ffd54f', false);
}
document.querySelectorAll('input[name="mode"]').forEach((r) => r.addEventListener('change', () => { drawResult(); showLook(); }));
$('overlay').addEventListener('change', drawResult);

function baseName() {
  return (state.name || 'panorama').replace(/\.[a-z]+$/i, '').replace(/[^\w.-]+/g, '_');
}
function download(blob, name) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
$('download').addEventListener('click', () => {
  const t = state.view?.t ?? state.t;
  resultCanvas.toBlob((blob) => download(blob, `${baseName()}_${t.map((v) => v.toFixed(2)).join('_')}.png`), 'image/png');
});

// ---- Look around -------------------------------------------------------------------------

async function showLook() {
  if (!viewer) return;
  const which = document.querySelector('input[name="look"]:checked').value;
  $('viewer-status').textContent = 'Loading…';
  if (which === 'source' && state.sourceBitmap) {
    viewer.setImage(state.sourceBitmap);
  } else if (state.view) {
    const mode = document.querySelector('input[name="mode"]:checked').value;
    viewer.setImage(frameImage(state.view, mode));
  } else {
    $('viewer-status').textContent = 'The new view appears here once it is synthesized.';
  }
}
document.querySelectorAll('input[name="look"]').forEach((r) => r.addEventListener('change', showLook));
$('fullscreen').addEventListener('click', () => {
  const wrap = $('viewer-wrap');
  if (document.fullscreenElement) document.exitFullscreen();
  else wrap.requestFullscreen().catch((e) => showError(`Fullscreen refused: ${e.message}`));
});

// ---- Start ---------------------------------------------------------------------------------

async function start() {
  busy(true);
  try {
    await loadExamples();
    const ready = await call('init', { wasm: 'pkg/pnvs_wasm_bg.wasm', models: 'models' });
    state.ready = ready;
    setProgress(1, `Ready: networks loaded (${mb(ready.modelBytes)})`, { done: true });
    $('files').disabled = false;
    $('camera-height').disabled = false;
    document.querySelectorAll('[data-example]').forEach((b) => { b.disabled = false; });
    for (const ex of examples) for (const url of [ex.image, ex.layout]) if (url) fetchBytes(url).catch(() => {});
  } catch (e) {
    showError(`The page cannot start: ${e.message}`);
    setProgress(0, 'Failed to start');
  } finally {
    busy(false);
  }
}
start();
