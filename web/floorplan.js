// The floor plan seen from above: the room, the source camera, rings at the benchmark's easy
// (0.25 m) and hard (1–2 m) distances, and the moved camera as a dot to drag. The camera frame is
// the panorama's: X right, Y forward (up on the screen), Z up.

// Where the camera may stand is the core's rule (`Room::is_clear` with `Clearance::VIEWER`), asked
// through the bindings: the page holds no second copy of it.

export class FloorPlan {
  /**
   * `clear(plan, floorZ, ceilingZ, x, y, z)` says whether the camera may stand at (x, y, z):
   * the bindings' `cameraClear`.
   */
  constructor(canvas, onMove, clear) {
    this.canvas = canvas;
    this.onMove = onMove;
    this.clear = clear;
    this.polygon = [];
    this.plan = new Float64Array();
    this.floorZ = -1.6;
    this.ceilingZ = 1.2;
    this.t = [0, 0, 0];
    this.bind();
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  setRoom(plan, floorZ, ceilingZ) {
    this.plan = Float64Array.from(plan);
    this.polygon = [];
    for (let k = 0; k < plan.length; k += 2) this.polygon.push([plan[k], plan[k + 1]]);
    this.floorZ = floorZ;
    this.ceilingZ = ceilingZ;
    if (!this.allowed(this.t)) this.t = [0, 0, 0];
    this.draw();
  }

  /** Whether the camera may stand at t: inside the room, away from walls, floor and ceiling. */
  allowed([x, y, z]) {
    return [x, y, z].every(Number.isFinite) && this.clear(this.plan, this.floorZ, this.ceilingZ, x, y, z);
  }

  /** The position nearest `wanted` along the way from the current one that is allowed. */
  clamp(wanted) {
    if (this.allowed(wanted)) return wanted;
    const from = this.t;
    let lo = 0;
    let hi = 1;
    for (let k = 0; k < 30; k++) {
      const mid = (lo + hi) / 2;
      if (this.allowed(from.map((f, i) => f + mid * (wanted[i] - f)))) lo = mid; else hi = mid;
    }
    return from.map((f, i) => f + lo * (wanted[i] - f));
  }

  /** Moves the camera (clamped into the room); `final` says the user let go. */
  move(wanted, final) {
    this.t = this.clamp(wanted);
    this.draw();
    this.onMove(this.t, final);
  }

  transform() {
    const { clientWidth: w, clientHeight: h } = this.canvas;
    const xs = this.polygon.map((p) => p[0]).concat([-2, 2]);
    const ys = this.polygon.map((p) => p[1]).concat([-2, 2]);
    const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
    const scale = Math.max(1e-3, Math.min((w - 40) / (x1 - x0), (h - 40) / (y1 - y0)));
    const cx = (x0 + x1) / 2;
    const cy = (y0 + y1) / 2;
    return {
      scale,
      to: ([x, y]) => [w / 2 + (x - cx) * scale, h / 2 - (y - cy) * scale],
      from: (px, py) => [cx + (px - w / 2) / scale, cy - (py - h / 2) / scale],
    };
  }

  draw() {
    const canvas = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    canvas.width = Math.round(canvas.clientWidth * dpr);
    canvas.height = Math.round(canvas.clientHeight * dpr);
    const g = canvas.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, canvas.clientWidth, canvas.clientHeight);
    if (!this.polygon.length || canvas.clientWidth < 60 || canvas.clientHeight < 60) return;
    const { to, scale } = this.transform();
    g.beginPath();
    this.polygon.forEach((p, i) => (i ? g.lineTo(...to(p)) : g.moveTo(...to(p))));
    g.closePath();
    g.fillStyle = '#262a33';
    g.fill();
    g.strokeStyle = '#c9d1e0';
    g.lineWidth = 2;
    g.stroke();
    const origin = to([0, 0]);
    const rings = [[0.25, 'easy 0.25 m'], [1, 'hard 1 m'], [2, 'hard 2 m']];
    g.setLineDash([4, 4]);
    g.lineWidth = 1;
    g.font = '11px system-ui, sans-serif';
    for (const [r, label] of rings) {
      g.strokeStyle = r < 1 ? '#6fbf73' : '#e0a050';
      g.beginPath();
      g.arc(origin[0], origin[1], r * scale, 0, 2 * Math.PI);
      g.stroke();
      g.fillStyle = g.strokeStyle;
      g.fillText(label, origin[0] + r * scale * 0.71 + 3, origin[1] - r * scale * 0.71 - 3);
    }
    g.setLineDash([]);
    // The source camera, looking along +Y (the panorama's centre column).
    g.fillStyle = '#8aa0c8';
    g.beginPath();
    g.moveTo(origin[0], origin[1] - 9);
    g.lineTo(origin[0] - 5, origin[1] + 4);
    g.lineTo(origin[0] + 5, origin[1] + 4);
    g.fill();
    const p = to(this.t);
    g.fillStyle = '#ff5a5f';
    g.strokeStyle = '#fff';
    g.lineWidth = 2;
    g.beginPath();
    g.arc(p[0], p[1], 7, 0, 2 * Math.PI);
    g.fill();
    g.stroke();
  }

  bind() {
    const canvas = this.canvas;
    let dragging = false;
    const at = (e) => {
      const rect = canvas.getBoundingClientRect();
      const [x, y] = this.transform().from(e.clientX - rect.left, e.clientY - rect.top);
      return [x, y, this.t[2]];
    };
    canvas.addEventListener('pointerdown', (e) => {
      dragging = true;
      canvas.setPointerCapture(e.pointerId);
      canvas.focus();
      this.move(at(e), false);
    });
    canvas.addEventListener('pointermove', (e) => { if (dragging) this.move(at(e), false); });
    const end = (e) => {
      if (!dragging) return;
      dragging = false;
      this.move(at(e), true);
    };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    canvas.addEventListener('keydown', (e) => {
      const step = e.shiftKey ? 0.25 : 0.05;
      const d = { ArrowLeft: [-step, 0, 0], ArrowRight: [step, 0, 0], ArrowUp: [0, step, 0],
        ArrowDown: [0, -step, 0], PageUp: [0, 0, step], PageDown: [0, 0, -step] }[e.key];
      if (!d) return;
      e.preventDefault();
      this.move(this.t.map((v, i) => v + d[i]), !e.repeat);
    });
    canvas.addEventListener('keyup', (e) => {
      if (e.key.startsWith('Arrow') || e.key.startsWith('Page')) this.onMove(this.t, true);
    });
  }
}
