// What every part of the page shares: the one state object, the worker and its requests (with
// the generation each belongs to), the progress bar, errors shown in the page, and the bindings on
// this thread.

import initBindings from './pkg/pnvs_wasm.js';

export const $ = (id) => document.getElementById(id);
export const params = new URLSearchParams(location.search);

// ---- Errors: every failure is shown in the page -------------------------------------------

export function showError(message) {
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
  if (data.ok) pending.resolve(data.result); else pending.reject(data.superseded ? new Superseded(data.error) : new Error(data.error));
};

/** A reply to a request made for a panorama or room that another has replaced: dropped. */
class Superseded extends Error {}
export const superseded = (e) => e instanceof Superseded;
worker.onerror = (e) => showError(`The pipeline stopped: ${e.message || 'the worker failed to start'}`);

/**
 * Sends a request for the panorama and room of `generation` (by default the one shown) and
 * resolves with its reply; rejects with `Superseded` when, by the time the reply comes, another
 * panorama or room has been shown, so no stale result or error ever reaches the page.
 */
export function call(type, args = {}, transfer = []) {
  const id = nextId++;
  const generation = args.generation ?? state.shownGeneration;
  state.inFlight++;
  return new Promise((resolve, reject) => {
    waiting.set(id, { resolve, reject });
    worker.postMessage({ id, type, ...args, generation }, transfer);
  }).finally(() => { state.inFlight--; }).then((value) => {
    if (type !== 'open' && type !== 'reopen' && type !== 'setPoints' && generation !== state.shownGeneration) {
      throw new Superseded(`${type}: the panorama or room changed`);
    }
    return value;
  });
}

// ---- Progress -------------------------------------------------------------------------

const progress = $('progress');
export function setProgress(fraction, label, { busy = false, done = false } = {}) {
  progress.classList.toggle('busy', busy);
  progress.classList.toggle('done', done);
  const percent = Math.round(100 * Math.max(0, Math.min(1, fraction)));
  progress.querySelector('.bar').style.width = `${percent}%`;
  progress.setAttribute('aria-valuenow', String(percent));
  progress.querySelector('.label').textContent = label;
}
export const mb = (bytes) => `${(bytes / 1e6).toFixed(1)} MB`;
function onProgress({ phase, loaded, total }) {
  if (phase === 'runtime') setProgress(total ? loaded / total : 0, `Downloading the runtime: ${mb(loaded)} of ${mb(total)}`);
  if (phase === 'models') setProgress(total ? loaded / total : 0, `Downloading the networks: ${mb(loaded)} of ${mb(total)}`);
  if (phase === 'encoder' && loaded < total) setProgress(0.5, 'Running the encoder and fitting the room…', { busy: true });
}

// ---- State -----------------------------------------------------------------------------

export const state = {
  info: null, // what the worker said of the open panorama
  name: '',
  layoutBytes: null, // the layout file given with the panorama, if any
  sourceBitmap: null,
  sourceBytes: null, // the file of the open panorama
  fileLayout: null, // the layout file it came with
  upright: null, // how it was made upright: { applied, pitch, roll, source, ms }
  tiltGiven: null, // the pitch and roll the person applied, for this panorama
  t: [0, 0, 0],
  preview: null, // the last preview frame
  view: null, // the last learned frame
  shown: null, // 'preview' | 'view'
  previewBusy: false,
  previewWanted: null,
  viewGeneration: 0,
  viewTimer: 0,
  // Every panorama or room the person chooses gets the next generation; requests carry the one
  // they were made for, and replies for any other are dropped (worker.js says how).
  generation: 0, // the newest chosen
  shownGeneration: 0, // the one state.info describes
  inFlight: 0, // requests the worker has not answered yet
  examplesFetched: false, // the example files are cached (they open offline)
  timings: { encoder: [], depth: [], preview: [], view: [] },
};
window.pnvs = state; // for the page's tests and benchmark

export const busy = (on) => { document.body.dataset.state = on ? 'busy' : 'ready'; };

// The bindings on this thread too, for the rules the page asks synchronously while a person drags
// (where the camera may stand); the networks stay in the worker.
export const bindings = initBindings({ module_or_path: 'pkg/pnvs_wasm_bg.wasm' });
bindings.catch((e) => showError(`Cannot load the WebAssembly module: ${e.message ?? e}`));
