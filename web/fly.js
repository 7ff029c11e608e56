// The fly-through: keyframes added in the walk view (or a preset path), previewed in it, and
// recorded into a video the page downloads (video.js encodes it).

import { $, call, showError, state } from './state.js';
import { walk } from './camera.js';
import { baseName, download, frameImage } from './views.js';
import { FPS, encodeMp4, encodeWebm, flatKeys, preset, samplePath } from './video.js';
import { formatPath } from './pkg/pnvs_wasm.js';
import { VrSession, vrSupported } from './xr.js';

const keys = [];
let running = null; // the AbortController of a preview or recording under way

const status = (text) => { $('fly-status').textContent = text; };
const buttons = ['fly-add', 'fly-clear', 'fly-path', 'fly-size', 'fly-mode', 'fly-preview', 'fly-record', 'fly-download'].map($);

/** Enables the controls once a panorama is open (and while nothing runs). */
export function flyReady() {
  for (const b of buttons) b.disabled = !walk || running !== null;
  $('fly-cancel').disabled = running === null;
}

export function addKeyframe() {
  keys.push(walk.pose());
  status(`${keys.length} keyframe${keys.length > 1 ? 's' : ''}; the last at (${keys.at(-1).t.map((v) => v.toFixed(2)).join(', ')}) m`);
}

/** The frames of the chosen path, checked against the room: every pose must be where the camera
 * may stand. */
export function pathFrames(choice = $('fly-path').value) {
  const { keys: path, closed } = choice === 'keys' ? { keys, closed: false } : preset(choice, walk.pose());
  if (path.length < 2) throw new Error('Add at least two keyframes (K in the walk view), or choose a preset path.');
  const frames = samplePath(path, { closed });
  const outside = frames.findIndex((f) => !walk.plan.allowed(f.t));
  if (outside >= 0) {
    throw new Error(`The path leaves the room at ${(outside / FPS).toFixed(1)} s (${frames[outside].t.map((v) => v.toFixed(2)).join(', ')} m): move the keyframes or the camera inside.`);
  }
  return frames;
}

async function run(body) {
  running = new AbortController();
  flyReady();
  try {
    await body(running.signal);
  } catch (e) {
    if (e.name === 'AbortError') status('Cancelled.');
    else { showError(e.message); status('Failed.'); }
  } finally {
    running = null;
    flyReady();
  }
}

export function previewPath() {
  return run(async (signal) => {
    const frames = pathFrames();
    const start = performance.now();
    for (;;) {
      if (signal.aborted) throw new DOMException('cancelled', 'AbortError');
      const k = Math.floor(((performance.now() - start) / 1000) * FPS);
      if (k >= frames.length) break;
      walk.show(frames[k]);
      status(`Preview: ${(k / FPS).toFixed(1)} of ${(frames.length / FPS).toFixed(1)} s`);
      await new Promise((r) => requestAnimationFrame(r));
    }
    walk.show(frames.at(-1));
    walk.plan.move(walk.plan.t, true);
    status(`Previewed ${(frames.length / FPS).toFixed(1)} s.`);
  });
}

/** Records the chosen path at the chosen size; resolves with the video's Blob (and downloads it). */
export function recordPath({ frames } = {}) {
  let result = null;
  return run(async (signal) => {
    frames ??= pathFrames();
    const [width, height] = $('fly-size').value.split('x').map(Number);
    const started = performance.now();
    const progress = (done, total) => {
      const elapsed = (performance.now() - started) / 1000;
      const left = (elapsed / done) * (total - done);
      status(`Recording: frame ${done} of ${total}, about ${left.toFixed(0)} s left`);
    };
    // Fast: the mesh. Quality: the learned view at each frame's position (the one before it
    // again where the camera only turns), seen from its centre.
    let render = (pose) => walk.renderView(pose, width, height);
    let views = 0;
    if ($('fly-mode').value === 'quality') {
      let last = null;
      render = async (pose) => {
        if (!last || last.t.some((v, i) => Math.abs(v - pose.t[i]) > 1e-9)) {
          last = { t: pose.t, image: frameImage(await call('view', { t: pose.t }), 'result') };
          views++;
        }
        return walk.renderView(pose, width, height, last.image);
      };
      const ms = state.timings.view.length ? [...state.timings.view].sort((a, b) => a - b)[state.timings.view.length >> 1] : 500;
      status(`Recording in quality: a learned view per frame, about ${((frames.length * ms) / 1000).toFixed(0)} s`);
    }
    const mp4 = typeof VideoEncoder !== 'undefined';
    const blob = await (mp4 ? encodeMp4 : encodeWebm)(frames, render, { width, height, progress, signal });
    const name = `${baseName()}_walk.${mp4 ? 'mp4' : 'webm'}`;
    state.video = { blob, frames: frames.length, width, height, name, views };
    download(blob, name);
    status(`${name}: ${frames.length} frames, ${width}×${height}, ${FPS} fps, ${(blob.size / 1e6).toFixed(1)} MB, ${((performance.now() - started) / 1000).toFixed(1)} s to make.`);
    result = blob;
  }).then(() => result);
}

if (walk) walk.onSource = flyReady;
// Enter VR only where the browser offers immersive VR: absent, not broken, elsewhere.
vrSupported().then((ok) => { $('enter-vr').hidden = !ok || !walk; });
$('enter-vr').addEventListener('click', () => {
  new VrSession(walk).start().catch((e) => showError(`Cannot enter VR: ${e.message}`));
});
/** The chosen path as a camera path file for `pnvs render-path --path`, written by the
 * bindings (`formatPath`). */
export function pathFile(choice = $('fly-path').value) {
  const { keys: path, closed } = choice === 'keys' ? { keys, closed: false } : preset(choice, walk.pose());
  return formatPath(flatKeys(path), closed);
}

$('fly-add').addEventListener('click', addKeyframe);
$('fly-download').addEventListener('click', () => {
  try {
    pathFrames(); // the same checks as a recording
    download(new Blob([pathFile()], { type: 'text/plain' }), `${baseName()}_path.txt`);
  } catch (e) {
    showError(e.message);
  }
});
$('fly-clear').addEventListener('click', () => { keys.length = 0; status('No keyframes.'); });
$('fly-preview').addEventListener('click', previewPath);
$('fly-record').addEventListener('click', () => recordPath());
$('fly-cancel').addEventListener('click', () => running?.abort());
$('walk').addEventListener('keydown', (e) => {
  if ((e.key === 'k' || e.key === 'K') && walk) { e.preventDefault(); addKeyframe(); }
});
