// Walking inside the panorama: the source drawn as a mesh over its depth, on the GPU, from
// wherever the camera is, every frame (three.js over WebGL 2).
//
// The mesh (made by the core, pnvs_core::mesh, through the bindings) has one vertex per pixel
// centre of a MESH_ROWS × 2·MESH_ROWS grid (plus the poles and the seam column again, so the
// texture wraps), at the distance the composite splats, with the source at full resolution as
// its texture. A triangle across which the depth, relative to the room's layout depth, jumps by
// more than STRONG_EDGE is not drawn, nor one that jumps by more than EDGE where it continues such
// a jump (hysteresis, pnvs_core::mesh::Cut): across an object's silhouette the mesh would
// otherwise stretch the object onto the wall behind it. (Steps of EDGE to STRONG_EDGE alone are
// kept: the stretch they make is small, and the estimated depth has such steps on the panels of
// a wardrobe, in a mirror's reflection, on the front of a chest of drawers, which cut would tear
// them into fragments with the background showing between them.) What shows through the cuts
// is the background: the filled view of the room made nearest the camera (the push–pull preview
// of each position, the learned view where the camera rested) on a sphere at infinity around it.
//
// When the camera rests, the page asks the worker for the learned view at that position; it
// fades in over the mesh (`showLearned`) and fades out as soon as the camera moves again.
//
// Frames: the panorama's camera frame is X right, Y forward, Z up (docs/architecture.md);
// three.js's is X right, Y up, −Z forward, so a point (x, y, z) is drawn at (x, z, −y).

import * as THREE from './vendor/three/three.module.js';

/** Rows of the mesh grid (columns are twice as many). */
export const MESH_ROWS = 256;
/** Rows of the finer mesh the page takes where the coarse one draws fast enough (`FAST_MS`). */
export const FINE_MESH_ROWS = 512;
/** The coarse mesh's frame time, ms, below which the four times finer one keeps 60 frames/s. */
export const FAST_MS = 4;
/** Relative jump of depth over layout depth within a triangle that cuts it where it continues a
 * jump over STRONG_EDGE. */
export const EDGE = 0.1;
/** Relative jump of depth over layout depth within a triangle that cuts it wherever it is. */
export const STRONG_EDGE = 0.5;
/** How long the learned view takes to fade in or out, ms. */
const FADE_MS = 250;
/** Walking speed, metres per second, and turning speed of the arrow keys, radians per second. */
const SPEED = 1.0;
const TURN = 1.5;

// A sphere at infinity textured by an equirectangular panorama: the direction of each fragment
// from the camera is turned into longitude and latitude, as the panorama's pixels are defined.
const SKY_VERTEX = `
out vec3 direction;
void main() {
  direction = position;
  vec4 p = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
  gl_Position = p.xyww; // on the far plane
}`;
const SKY_FRAGMENT = `
precision highp float;
in vec3 direction;
out vec4 colour;
uniform sampler2D panorama;
uniform float opacity;
const float PI = 3.14159265358979;
void main() {
  vec3 d = normalize(direction);
  // three.js (x, y, z) is the panorama's (x, -z, y).
  float lon = atan(d.x, -d.z);
  float lat = asin(clamp(d.y, -1.0, 1.0));
  vec2 uv = vec2(lon / (2.0 * PI) + 0.5, 0.5 - lat / PI);
  colour = vec4(texture(panorama, uv).rgb, opacity);
}`;

function skyMaterial(opacity) {
  return new THREE.ShaderMaterial({
    glslVersion: THREE.GLSL3,
    vertexShader: SKY_VERTEX,
    fragmentShader: SKY_FRAGMENT,
    uniforms: { panorama: { value: null }, opacity: { value: opacity } },
    side: THREE.BackSide,
    depthWrite: false,
    depthTest: false,
    transparent: opacity < 1,
  });
}

/** A texture of an equirectangular image whose rows run top to bottom, wrapping in longitude. */
function panoramaTexture(image) {
  const texture = image instanceof ImageData
    ? new THREE.DataTexture(image.data, image.width, image.height, THREE.RGBAFormat)
    : new THREE.Texture(image);
  texture.flipY = false;
  texture.wrapS = THREE.RepeatWrapping;
  texture.wrapT = THREE.ClampToEdgeWrapping;
  texture.colorSpace = THREE.NoColorSpace; // shown as stored, like the other views of the page
  texture.minFilter = THREE.LinearMipmapLinearFilter;
  texture.magFilter = THREE.LinearFilter;
  texture.generateMipmaps = true;
  texture.needsUpdate = true;
  return texture;
}

export class WalkViewer {
  /**
   * `plan` is the page's floor plan (its `t`, `allowed` and `move` are the camera's position and
   * the core's clearance rule); `status(text)` reports what the viewer shows.
   */
  constructor(canvas, { plan, status = () => {} }) {
    this.canvas = canvas;
    this.plan = plan;
    this.status = status;
    const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.outputColorSpace = THREE.LinearSRGBColorSpace; // no conversion: the page's colours
    renderer.autoClear = true;
    renderer.setClearColor(0x141419, 1);
    this.renderer = renderer;
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(75, 1, 0.05, 100);
    this.camera.rotation.order = 'YXZ';
    // The camera hangs under a rig, which is the identity except in VR (xr.js), where it places
    // the headset's space at the walk's pose.
    this.rig = new THREE.Group();
    this.rig.matrixAutoUpdate = false;
    this.rig.add(this.camera);
    this.xr = false;
    this.sky = new THREE.Mesh(new THREE.SphereGeometry(50, 64, 32), skyMaterial(1));
    this.sky.renderOrder = 0;
    this.sky.frustumCulled = false;
    this.sky.visible = false;
    this.learned = new THREE.Mesh(new THREE.SphereGeometry(50, 64, 32), skyMaterial(0));
    this.learned.renderOrder = 2;
    this.learned.frustumCulled = false;
    this.learned.visible = false;
    this.scene.add(this.sky, this.learned, this.rig);
    this.mesh = null;
    this.yaw = 0;
    this.pitch = 0;
    this.fade = { from: 0, to: 0, start: 0 };
    this.learnedAt = null;
    this.keys = new Set();
    this.buttons = new Set();
    this.last = 0;
    this.resting = true;
    this.running = false;
    /** Called when a source is shown (the page enables what needs one). */
    this.onSource = () => {};
    this.bind();
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  /** Shows a new source: its image (ImageBitmap or canvas) and its mesh, as the bindings make
   * it (`Panorama.mesh`: positions in the panorama's frame, texture coordinates, the triangles
   * kept) with `rows` rows. */
  setSource(image, { positions, uvs, indices, cut }, rows) {
    if (this.mesh) {
      this.scene.remove(this.mesh);
      this.mesh.geometry.dispose();
      this.mesh.material.map.dispose();
      this.mesh.material.dispose();
    }
    const started = performance.now();
    // The texture at most as wide as the GPU takes and as the pipeline opens (4096).
    const widest = Math.min(4096, this.renderer.capabilities.maxTextureSize);
    if (image.width > widest) {
      const scaled = new OffscreenCanvas(widest, widest / 2);
      scaled.getContext('2d').drawImage(image, 0, 0, widest, widest / 2);
      image = scaled;
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    geometry.setAttribute('uv', new THREE.BufferAttribute(uvs, 2));
    geometry.setIndex(new THREE.BufferAttribute(indices, 1));
    const map = panoramaTexture(image);
    const material = new THREE.MeshBasicMaterial({ map, side: THREE.DoubleSide });
    this.mesh = new THREE.Mesh(geometry, material);
    // The panorama's (x, y, z) drawn at three.js's (x, z, −y).
    this.mesh.rotation.x = -Math.PI / 2;
    this.mesh.renderOrder = 1;
    this.mesh.frustumCulled = false;
    this.scene.add(this.mesh);
    this.meshInfo = { triangles: indices.length / 3, cut, ms: performance.now() - started };
    this.hideLearned(true);
    this.sky.visible = false;
    this.backgroundAt = null;
    this.onSource();
    this.status(`mesh of ${rows}×${2 * rows} vertices, ${this.meshInfo.triangles} triangles (${cut} cut at depth edges)`);
    this.draw();
  }

  /** The background behind the mesh's cuts: a filled panorama (ImageData) of the room made at
   * `t` (a push–pull preview or a learned view); it replaces the one shown when it was made
   * at least as near the camera as that one. */
  setBackground(image, t) {
    const near = (p) => Math.hypot(...p.map((v, i) => v - this.plan.t[i]));
    if (this.backgroundAt && near(t) > near(this.backgroundAt) + 1e-9) return;
    this.backgroundAt = t.slice();
    const material = this.sky.material;
    material.uniforms.panorama.value?.dispose();
    material.uniforms.panorama.value = panoramaTexture(image);
    this.sky.visible = true;
    this.draw();
  }

  /** Fades in the learned view (ImageData) made at `t`, if the camera is still there. */
  showLearned(image, t) {
    if (!this.plan.t.every((v, i) => Math.abs(v - t[i]) < 1e-6)) return;
    const material = this.learned.material;
    material.uniforms.panorama.value?.dispose();
    material.uniforms.panorama.value = panoramaTexture(image);
    this.learnedAt = t.slice();
    this.startFade(1);
  }

  hideLearned(now = false) {
    if (now) {
      this.fade = { from: 0, to: 0, start: 0 };
      this.learned.visible = false;
      this.learned.material.uniforms.opacity.value = 0;
    } else if (this.fade.to !== 0) {
      this.startFade(0);
    }
    this.learnedAt = null;
  }

  startFade(to) {
    const now = performance.now();
    this.fade = { from: this.opacity(now), to, start: now };
    this.learned.visible = true;
    this.animate();
  }

  opacity(now) {
    const { from, to, start } = this.fade;
    const k = Math.min(1, (now - start) / FADE_MS);
    return from + (to - from) * k;
  }

  /** The camera's position moved by the floor plan or the fields: follow it. */
  follow(t) {
    if (this.learnedAt && !t.every((v, i) => Math.abs(v - this.learnedAt[i]) < 1e-6)) this.hideLearned();
    this.draw();
  }

  draw() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame((now) => {
      this.pending = false;
      this.render(now);
    });
  }

  place(camera, t) {
    camera.position.set(t[0], t[2], -t[1]);
  }

  render(now = performance.now()) {
    if (this.xr) return; // the headset's frames draw the scene (xr.js)
    const canvas = this.canvas;
    const w = Math.max(1, canvas.clientWidth);
    const h = Math.max(1, canvas.clientHeight);
    const size = this.renderer.getSize(new THREE.Vector2());
    if (size.x !== w || size.y !== h) this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.camera.rotation.set(this.pitch, -this.yaw, 0);
    this.place(this.camera, this.plan.t);
    // The spheres stay centred on the camera: they are at infinity.
    this.sky.position.copy(this.camera.position);
    this.learned.position.copy(this.camera.position);
    const opacity = this.opacity(now);
    this.learned.material.uniforms.opacity.value = opacity;
    this.learned.visible = opacity > 0;
    this.renderer.render(this.scene, this.camera);
  }

  /** Renders the mesh alone at `t` as a `width × width/2` equirectangular panorama (RGBA, alpha 0
   * where no triangle covers the pixel): what the tests compare with the core's splat. */
  renderEquirect(t, width) {
    const faces = new THREE.WebGLCubeRenderTarget(width / 2, { generateMipmaps: false });
    const cube = new THREE.CubeCamera(0.05, 100, faces);
    this.place(cube, t);
    const visible = [this.sky.visible, this.learned.visible];
    this.sky.visible = false;
    this.learned.visible = false;
    const clear = this.renderer.getClearAlpha();
    this.renderer.setClearColor(0x000000, 0);
    cube.update(this.renderer, this.scene);
    [this.sky.visible, this.learned.visible] = visible;
    const target = new THREE.WebGLRenderTarget(width, width / 2);
    const quad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), new THREE.ShaderMaterial({
      glslVersion: THREE.GLSL3,
      uniforms: { faces: { value: faces.texture } },
      vertexShader: 'out vec2 p; void main() { p = position.xy; gl_Position = vec4(position.xy, 0.0, 1.0); }',
      fragmentShader: `precision highp float;
        in vec2 p; out vec4 colour; uniform samplerCube faces;
        const float PI = 3.14159265358979;
        void main() {
          float lon = p.x * PI;            // u = (p.x + 1) / 2
          float lat = p.y * PI / 2.0;      // v = (1 - p.y) / 2, read back top row first
          vec3 d = vec3(cos(lat) * sin(lon), sin(lat), -cos(lat) * cos(lon));
          colour = texture(faces, d);
        }`,
      depthTest: false,
    }));
    const scene = new THREE.Scene();
    scene.add(quad);
    this.renderer.setRenderTarget(target);
    this.renderer.render(scene, new THREE.Camera());
    const pixels = new Uint8Array(width * (width / 2) * 4);
    this.renderer.readRenderTargetPixels(target, 0, 0, width, width / 2, pixels);
    this.renderer.setRenderTarget(null);
    this.renderer.setClearColor(0x141419, clear);
    faces.dispose();
    target.dispose();
    quad.geometry.dispose();
    quad.material.dispose();
    // Render targets are read bottom row first: flip to the panorama's row order.
    const rowBytes = width * 4;
    const out = new Uint8Array(pixels.length);
    for (let j = 0; j < width / 2; j++) out.set(pixels.subarray((width / 2 - 1 - j) * rowBytes, (width / 2 - j) * rowBytes), j * rowBytes);
    this.draw();
    return out;
  }

  /** Milliseconds per frame of the walk view as it is, over `count` frames drawn back to back,
   * each waited for by reading a pixel back (`finish` does not wait in every browser). */
  frameTime(count = 5) {
    const gl = this.renderer.getContext();
    const pixel = new Uint8Array(4);
    const drawn = () => {
      this.render();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    };
    drawn();
    const started = performance.now();
    for (let k = 0; k < count; k++) drawn();
    return (performance.now() - started) / count;
  }

  /** The pose a path records: where the camera is and where it looks. */
  pose() {
    return { t: this.plan.t.slice(), yaw: this.yaw, pitch: this.pitch };
  }

  /** Renders the mesh over the background from `pose` as a `width × height` perspective frame
   * with the viewer's field of view; RGBA bytes, top row first (a video frame). */
  /**
   * Renders `pose` at `width × height` into RGBA bytes, top row first: the mesh over its
   * background, or with `learned` (ImageData of the learned view made at the pose's position)
   * that panorama alone, seen from its own centre.
   */
  renderView({ t, yaw, pitch }, width, height, learned = null) {
    if (!this.target || this.target.width !== width || this.target.height !== height) {
      this.target?.dispose();
      this.target = new THREE.WebGLRenderTarget(width, height);
      this.frameBytes = new Uint8Array(width * height * 4);
      this.flipped = new Uint8Array(width * height * 4);
    }
    const camera = new THREE.PerspectiveCamera(this.camera.fov, width / height, 0.05, 100);
    camera.rotation.order = 'YXZ';
    camera.rotation.set(pitch, -yaw, 0);
    this.place(camera, t);
    const shown = [this.learned.visible, this.sky.visible, this.mesh.visible];
    const uniforms = this.learned.material.uniforms;
    const before = [uniforms.panorama.value, uniforms.opacity.value];
    this.sky.position.copy(camera.position);
    if (learned) {
      uniforms.panorama.value = panoramaTexture(learned);
      uniforms.opacity.value = 1;
      this.learned.position.copy(camera.position);
      [this.learned.visible, this.sky.visible, this.mesh.visible] = [true, false, false];
    } else {
      this.learned.visible = false;
    }
    this.renderer.setRenderTarget(this.target);
    this.renderer.render(this.scene, camera);
    this.renderer.readRenderTargetPixels(this.target, 0, 0, width, height, this.frameBytes);
    this.renderer.setRenderTarget(null);
    if (learned) uniforms.panorama.value.dispose();
    [uniforms.panorama.value, uniforms.opacity.value] = before;
    [this.learned.visible, this.sky.visible, this.mesh.visible] = shown;
    const row = width * 4;
    for (let j = 0; j < height; j++) this.flipped.set(this.frameBytes.subarray((height - 1 - j) * row, (height - j) * row), j * row);
    for (let k = 3; k < this.flipped.length; k += 4) this.flipped[k] = 255;
    return this.flipped;
  }

  /** Shows `pose` in the viewer (and moves the floor plan's camera there). */
  show({ t, yaw, pitch }) {
    this.yaw = yaw;
    this.pitch = pitch;
    this.plan.move(t, false);
    this.draw();
  }

  // ---- Moving ----------------------------------------------------------------------------

  /** One step of `dt` seconds of whatever keys and buttons are held; returns whether it moved. */
  step(dt) {
    const held = (k) => this.keys.has(k) || this.buttons.has(k);
    const forward = (held('forward') ? 1 : 0) - (held('back') ? 1 : 0);
    const right = (held('right') ? 1 : 0) - (held('left') ? 1 : 0);
    const up = (held('up') ? 1 : 0) - (held('down') ? 1 : 0);
    const turn = (held('turnRight') ? 1 : 0) - (held('turnLeft') ? 1 : 0);
    if (turn) this.yaw = wrapAngle(this.yaw + turn * TURN * dt);
    if (!forward && !right && !up) return turn !== 0;
    const s = Math.sin(this.yaw);
    const c = Math.cos(this.yaw);
    const d = SPEED * dt;
    // Along the floor, relative to where one looks (yaw 0 looks along +Y, yaw π/2 along +X).
    const dx = d * (forward * s + right * c);
    const dy = d * (forward * c - right * s);
    const dz = d * up;
    this.moveBy(dx, dy, dz);
    return true;
  }

  /** Moves the camera by (dx, dy, dz) m; where a wall is in the way, slides along it: the move
   * turned by the smallest angle (steps of 15°, shortened to its projection) that the core's
   * clearance rule allows, so a wall at any angle is followed, not stopped at. */
  moveBy(dx, dy, dz) {
    const [x, y, z] = this.plan.t;
    const tries = [];
    for (const degrees of [0, 15, -15, 30, -30, 45, -45, 60, -60, 75, -75]) {
      const a = (degrees * Math.PI) / 180;
      const c = Math.cos(a);
      const s = Math.sin(a);
      tries.push([x + (dx * c - dy * s) * c, y + (dx * s + dy * c) * c, z + dz]);
    }
    tries.push([x, y, z + dz]);
    const next = tries.find((t) => this.plan.allowed(t));
    if (next) this.plan.move(next, false);
  }

  animate() {
    if (this.running) return;
    this.running = true;
    this.last = performance.now();
    const tick = (now) => {
      // Real time even at a low frame rate; a long pause (a hidden tab) is not one long step.
      // (A frame's timestamp is when it began, which may be before `animate` was called.)
      const dt = Math.max(0, Math.min(0.25, (now - this.last) / 1000));
      this.last = now;
      const moved = this.step(dt);
      if (moved) {
        this.resting = false;
        this.restAt = now;
        this.hideLearned();
      } else if (!this.resting) {
        // At rest: the plan's final move asks for the learned view there (after its 150 ms).
        this.resting = true;
        this.plan.move(this.plan.t, true);
      }
      this.render(now);
      const fading = now - this.fade.start < FADE_MS;
      if (moved || fading || !this.resting || this.keys.size || this.buttons.size) requestAnimationFrame(tick);
      else this.running = false;
    };
    requestAnimationFrame(tick);
  }

  bind() {
    const canvas = this.canvas;
    const keyActions = {
      w: 'forward', W: 'forward', ArrowUp: 'forward',
      s: 'back', S: 'back', ArrowDown: 'back',
      a: 'left', A: 'left',
      d: 'right', D: 'right',
      ArrowLeft: 'turnLeft', ArrowRight: 'turnRight',
      q: 'down', Q: 'down', PageDown: 'down',
      e: 'up', E: 'up', PageUp: 'up',
    };
    canvas.addEventListener('keydown', (e) => {
      const action = keyActions[e.key];
      if (!action) return;
      e.preventDefault();
      this.keys.add(action);
      this.animate();
    });
    canvas.addEventListener('keyup', (e) => {
      const action = keyActions[e.key];
      if (action) this.keys.delete(action);
    });
    canvas.addEventListener('blur', () => this.keys.clear());
    let drag = null;
    canvas.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY };
      canvas.setPointerCapture(e.pointerId);
      canvas.focus();
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const perPixel = ((this.camera.fov * Math.PI) / 180) / canvas.clientHeight;
      this.yaw = wrapAngle(this.yaw - (e.clientX - drag.x) * perPixel);
      this.pitch = Math.max(-1.55, Math.min(1.55, this.pitch + (e.clientY - drag.y) * perPixel));
      drag = { x: e.clientX, y: e.clientY };
      this.draw();
    });
    const end = () => { drag = null; };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.camera.fov = Math.max(30, Math.min(110, this.camera.fov * Math.exp(e.deltaY * 0.001)));
      this.draw();
    }, { passive: false });
  }

  /** On-screen buttons (for touch): each `[data-walk]` element holds its action while pressed. */
  bindButtons(root) {
    for (const button of root.querySelectorAll('[data-walk]')) {
      const action = button.dataset.walk;
      const press = (e) => { e.preventDefault(); this.buttons.add(action); this.animate(); };
      const release = () => this.buttons.delete(action);
      button.addEventListener('pointerdown', press);
      button.addEventListener('pointerup', release);
      button.addEventListener('pointerleave', release);
      button.addEventListener('pointercancel', release);
    }
  }
}

function wrapAngle(a) {
  return ((a + 3 * Math.PI) % (2 * Math.PI)) - Math.PI;
}
