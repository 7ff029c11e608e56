// The camera: the floor plan (where the camera may stand is the core's rule, through the
// bindings), the x/y/z fields, the height slider, and the preview and learned view each position
// asks for.

import { cameraClear, cameraClearance } from './pkg/pnvs_wasm.js';
import { FloorPlan } from './floorplan.js';
import { $, call, setProgress, showError, state, superseded } from './state.js';
import { drawSource } from './editor.js';
import { drawResult, frameImage, showLook } from './views.js';
import { EDGE, FAST_MS, FINE_MESH_ROWS, MESH_ROWS, STRONG_EDGE, WalkViewer } from './walk.js';

export const plan = new FloorPlan($('plan'), (t, final) => onMove(t, final), cameraClear);

export let walk = null;
try {
  walk = new WalkViewer($('walk'), { plan, status: (text) => { $('walk-status').textContent = text; } });
  walk.bindButtons($('walk-wrap'));
} catch (e) {
  showError(`The walk viewer cannot start: ${e.message}`);
}

/** The walk viewer's mesh of the open panorama and room (again after the room changes), with
 * `rows` rows; by default the coarse mesh, then the fine one where the coarse one's first frames
 * leave room for four times the triangles at 60 frames/s. */
export async function refreshMesh(rows) {
  if (!walk || !state.sourceBitmap || !state.info) return;
  const fit = (r) => Math.min(r, 2 * state.info.height);
  try {
    const mesh = await call('mesh', { rows: fit(rows ?? MESH_ROWS), edge: EDGE, strong: STRONG_EDGE });
    walk.setSource(state.sourceBitmap, mesh, mesh.rows);
    if (state.preview) walk.setBackground(frameImage(state.preview, 'result'), state.preview.t);
    const ms = walk.frameTime(3);
    state.walkFrames = { ...state.walkFrames, [mesh.rows]: ms };
    if (rows === undefined && ms < FAST_MS && fit(FINE_MESH_ROWS) > mesh.rows) return refreshMesh(FINE_MESH_ROWS);
    $('walk-status').textContent += `; ${ms.toFixed(1)} ms a frame`;
  } catch (e) {
    if (!superseded(e)) showError(e.message);
  }
}

/** Shows the room of `info` (what the worker says of the open panorama). */
export function showRoom(info) {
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
  refreshMesh();
}

export const fields = ['tx', 'ty', 'tz'].map($);
// The fields always show the camera, except the one a person is typing in (until it changes).
function onMove(t, final) {
  state.t = t;
  fields.forEach((f, i) => { if (!f.dataset.editing) f.value = t[i].toFixed(2); });
  if (document.activeElement !== $('height-slider')) $('height-slider').value = String(t[2]);
  if (!state.info) return;
  walk?.follow(t);
  requestPreview(t);
  clearTimeout(state.viewTimer);
  state.viewGeneration++;
  if (final) state.viewTimer = setTimeout(() => requestView(t), 150);
}
fields.forEach((f) => f.addEventListener('input', () => { f.dataset.editing = '1'; }));
fields.forEach((f) => f.addEventListener('blur', () => {
  delete f.dataset.editing;
  f.value = state.t[fields.indexOf(f)].toFixed(2);
}));
fields.forEach((f, i) => f.addEventListener('change', () => {
  delete f.dataset.editing;
  // Only the coordinate typed changes: the others are the camera's, whatever their fields hold.
  const wanted = plan.t.slice();
  wanted[i] = Number(f.value);
  if (!wanted.every(Number.isFinite)) { showError('x, y and z must be numbers (metres).'); f.value = state.t[i].toFixed(2); return; }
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
    frame.t = t;
    state.preview = frame;
    walk?.setBackground(frameImage(frame, 'result'), t);
    if (state.shown !== 'view' || state.view?.t !== t) {
      state.shown = 'preview';
      drawResult();
      $('view-label').textContent = `geometry preview ${frame.width}×${frame.height}, ${frame.ms.toFixed(0)} ms — the learned view follows when the camera stops`;
    }
  } catch (e) {
    if (!superseded(e)) showError(e.message);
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
    if (walk) {
      const image = frameImage(frame, 'result');
      walk.setBackground(image, t);
      walk.showLearned(image, t);
    }
    state.shown = 'view';
    drawResult();
    $('download').disabled = false;
    $('download-hdr').disabled = false;
    $('view-label').textContent = `learned view ${frame.width}×${frame.height} at (${t.map((v) => +v.toFixed(3)).join(', ')}) m, ${frame.ms.toFixed(0)} ms`;
    document.body.dataset.view = 'learned';
    showLook();
  } catch (e) {
    if (superseded(e)) return;
    showError(e.message);
    document.body.dataset.view = 'failed';
  } finally {
    setProgress(1, 'Ready', { done: true });
  }
}

