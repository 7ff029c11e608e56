// The page: panorama input, the layout editor, the floor plan, the new view and the 360° viewer,
// one module each (intake.js, editor.js, camera.js, views.js) around the state they share
// (state.js). All inference runs in worker.js; this thread only draws.

import { $, busy, call, mb, setProgress, showError, state } from './state.js';
import { examples, fetchBytes, loadExamples } from './intake.js';
import { plan, refreshMesh, walk } from './camera.js';
import { stereoPng, viewer } from './views.js';
import * as fly from './fly.js';

state.ui = { plan, viewer, walk, fly, stereoPng, refreshMesh, call };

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
    // The examples' files, so they open offline too; `examplesFetched` says when they are in.
    const files = examples.flatMap((ex) => [ex.image, ex.layout]).filter(Boolean);
    Promise.allSettled(files.map((url) => fetchBytes(url))).then(() => { state.examplesFetched = true; });
  } catch (e) {
    showError(`The page cannot start: ${e.message}`);
    setProgress(0, 'Failed to start');
  } finally {
    busy(false);
  }
}
start();
