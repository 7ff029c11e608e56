// The layout editor on the source panorama: drag a corner (its ceiling and floor points keep one
// column); the room is rebuilt and the depth network re-runs in the worker. Dragged anywhere
// else, up or down, the panorama's horizon is levelled there: the straightening is corrected by
// that much (the core's `Tilt::corrected`, through the bindings) and the room made again.

import { correctTilt } from './pkg/pnvs_wasm.js';
import { $, bindings, busy, call, showError, state, superseded } from './state.js';
import { plan, showRoom } from './camera.js';
import { applyTilt } from './intake.js';
import { drawLayout } from './views.js';

const sourceCanvas = $('source');
let dragPoint = null;
let dragHorizon = null; // { x, y, dy }: where the horizon was grabbed, how far it moved
export function drawSource() {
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
  if (dragHorizon) {
    // The grabbed row and where it goes: a straight line, as the horizon of an upright panorama.
    g.lineWidth = Math.max(1, info.width / 512);
    for (const [y, colour] of [[dragHorizon.y, 'rgba(255,255,255,0.5)'], [dragHorizon.y + dragHorizon.dy, '#ff8a65']]) {
      g.strokeStyle = colour;
      g.beginPath();
      g.moveTo(0, y);
      g.lineTo(info.width, y);
      g.stroke();
    }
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
  sourceCanvas.setPointerCapture(e.pointerId);
  if (best < 0) {
    dragHorizon = { x, y, dy: 0 };
    return;
  }
  dragPoint = { index: best, points: points.slice() };
});
sourceCanvas.addEventListener('pointermove', (e) => {
  if (dragHorizon) {
    dragHorizon.dy = canvasPoint(sourceCanvas, e)[1] - dragHorizon.y;
    drawSource();
    return;
  }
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
async function levelHorizon({ x, dy }) {
  const { width, height } = state.info;
  // Up on the canvas lifts the horizon; less than a pixel is a click.
  if (Math.abs(dy) < 1) return;
  const lon = ((x / width) - 0.5) * 360;
  const lift = (-dy / height) * 180;
  try {
    await bindings;
    // Taken as it is, the panorama's tilt so far is level (the bindings say 0 and 0).
    const [pitch, roll] = correctTilt(state.upright.pitch, state.upright.roll, lon, lift);
    await applyTilt(pitch, roll);
  } catch (e) {
    showError(`That horizon was refused: ${e.message}`);
  }
}

sourceCanvas.addEventListener('pointerup', async () => {
  if (dragHorizon) {
    const drag = dragHorizon;
    dragHorizon = null;
    drawSource();
    await levelHorizon(drag);
    return;
  }
  if (!dragPoint) return;
  const { points } = dragPoint;
  const base = state.shownGeneration;
  const generation = ++state.generation;
  clearTimeout(state.viewTimer);
  busy(true);
  try {
    const info = await call('setPoints', { points, generation, base });
    dragPoint = null;
    if (generation < state.shownGeneration) return;
    state.shownGeneration = generation;
    state.timings.depth.push(info.depthMs);
    showRoom({ ...state.info, ...info });
    $('source-info').textContent = `Layout edited: the depth network re-ran over the new room in ${info.depthMs.toFixed(0)} ms (the encoder's outputs are kept).`;
    plan.move(plan.t, true);
  } catch (e) {
    dragPoint = null;
    drawSource();
    if (!superseded(e)) showError(`That corner position was refused: ${e.message}`);
  } finally {
    if (generation === state.generation) busy(false);
  }
});

