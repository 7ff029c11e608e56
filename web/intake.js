// Opening panoramas: the drop zone and the file picker (also from the keyboard), the examples,
// and reopening the open one with another layout or camera height.

import { imageSize, inspectImage } from './imagesize.js';
import { checkPlacement, isHdr, maxPixels } from './pkg/pnvs_wasm.js';
import { $, bindings, busy, call, setProgress, showError, state, superseded } from './state.js';
import { fields, plan, showRoom } from './camera.js';
import { baseName, download, showLook } from './views.js';

// How much the layout network's readings agree on the estimated room: a real photo's room the
// readings disagree on is the one to check corner by corner.
function agreementNote(agreement) {
  return agreement == null ? '' : ` (its three readings of the panorama agree to ${Math.round(100 * agreement)} %)`;
}

/**
 * How the panorama is to be made upright: off, by the pitch and roll typed in (after Apply), or
 * by the file's pose or the estimate (a new panorama always starts there).
 */
function uprightAsk() {
  if (!$('straighten').checked) return { off: true, pitch: null, roll: null };
  return state.tiltGiven ?? { off: false, pitch: null, roll: null };
}

/** Shows what straightening did and makes the picture the page draws and walks in. */
async function showUpright(info, bytes) {
  const u = info.upright;
  if (state.sourceBitmap) state.sourceBitmap.close();
  state.sourceBitmap = u.pixels
    ? await createImageBitmap(new ImageData(new Uint8ClampedArray(u.pixels.rgba.buffer), u.pixels.width, u.pixels.height))
    : await createImageBitmap(new Blob([bytes]), { colorSpaceConversion: 'none' });
  state.upright = { applied: u.applied, pitch: u.pitch, roll: u.roll, source: u.source, ms: u.ms };
  $('turn-back-label').hidden = !u.applied;
  const note = u.note.charAt(0).toUpperCase() + u.note.slice(1);
  $('upright-info').textContent = `${note}${u.source === 'off' ? '' : ` (${u.ms.toFixed(0)} ms)`}.`;
  // To a tenth, and what rounds to zero shown as 0, not −0.0.
  const tenth = (x) => (Math.abs(x) < 0.05 ? '0.0' : x.toFixed(1));
  $('pitch').value = tenth(u.pitch);
  $('roll').value = tenth(u.roll);
  for (const id of ['straighten', 'pitch', 'roll', 'apply-tilt']) $(id).disabled = false;
}

export async function openPanorama(bytes, layoutBytes, name, cameraHeight) {
  try {
    await bindings;
    // Refuse at once what the worker would refuse: hostile metadata, a panorama that covers only
    // part of the sphere (its GPano XMP says which), a file that is not a 2:1 PNG, JPEG or WebP.
    // HDR files are the bindings' to decode and check, in the worker.
    if (!isHdr(bytes)) {
      const { width, height } = imageSize(bytes);
      const area = checkPlacement(bytes, width, height);
      inspectImage(bytes, { maxPixels: maxPixels(), partial: area.length > 0 });
    }
  } catch (e) {
    showError(`${name}: ${e.message}`);
    return;
  }
  const generation = ++state.generation;
  // Nothing asked for the panorama shown so far may land after this one: the pending learned
  // view and the queued preview go.
  clearTimeout(state.viewTimer);
  state.previewWanted = null;
  busy(true);
  const previousLabel = $('progress').querySelector('.label').textContent;
  try {
    const info = await call('open', {
      bytes: bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength),
      layout: layoutBytes,
      cameraHeight,
      generation,
      upright: (state.tiltGiven = null, uprightAsk()),
    });
    await bindings;
    if (generation < state.shownGeneration) return;
    state.shownGeneration = generation;
    state.timings.encoder.push(info.ms);
    state.name = name;
    state.layoutBytes = layoutBytes;
    state.fileLayout = layoutBytes;
    state.sourceBytes = bytes;
    await showUpright(info, bytes);
    showRoom(info);
    const notes = [];
    if (info.hdr) {
      const h = info.hdr;
      notes.push(`HDR (${h.format}, brightest value ${h.peak.toPrecision(3)}): the networks see it tone-mapped (exposure ×${h.exposure.toPrecision(3)}), the views keep its radiance (Download HDR view)${h.clamped ? `; ${h.clamped} negative values read as zero` : ''}`);
    }
    if (info.placed) {
      const p = info.placed;
      notes.push(`covers rows ${p.top}–${p.top + p.rows} of a ${p.width}×${p.height} sphere (its GPano XMP): the rest is filled for the networks, left out of the layout fit, and shown cyan in the hole mask where a view sees it`);
    }
    $('download-hdr').hidden = !info.hdr;
    $('download-hdr').disabled = true;
    if (info.downscaled) notes.push(`downscaled from ${info.originalWidth}×${info.originalHeight} to ${info.decodedWidth}×${info.decodedHeight} for processing`);
    notes.push(info.estimated ? `layout estimated by the networks${agreementNote(info.agreement)}` : 'layout from the file');
    $('source-info').textContent = `${name}: ${info.originalWidth}×${info.originalHeight}, output ${info.width}×${info.height}; ${notes.join('; ')}. Encoded in ${info.ms.toFixed(0)} ms. Drag a corner to correct the layout, or drag elsewhere up or down to level the horizon there.`;
    setProgress(1, 'Ready', { done: true });
    for (const id of ['tx', 'ty', 'tz', 'height-slider', 'download-layout', 'estimate', 'ipd', 'download-stereo']) $(id).disabled = false;
    state.t = [0, 0, 0];
    plan.t = [0, 0, 0];
    for (const f of fields) delete f.dataset.editing;
    plan.move([0, 0.5, 0], true);
    showLook();
  } catch (e) {
    if (superseded(e)) return;
    showError(`${name}: ${e.message}`);
    setProgress(1, previousLabel, { done: true });
  } finally {
    if (generation === state.generation) busy(false);
  }
}
async function readFiles(files) {
  const list = [...files];
  if (!list.length) return; // the picker was cancelled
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
// From the keyboard: Enter or Space on the drop zone opens the file picker (the picker itself is
// reachable with Tab too).
drop.addEventListener('keydown', (e) => {
  if (e.target !== drop || (e.key !== 'Enter' && e.key !== ' ')) return;
  e.preventDefault();
  if (!$('files').disabled) $('files').click();
});

// The examples are fetched once, right after the networks, so they open offline too.
const fetched = new Map();
export function fetchBytes(url) {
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

export let examples = [];
export async function loadExamples() {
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
  const generation = ++state.generation;
  clearTimeout(state.viewTimer);
  busy(true);
  try {
    const info = await call('reopen', { layout: layoutBytes, cameraHeight: Number($('camera-height').value), generation, upright: uprightAsk() });
    if (generation < state.shownGeneration) return;
    state.shownGeneration = generation;
    state.layoutBytes = layoutBytes;
    await showUpright(info, state.sourceBytes);
    showRoom(info);
    plan.move(plan.t, true);
  } catch (e) {
    if (!superseded(e)) showError(e.message);
  } finally {
    if (generation === state.generation) busy(false);
  }
}

$('camera-height').addEventListener('change', async () => {
  if (!state.info) return;
  // Keep the layout the page shows (a file or the user's corrections) at the new scale.
  const layout = state.info.estimated ? null : new TextEncoder().encode(await call('layoutJson'));
  reopen(layout);
});
$('estimate').addEventListener('click', () => reopen(null));
// Straightening off, or by the angles typed in: the room and the views are made again from the
// panorama turned that way (a layout file is kept only for the panorama as it is).
$('straighten').addEventListener('change', () => {
  state.tiltGiven = null;
  // Straightened, the panorama is another image: its room is estimated afresh. As it is, the
  // layout file it came with (if any) fits it again.
  reopen($('straighten').checked ? null : state.fileLayout);
});
/** Straightens the open panorama by this pitch and roll (degrees) and makes its room again. */
export function applyTilt(pitch, roll) {
  if (!Number.isFinite(pitch) || Math.abs(pitch) > 90 || !Number.isFinite(roll) || Math.abs(roll) > 180) {
    showError('The pitch must be within ±90° and the roll within ±180°.');
    return Promise.resolve();
  }
  state.tiltGiven = { off: false, pitch, roll };
  $('straighten').checked = true;
  return reopen(null);
}
$('apply-tilt').addEventListener('click', () => applyTilt(Number($('pitch').value), Number($('roll').value)));
$('download-layout').addEventListener('click', async () => {
  try {
    const json = await call('layoutJson');
    download(new Blob([json], { type: 'application/json' }), `${baseName()}.layout.json`);
  } catch (e) {
    if (!superseded(e)) showError(e.message);
  }
});

