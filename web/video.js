// A fly-through video of the walk: a path of keyframes (or a preset), sampled smoothly at 30
// frames a second, each frame drawn by the walk viewer's mesh, encoded in the page to MP4 (H.264)
// with WebCodecs' VideoEncoder and muxed by mediabunny (npm, served from the page's origin);
// where WebCodecs is missing, WebM through MediaRecorder.

import { samplePath as bindingsSamplePath } from './pkg/pnvs_wasm.js';
import { BufferTarget, EncodedPacket, EncodedVideoPacketSource, Mp4OutputFormat, Output } from './vendor/mediabunny/mediabunny.min.js';

export const FPS = 30;
/** Walking speed along a path of keyframes, metres per second. */
export const PATH_SPEED = 0.5;

/**
 * A keyframe is `{ t: [x, y, z], yaw, pitch }` (metres, radians). The poses of every frame, the
 * last keyframe included, sampled by the bindings (`samplePath`, the sampling `pnvs render-path`
 * does): Catmull–Rom through the positions and the angles, the yaw the short way round, each
 * segment as long in time as it is in space at `speed` (a segment that only turns takes a
 * second); `closed` joins the last keyframe to the first.
 */
export function samplePath(keys, { fps = FPS, speed = PATH_SPEED, closed = false } = {}) {
  const poses = bindingsSamplePath(flatKeys(keys), closed, fps, speed);
  const frames = [];
  for (let k = 0; k < poses.length; k += 5) {
    frames.push({ t: [poses[k], poses[k + 1], poses[k + 2]], yaw: poses[k + 3], pitch: poses[k + 4] });
  }
  return frames;
}

/** Keyframes as the bindings take them: `x, y, z, yaw, pitch` each. */
export const flatKeys = (keys) => new Float64Array(keys.flatMap((k) => [...k.t, k.yaw, k.pitch]));

/** The presets from a pose: forward 1 m where one looks and back, or a 0.5 m circle. */
export function preset(name, { t, yaw, pitch }) {
  const s = Math.sin(yaw);
  const c = Math.cos(yaw);
  if (name === 'forward') {
    const ahead = [t[0] + s, t[1] + c, t[2]];
    return { keys: [{ t, yaw, pitch }, { t: ahead, yaw, pitch }, { t, yaw, pitch }], closed: false };
  }
  if (name === 'circle') {
    // Eight keyframes on a circle of 0.5 m through the camera, looking the same way throughout.
    const centre = [t[0] + 0.5 * c, t[1] - 0.5 * s];
    const keys = [];
    for (let k = 0; k < 8; k++) {
      const a = Math.PI + yaw + (k * Math.PI) / 4;
      keys.push({ t: [centre[0] + 0.5 * Math.cos(-a), centre[1] + 0.5 * Math.sin(-a), t[2]], yaw, pitch });
    }
    return { keys, closed: true };
  }
  throw new Error(`unknown preset ${name}`);
}

/**
 * Renders `frames` (poses) with `render(pose) → RGBA bytes, top row first` (or a promise of
 * them) at `width × height` and encodes them to an MP4 (H.264) Blob. `progress(done, total)` after each frame; `signal`
 * (an AbortSignal) cancels.
 */
export async function encodeMp4(frames, render, { width, height, fps = FPS, progress = () => {}, signal } = {}) {
  const config = { codec: 'avc1.640028', width, height, bitrate: width * height * fps * 0.15, framerate: fps, avc: { format: 'avc' } };
  const support = await VideoEncoder.isConfigSupported(config);
  if (!support.supported) throw new Error(`this browser cannot encode H.264 at ${width}×${height}`);
  const output = new Output({ format: new Mp4OutputFormat({ fastStart: 'in-memory' }), target: new BufferTarget() });
  const source = new EncodedVideoPacketSource('avc');
  output.addVideoTrack(source, { frameRate: fps });
  await output.start();
  let failure = null;
  let writing = Promise.resolve();
  const encoder = new VideoEncoder({
    output: (chunk, meta) => {
      writing = writing.then(() => source.add(EncodedPacket.fromEncodedChunk(chunk), meta)).catch((e) => { failure ??= e; });
    },
    error: (e) => { failure ??= e; },
  });
  encoder.configure(config);
  const micros = 1e6 / fps;
  try {
    for (let k = 0; k < frames.length; k++) {
      if (signal?.aborted) throw new DOMException('the video was cancelled', 'AbortError');
      if (failure) throw failure;
      const rgba = await render(frames[k]);
      const frame = new VideoFrame(rgba, { format: 'RGBA', codedWidth: width, codedHeight: height, timestamp: Math.round(k * micros), duration: Math.round(micros) });
      encoder.encode(frame, { keyFrame: k % (2 * fps) === 0 });
      frame.close();
      // Keep the encoder's queue short, and let the page draw its progress.
      while (encoder.encodeQueueSize > 4) await new Promise((r) => setTimeout(r, 0));
      progress(k + 1, frames.length);
      await new Promise((r) => setTimeout(r, 0));
    }
    await encoder.flush();
    await writing;
    if (failure) throw failure;
    await output.finalize();
  } catch (e) {
    if (encoder.state !== 'closed') encoder.close();
    await output.cancel().catch(() => {});
    throw e;
  }
  encoder.close();
  return new Blob([output.target.buffer], { type: 'video/mp4' });
}

/** The same as `encodeMp4` through MediaRecorder (WebM), for browsers without WebCodecs: the
 * frames are drawn on a canvas whose stream is recorded, one frame per `1 / fps` s. */
export async function encodeWebm(frames, render, { width, height, fps = FPS, progress = () => {}, signal } = {}) {
  const canvas = document.createElement('canvas');
  canvas.width = width;
  canvas.height = height;
  const g = canvas.getContext('2d');
  const stream = canvas.captureStream(0);
  const [track] = stream.getVideoTracks();
  const recorder = new MediaRecorder(stream, { mimeType: 'video/webm', videoBitsPerSecond: width * height * fps * 0.15 });
  const chunks = [];
  recorder.ondataavailable = (e) => chunks.push(e.data);
  const stopped = new Promise((r) => { recorder.onstop = r; });
  recorder.start();
  for (let k = 0; k < frames.length; k++) {
    if (signal?.aborted) { recorder.stop(); throw new DOMException('the video was cancelled', 'AbortError'); }
    g.putImageData(new ImageData(new Uint8ClampedArray((await render(frames[k])).buffer), width, height), 0, 0);
    track.requestFrame();
    progress(k + 1, frames.length);
    await new Promise((r) => setTimeout(r, 1000 / fps));
  }
  recorder.stop();
  await stopped;
  return new Blob(chunks, { type: 'video/webm' });
}
