// A 360° look-around viewer for equirectangular panoramas (WebGL 2).
//
// Every screen pixel's ray is turned into longitude/latitude in the fragment shader and looked up
// in the panorama, so there is no sphere mesh and no distortion at the poles. Panoramas wider or
// higher than the GPU's MAX_TEXTURE_SIZE are split into tiles, each its own texture, drawn in one
// pass per tile (pixels outside a tile are discarded): a 8192 × 4096 photo stays sharp on a GPU
// whose limit is 4096. Mipmaps are sampled at an explicit level of detail computed from the zoom,
// so the seam (where longitude wraps) shows no line of the coarsest level.

const VERTEX = `#version 300 es
in vec2 position;
out vec2 ndc;
void main() { ndc = position; gl_Position = vec4(position, 0.0, 1.0); }`;

const FRAGMENT = `#version 300 es
precision highp float;
in vec2 ndc;
out vec4 colour;
uniform sampler2D tile;
uniform vec4 bounds;     // u0, v0, u1, v1 of the tile in the panorama, [0, 1]
uniform vec2 view;       // yaw, pitch (radians)
uniform float tanHalf;   // tan(vertical fov / 2)
uniform float aspect;
uniform float lod;
const float PI = 3.14159265358979;
void main() {
  float cy = cos(view.x), sy = sin(view.x), cp = cos(view.y), sp = sin(view.y);
  // Camera frame of the panorama: X right, Y forward, Z up; longitude 0 looks along +Y.
  vec3 forward = vec3(sy * cp, cy * cp, sp);
  vec3 right = vec3(cy, -sy, 0.0);
  vec3 up = cross(right, forward);
  vec3 d = forward + right * (ndc.x * tanHalf * aspect) + up * (ndc.y * tanHalf);
  float lon = atan(d.x, d.y);
  float lat = atan(d.z, length(d.xy));
  vec2 uv = vec2(lon / (2.0 * PI) + 0.5, 0.5 - lat / PI);
  if (uv.x < bounds.x || uv.x > bounds.z || uv.y < bounds.y || uv.y > bounds.w) discard;
  vec2 local = (uv - bounds.xy) / (bounds.zw - bounds.xy);
  colour = textureLod(tile, local, lod);
}`;

function compile(gl, type, source) {
  const shader = gl.createShader(type);
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
  if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) {
    throw new Error(`the 360° viewer's shader does not compile: ${gl.getShaderInfoLog(shader)}`);
  }
  return shader;
}

export class PanoViewer {
  /** Field-of-view limits, degrees (vertical). */
  static MIN_FOV = 30;
  static MAX_FOV = 110;

  constructor(canvas, { maxTexture = Infinity, status = () => {} } = {}) {
    this.canvas = canvas;
    this.status = status;
    const gl = canvas.getContext('webgl2', { antialias: false, preserveDrawingBuffer: true });
    if (!gl) throw new Error('this browser has no WebGL 2: the 360° viewer cannot run');
    this.gl = gl;
    this.maxTexture = Math.min(gl.getParameter(gl.MAX_TEXTURE_SIZE), maxTexture);
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) {
      throw new Error(`the 360° viewer's shaders do not link: ${gl.getProgramInfoLog(program)}`);
    }
    this.program = program;
    this.uniforms = Object.fromEntries(
      ['tile', 'bounds', 'view', 'tanHalf', 'aspect', 'lod'].map((n) => [n, gl.getUniformLocation(program, n)]),
    );
    const buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 1, -1, -1, 1, 1, 1]), gl.STATIC_DRAW);
    const location = gl.getAttribLocation(program, 'position');
    gl.enableVertexAttribArray(location);
    gl.vertexAttribPointer(location, 2, gl.FLOAT, false, 0, 0);
    this.tiles = [];
    this.yaw = 0;
    this.pitch = 0;
    this.fov = 90;
    this.width = 0;
    this.bind();
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  /** Shows a panorama (an ImageBitmap, canvas or ImageData), split into tiles as the GPU needs. */
  setImage(image) {
    const gl = this.gl;
    for (const t of this.tiles) gl.deleteTexture(t.texture);
    this.tiles = [];
    const { width, height } = image;
    const columns = Math.ceil(width / this.maxTexture);
    const rows = Math.ceil(height / this.maxTexture);
    const tileW = Math.ceil(width / columns);
    const tileH = Math.ceil(height / rows);
    let source = image;
    if (image instanceof ImageData) {
      source = new OffscreenCanvas(width, height);
      source.getContext('2d').putImageData(image, 0, 0);
    }
    const scratch = new OffscreenCanvas(tileW, tileH);
    const context = scratch.getContext('2d');
    for (let r = 0; r < rows; r++) {
      for (let c = 0; c < columns; c++) {
        const x = c * tileW;
        const y = r * tileH;
        const w = Math.min(tileW, width - x);
        const h = Math.min(tileH, height - y);
        scratch.width = w;
        scratch.height = h;
        context.drawImage(source, x, y, w, h, 0, 0, w, h);
        const texture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, texture);
        gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, scratch);
        gl.generateMipmap(gl.TEXTURE_2D);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
        this.tiles.push({ texture, bounds: [x / width, y / height, (x + w) / width, (y + h) / height] });
      }
    }
    this.width = width;
    this.status(
      this.tiles.length > 1
        ? `${width}×${height} shown as ${columns}×${rows} textures (this GPU's limit is ${this.maxTexture} px)`
        : `${width}×${height}`,
    );
    this.draw();
  }

  /** Turns the view by (yaw, pitch) radians; zooms by a factor of the field of view. */
  turn(dYaw, dPitch) {
    this.yaw = (this.yaw + dYaw + 3 * Math.PI) % (2 * Math.PI) - Math.PI;
    this.pitch = Math.max(-Math.PI / 2 + 0.01, Math.min(Math.PI / 2 - 0.01, this.pitch + dPitch));
    this.draw();
  }

  zoom(factor) {
    this.fov = Math.max(PanoViewer.MIN_FOV, Math.min(PanoViewer.MAX_FOV, this.fov * factor));
    this.draw();
  }

  draw() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.render();
    });
  }

  render() {
    const gl = this.gl;
    const canvas = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    gl.viewport(0, 0, w, h);
    gl.clearColor(0.08, 0.08, 0.1, 1);
    gl.clear(gl.COLOR_BUFFER_BIT);
    if (!this.tiles.length) return;
    gl.useProgram(this.program);
    const tanHalf = Math.tan((this.fov * Math.PI) / 360);
    // Texels per screen pixel: the panorama's width covers 2π, the screen's height covers fov.
    const texelsPerPixel = (this.width / (2 * Math.PI)) * ((this.fov * Math.PI) / 180) / h;
    gl.uniform1f(this.uniforms.lod, Math.max(0, Math.log2(Math.max(texelsPerPixel, 1e-6))));
    gl.uniform2f(this.uniforms.view, this.yaw, this.pitch);
    gl.uniform1f(this.uniforms.tanHalf, tanHalf);
    gl.uniform1f(this.uniforms.aspect, w / h);
    gl.uniform1i(this.uniforms.tile, 0);
    gl.activeTexture(gl.TEXTURE0);
    for (const t of this.tiles) {
      gl.bindTexture(gl.TEXTURE_2D, t.texture);
      gl.uniform4f(this.uniforms.bounds, ...t.bounds);
      gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
    }
  }

  bind() {
    const canvas = this.canvas;
    let drag = null;
    canvas.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY };
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const perPixel = ((this.fov * Math.PI) / 180) / canvas.clientHeight;
      this.turn(-(e.clientX - drag.x) * perPixel, (e.clientY - drag.y) * perPixel);
      drag = { x: e.clientX, y: e.clientY };
    });
    const end = () => { drag = null; };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.zoom(Math.exp(e.deltaY * 0.001));
    }, { passive: false });
    canvas.addEventListener('keydown', (e) => {
      const step = (5 * Math.PI) / 180;
      const actions = {
        ArrowLeft: () => this.turn(-step, 0),
        ArrowRight: () => this.turn(step, 0),
        ArrowUp: () => this.turn(0, step),
        ArrowDown: () => this.turn(0, -step),
        '+': () => this.zoom(0.9),
        '=': () => this.zoom(0.9),
        '-': () => this.zoom(1 / 0.9),
      };
      const action = actions[e.key];
      if (action) { e.preventDefault(); action(); }
    });
  }
}
