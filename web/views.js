// The new view (its modes, the moved layout over it, download) and the 360° viewer.

import { PanoViewer } from './viewer.js';
import { $, call, params, showError, state, superseded } from './state.js';

export let viewer = null;
try {
  viewer = new PanoViewer($('viewer'), {
    maxTexture: Number(params.get('maxTexture')) || Infinity,
    status: (text) => { $('viewer-status').textContent = text; },
  });
} catch (e) {
  showError(e.message);
}

export function drawLayout(g, boundary, corners, width, colour, handles) {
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

function turbo(x) {
  // A compact approximation of the Turbo colour map (near: warm, far: cool).
  const r = 0.1357 + x * (4.5974 - x * (42.3277 - x * (130.5887 - x * (150.5666 - x * 58.1375))));
  const g = 0.0914 + x * (2.1856 + x * (4.8052 - x * (14.0195 - x * (4.2109 + x * 2.7747))));
  const b = 0.1067 + x * (12.5925 - x * (60.1097 - x * (109.0745 - x * (88.5066 - x * 26.8183))));
  return [r, g, b].map((c) => Math.round(255 * Math.max(0, Math.min(1, c))));
}

export function frameImage(frame, mode) {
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
    // Magenta: the splat's holes; cyan: what the camera never saw (a placed panorama's unknown rows).
    const unseen = frame.unseen?.length ? frame.unseen : null;
    for (let k = 0; k < width * height; k++) {
      if (frame.holes[k]) out.set([255, 0, 200, 255], 4 * k);
      else if (unseen?.[k]) out.set([0, 200, 255, 255], 4 * k);
      else out.set([base[4 * k] >> 1, base[4 * k + 1] >> 1, base[4 * k + 2] >> 1, 255], 4 * k);
    }
  } else {
    out.set(base);
  }
  return new ImageData(out, width, height);
}

const resultCanvas = $('result');
export function drawResult() {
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

export function baseName() {
  return (state.name || 'panorama').replace(/\.[a-z]+$/i, '').replace(/[^\w.-]+/g, '_');
}
export function download(blob, name) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
const viewName = (t) => `${baseName()}_${t.map((v) => v.toFixed(2)).join('_')}`;
/** Whether downloads go back into the file's orientation: the panorama was straightened and the box is ticked. */
const turnBack = () => Boolean(state.upright?.applied) && $('turn-back').checked;
/** The view as shown (with its overlay), turned back as the file was taken when asked, as a PNG Blob. */
export async function viewPng() {
  if (!turnBack()) return new Promise((resolve) => resultCanvas.toBlob(resolve, 'image/png'));
  const { width, height } = resultCanvas;
  const pixels = resultCanvas.getContext('2d').getImageData(0, 0, width, height).data;
  const { rgba } = await call('turnBack', { rgba: pixels.buffer, width, height });
  const canvas = new OffscreenCanvas(width, height);
  canvas.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(rgba.buffer), width, height), 0, 0);
  return canvas.convertToBlob({ type: 'image/png' });
}
$('download').addEventListener('click', async () => {
  const t = state.view?.t ?? state.t;
  try {
    download(await viewPng(), `${viewName(t)}.png`);
  } catch (e) {
    if (!superseded(e)) showError(e.message);
  }
});
/** The learned view at `t` as an HDR file in the panorama's own format, as a Blob. */
export async function hdrView(t) {
  const { bytes, extension, mime } = await call('viewHdr', { t, turnBack: turnBack() });
  return { blob: new Blob([bytes], { type: mime }), name: `${viewName(t)}.${extension}` };
}
$('download-hdr').addEventListener('click', async () => {
  const button = $('download-hdr');
  button.disabled = true;
  try {
    const { blob, name } = await hdrView(state.view?.t ?? state.t);
    download(blob, name);
  } catch (e) {
    if (!superseded(e)) showError(e.message);
  } finally {
    button.disabled = false;
  }
});

// ---- Look around -------------------------------------------------------------------------

export async function showLook() {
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

// ---- Stereo 360 ------------------------------------------------------------------------

/** The omnidirectional stereo pair of the open panorama (top-bottom, left eye on top) for an
 * interpupillary distance of `ipdMm`, as a PNG Blob. */
export async function stereoPng(ipdMm) {
  if (!(ipdMm >= 40 && ipdMm <= 80)) throw new Error(`An IPD of ${ipdMm} mm: choose one within 40–80 mm.`);
  const pair = await call('stereo', { ipd: ipdMm / 1000 });
  const canvas = new OffscreenCanvas(pair.width, pair.height);
  canvas.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(pair.rgba.buffer), pair.width, pair.height), 0, 0);
  state.stereo = { width: pair.width, height: pair.height, ms: pair.ms };
  return canvas.convertToBlob({ type: 'image/png' });
}
$('download-stereo').addEventListener('click', async () => {
  try {
    const ipd = Number($('ipd').value);
    download(await stereoPng(ipd), `${baseName()}_stereo_tb_${ipd}mm.png`);
  } catch (e) {
    if (!superseded(e)) showError(e.message);
  }
});
