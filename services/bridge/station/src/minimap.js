// The small top-down map: the forest's trunks, the planned path, the goal line and the vehicle
// (a triangle pointing along its heading). Map frame: x to the right, y up (north-up when
// x is east). Drawn on a 2-D canvas.
const MARGIN_M = 2;

export class MiniMap {
  constructor(canvas, goalXm) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.goalXm = goalXm;
    this.trees = [];
    this.path = [];
    this.vehicle = null;  // {x, y, yaw}
  }

  // World [m] -> canvas [px]: the forest (0..goal in x, -10..10 in y) with a margin, to scale.
  transform() {
    const { width, height } = this.canvas;
    const x0 = -MARGIN_M, x1 = this.goalXm + MARGIN_M, y0 = -10 - MARGIN_M, y1 = 10 + MARGIN_M;
    const s = Math.min(width / (x1 - x0), height / (y1 - y0));
    const ox = (width - s * (x1 - x0)) / 2, oy = (height - s * (y1 - y0)) / 2;
    return { s, px: (x) => ox + s * (x - x0), py: (y) => height - (oy + s * (y - y0)) };
  }

  draw() {
    const { ctx, canvas } = this;
    const { s, px, py } = this.transform();
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = "rgba(40, 60, 30, 0.85)";
    ctx.fillRect(px(0), py(10), s * this.goalXm, s * 20);
    ctx.fillStyle = "#b08050";
    for (const t of this.trees) {
      ctx.beginPath();
      ctx.arc(px(t.x), py(t.y), Math.max(1.5, s * t.radius), 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.strokeStyle = "#ff4040";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(px(this.goalXm), py(-10));
    ctx.lineTo(px(this.goalXm), py(10));
    ctx.stroke();
    if (this.path.length > 1) {
      ctx.strokeStyle = "#ffb000";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      this.path.forEach((p, i) => (i ? ctx.lineTo(px(p.x), py(p.y)) : ctx.moveTo(px(p.x), py(p.y))));
      ctx.stroke();
    }
    if (this.vehicle) {
      const { x, y, yaw } = this.vehicle;
      const r = 6;
      const at = (a, d) => [px(x) + d * Math.cos(a), py(y) - d * Math.sin(a)];
      ctx.fillStyle = "#ffffff";
      ctx.beginPath();
      ctx.moveTo(...at(yaw, r * 1.4));
      ctx.lineTo(...at(yaw + 2.5, r));
      ctx.lineTo(...at(yaw - 2.5, r));
      ctx.closePath();
      ctx.fill();
    }
  }
}
