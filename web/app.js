// The page: panorama input, the layout editor, the floor plan, the new view and the 360° viewer,
// one module each (intake.js, editor.js, camera.js, views.js) around the state they share
// (state.js). All inference runs in worker.js; this thread only draws.

import { $, busy, call, mb, params, setProgress, showError, state } from './state.js';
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
    const threads = Number(params.get('threads')) || 0; // 0: one per core
    const ready = await call('init', { models: 'models', threads });
    state.ready = ready;
    setProgress(1, `Ready: networks loaded (${mb(ready.modelBytes)})`, { done: true });
    $('threads').textContent = ready.threadsFailed
      ? `Running on one thread: the threaded build did not start (${ready.threadsFailed}).`
      : ready.isolated
        ? `Running on ${ready.threads} thread${ready.threads === 1 ? '' : 's'}.`
        : 'Running on one thread: this page is not cross-origin isolated, so its workers cannot '
          + 'share memory (its server must send Cross-Origin-Opener-Policy: same-origin and '
          + 'Cross-Origin-Embedder-Policy: require-corp).';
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
