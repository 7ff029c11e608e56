// The pipeline in a Web Worker: the page never blocks on the networks. Requests are
// { id, type, generation, ...args }; every reply is { id, ok, result } or
// { id, ok: false, error, superseded }, and { type: 'progress', phase, loaded, total } reports
// downloads and long steps.
//
// `generation` is the page's count of panoramas and rooms chosen: an `open` whose decoding
// finishes after a newer one was asked for is dropped (the last panorama chosen wins, whatever
// order the decodes finish in), and a request made for another panorama or room than the open one
// is answered `superseded` instead of being run on the wrong one.

import { imageSize, inspectImage } from './imagesize.js';

// A cross-origin-isolated page (served with COOP/COEP, as scripts/serve.py does) may share memory
// between workers: there the worker loads the threaded build (pkg-threads/) and runs the splat,
// the fill and the networks on a pool of workers, one per core; elsewhere the one-thread build
// (pkg/). Both give the same results bit for bit.
const ISOLATED = self.crossOriginIsolated === true;
const PKG = ISOLATED ? 'pkg-threads' : 'pkg';
let wasm = null; // the bindings module of PKG

let pipeline = null;
let panorama = null;
let source = null; // the decoded panorama the current one was opened from
let tilt = null; // the { pitch, roll } the open panorama was straightened by, if it was
let latest = 0; // the newest generation any request carried
let installed = 0; // the generation of the open panorama and room

class Superseded extends Error {}
const current = (generation) => {
  if (generation !== installed) throw new Superseded('superseded by a newer panorama or room');
};

const progress = (phase, loaded, total) => self.postMessage({ type: 'progress', phase, loaded, total });

/** Fetches same-origin files with one progress bar over all of them. */
async function fetchAll(urls, phase) {
  const responses = await Promise.all(urls.map(async (url) => {
    const response = await fetch(url);
    if (!response.ok) throw new Error(`cannot load ${url}: HTTP ${response.status}`);
    return response;
  }));
  const total = responses.reduce((sum, r) => sum + Number(r.headers.get('content-length') || 0), 0);
  let loaded = 0;
  progress(phase, 0, total);
  return Promise.all(responses.map(async (response) => {
    const reader = response.body.getReader();
    const chunks = [];
    for (;;) {
      const { done, value } = await reader.read();
      if (done) break;
      chunks.push(value);
      loaded += value.length;
      progress(phase, loaded, total);
    }
    const bytes = new Uint8Array(chunks.reduce((n, c) => n + c.length, 0));
    let at = 0;
    for (const c of chunks) { bytes.set(c, at); at += c.length; }
    return bytes;
  }));
}

/**
 * Decodes a panorama file into RGBA pixels, downscaled to the bindings' `maxOpenWidth` when
 * wider. An HDR file (which the browser cannot decode) is decoded by the bindings: its radiance
 * stays in the worker, the pixels are its tone-mapped copy.
 */
async function decode(bytes) {
  if (wasm.isHdr(bytes)) {
    const radiance = wasm.decodeRadiance(bytes);
    const hdr = { format: radiance.format, exposure: radiance.exposure, peak: radiance.peak, clamped: radiance.clamped };
    return {
      rgba: radiance.rgba(), width: radiance.width, height: radiance.height,
      originalWidth: radiance.originalWidth, originalHeight: radiance.originalHeight,
      downscaled: radiance.width !== radiance.originalWidth, radiance, hdr,
    };
  }
  // A panorama whose GPano XMP places it in part of the sphere need not be 2:1.
  const size = imageSize(bytes);
  const area = wasm.checkPlacement(bytes, size.width, size.height);
  const info = inspectImage(bytes, { maxPixels: wasm.maxPixels(), partial: area.length > 0 });
  let bitmap;
  try {
    bitmap = await createImageBitmap(new Blob([bytes], { type: info.type }), {
      colorSpaceConversion: 'none',
      premultiplyAlpha: 'none',
    });
  } catch (e) {
    throw new Error(`the browser cannot decode this ${{ 'image/png': 'PNG', 'image/jpeg': 'JPEG', 'image/webp': 'WebP' }[info.type]} file (${e.message})`);
  }
  let { width, height } = bitmap;
  const widest = wasm.maxOpenWidth();
  const downscaled = width > widest;
  if (downscaled) {
    bitmap.close();
    height = Math.max(1, Math.round((widest * height) / width));
    width = widest;
    bitmap = await createImageBitmap(new Blob([bytes], { type: info.type }), {
      colorSpaceConversion: 'none', premultiplyAlpha: 'none',
      resizeWidth: width, resizeHeight: height, resizeQuality: 'high',
    });
  }
  const canvas = new OffscreenCanvas(width, height);
  const context = canvas.getContext('2d', { colorSpace: 'srgb' });
  context.drawImage(bitmap, 0, 0);
  bitmap.close();
  const rgba = new Uint8Array(context.getImageData(0, 0, width, height).data.buffer);
  const decoded = { rgba, width, height, originalWidth: info.width, originalHeight: info.height, downscaled };
  if (!area.length) return decoded;
  // Placed in the whole sphere: the unknown rows filled for the networks, and marked.
  const placed = wasm.place(rgba, width, height, bytes, info.width, info.height);
  const out = {
    ...decoded, rgba: placed.rgba(), known: placed.known(), width: placed.width, height: placed.height,
    placed: { top: placed.top, rows: placed.rows, width: placed.width, height: placed.height },
  };
  placed.free();
  return out;
}

function describe() {
  return {
    width: panorama.width,
    height: panorama.height,
    points: Array.from(panorama.points()),
    plan: Array.from(panorama.floorPlan()),
    floorZ: panorama.floorZ,
    ceilingZ: panorama.ceilingZ,
    estimated: panorama.estimated,
    agreement: panorama.agreement,
    boundary: Array.from(panorama.boundary()),
  };
}

function frame(f, ms, full) {
  const out = {
    width: f.width, height: f.height, ms,
    rgba: f.rgba(), holes: f.holes(), layout: f.layout(), corners: Array.from(f.corners()),
    geometry: full ? f.geometry() : null, depth: full ? f.depth() : null,
    unseen: full ? f.unseen() : null,
  };
  f.free();
  const transfer = [out.rgba.buffer, out.holes.buffer, out.layout.buffer];
  if (full) transfer.push(out.geometry.buffer, out.depth.buffer, out.unseen.buffer);
  return { value: out, transfer };
}

/**
 * The source made upright as the page asks (`{ off, pitch, roll }`: off, given angles, or null
 * angles for the file's pose or the estimate). A layout file describes the panorama as it is, so
 * with one nothing is estimated.
 */
function straighten(ask = {}, layout = undefined) {
  const started = performance.now();
  const byLayout = !ask.off && layout !== undefined && ask.pitch == null;
  const u = wasm.straighten(
    source.rgba, source.width, source.height, source.file, source.originalWidth, source.originalHeight,
    Boolean(ask.off) || byLayout, ask.pitch ?? undefined, ask.roll ?? undefined,
  );
  const result = {
    rgba: u.rgba(), applied: u.applied, pitch: u.pitch, roll: u.roll, source: u.source,
    note: byLayout ? 'taken as upright, as its layout file describes it' : u.note,
    ms: performance.now() - started,
    radiance: source.radiance ? u.turned(source.radiance) : null,
    known: source.known ? u.turnedMask(source.known, source.width, source.height) : undefined,
  };
  u.free();
  return result;
}

function open(layout, cameraHeight, generation, ask) {
  progress('encoder', 0, 1);
  const turned = straighten(ask, layout);
  const started = performance.now();
  let next;
  try {
    next = pipeline.open(turned.rgba, source.width, source.height, layout, cameraHeight, turned.known);
    if (turned.radiance) next.setRadiance(turned.radiance);
  } catch (e) {
    if (next) next.free();
    throw e;
  } finally {
    if (turned.radiance) turned.radiance.free();
  }
  if (panorama) panorama.free();
  panorama = next;
  tilt = turned.applied ? { pitch: turned.pitch, roll: turned.roll } : null;
  installed = generation;
  progress('encoder', 1, 1);
  const { rgba, radiance: _, known: __, ...about } = turned;
  // The page needs the pixels only when it cannot show the file itself: turned, placed or HDR.
  const pixels = turned.applied || source.radiance || source.known ? { rgba, width: source.width, height: source.height } : null;
  return { value: { ...describe(), ms: performance.now() - started, upright: { ...about, pixels } }, transfer: pixels ? [rgba.buffer] : [] };
}

const handlers = {
  async init({ models, threads }) {
    const load = async (pkg) => {
      wasm = await import(`./${pkg}/pnvs_wasm.js`);
      const [bytes] = await fetchAll([`${pkg}/pnvs_wasm_bg.wasm`], 'runtime');
      await wasm.default({ module_or_path: bytes });
      return bytes;
    };
    // One pool thread per core (or as asked, for comparisons); this worker waits while they work.
    let pool = 1;
    let threadsFailed = null;
    let wasmBytes;
    if (ISOLATED) {
      try {
        wasmBytes = await load(PKG);
        pool = Math.max(1, Math.min(64, threads || navigator.hardwareConcurrency || 1));
        await wasm.initThreadPool(pool);
      } catch (e) {
        // A browser that isolates the page but cannot run the threaded build: one thread.
        threadsFailed = e instanceof Error ? e.message : String(e);
        pool = 1;
        wasmBytes = await load('pkg');
      }
    } else {
      wasmBytes = await load(PKG);
    }
    const files = ['model.json', 'encoder.onnx', 'depth.onnx', 'upsample.onnx', 'synth.onnx'];
    const bytes = await fetchAll(files.map((f) => `${models}/${f}`), 'models');
    const [json, encoder, depth, upsample, synth] = bytes;
    const started = performance.now();
    pipeline = new wasm.Pipeline(new TextDecoder().decode(json), encoder, depth, upsample, synth);
    return {
      value: {
        isolated: ISOLATED,
        threads: pool,
        threadsFailed,
        networkHeight: pipeline.networkHeight,
        modelBytes: bytes.reduce((n, b) => n + b.length, 0),
        wasmBytes: wasmBytes.length,
        loadMs: performance.now() - started,
      },
    };
  },
  async open({ bytes, layout, cameraHeight, generation, upright: ask }) {
    if (!pipeline) throw new Error('the networks are not loaded yet');
    const file = new Uint8Array(bytes);
    const decoded = await decode(file);
    if (generation !== latest) {
      if (decoded.radiance) decoded.radiance.free();
      throw new Superseded('a newer panorama was chosen');
    }
    const previous = source;
    // The file stays for its metadata (the camera's pose), read when the panorama is straightened.
    source = { ...decoded, file };
    try {
      const { value, transfer } = open(layout ? new Uint8Array(layout) : undefined, cameraHeight, generation, ask);
      if (previous?.radiance) previous.radiance.free();
      return {
        value: {
          ...value,
          originalWidth: decoded.originalWidth,
          originalHeight: decoded.originalHeight,
          downscaled: decoded.downscaled,
          decodedWidth: decoded.width,
          decodedHeight: decoded.height,
          hdr: decoded.hdr ?? null,
          placed: decoded.placed ?? null,
        },
        transfer,
      };
    } catch (e) {
      if (decoded.radiance) decoded.radiance.free();
      source = previous;
      throw e;
    }
  },
  async reopen({ layout, cameraHeight, generation, upright: ask }) {
    if (!source) throw new Error('no panorama is open');
    if (generation !== latest) throw new Superseded('a newer panorama was chosen');
    return open(layout ? new Uint8Array(layout) : undefined, cameraHeight, generation, ask);
  },
  async viewHdr({ t, generation, turnBack }) {
    current(generation);
    if (!panorama.hdr) throw new Error('this panorama is not HDR: download the view as PNG');
    const back = turnBack && tilt ? tilt : {};
    const bytes = panorama.viewHdr(t[0], t[1], t[2], back.pitch, back.roll);
    const extension = panorama.hdrExtension;
    const mime = extension === 'exr' ? 'image/x-exr' : 'image/vnd.radiance';
    return { value: { bytes, extension, mime }, transfer: [bytes.buffer] };
  },
  async turnBack({ rgba, width, height, generation }) {
    // A view of the straightened panorama, turned back as the file was taken.
    current(generation);
    if (!tilt) return { value: { rgba: new Uint8Array(rgba) } };
    const turned = wasm.turnBack(new Uint8Array(rgba), width, height, tilt.pitch, tilt.roll);
    return { value: { rgba: turned }, transfer: [turned.buffer] };
  },
  async setPoints({ points, generation, base }) {
    // The room changed: only the depth network runs again, over the new room's layout depth.
    current(base);
    const started = performance.now();
    panorama.setPoints(new Float64Array(points));
    installed = generation;
    return { value: { ...describe(), depthMs: performance.now() - started } };
  },
  async layoutJson({ generation }) {
    current(generation);
    return { value: panorama.layoutJson() };
  },
  async mesh({ rows, edge, strong, generation }) {
    current(generation);
    const mesh = panorama.mesh(rows, edge, strong);
    const value = { positions: mesh.positions(), uvs: mesh.uvs(), indices: mesh.indices(), cut: mesh.cut, rows };
    mesh.free();
    return { value, transfer: [value.positions.buffer, value.uvs.buffer, value.indices.buffer] };
  },
  async geometry({ t, temperature, generation }) {
    current(generation);
    const rgba = panorama.geometry(t[0], t[1], t[2], temperature);
    return { value: { rgba, width: panorama.width, height: panorama.height }, transfer: [rgba.buffer] };
  },
  async stereo({ ipd, generation }) {
    current(generation);
    const started = performance.now();
    const rgba = panorama.stereo(ipd);
    return { value: { rgba, width: panorama.width, height: 2 * panorama.height, ms: performance.now() - started }, transfer: [rgba.buffer] };
  },
  async preview({ t, generation }) {
    current(generation);
    const started = performance.now();
    const f = panorama.preview(t[0], t[1], t[2]);
    return frame(f, performance.now() - started, false);
  },
  async view({ t, generation }) {
    current(generation);
    const started = performance.now();
    const f = panorama.view(t[0], t[1], t[2]);
    return frame(f, performance.now() - started, true);
  },
};

self.onmessage = async (event) => {
  const { id, type, generation } = event.data;
  if (generation > latest) latest = generation;
  try {
    const handler = handlers[type];
    if (!handler) throw new Error(`unknown request ${type}`);
    const { value, transfer = [] } = await handler(event.data);
    self.postMessage({ id, ok: true, result: value }, transfer);
  } catch (e) {
    self.postMessage({ id, ok: false, error: e instanceof Error ? e.message : String(e), superseded: e instanceof Superseded });
  }
};
