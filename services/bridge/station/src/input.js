// The operator's input devices: held keys (real keydown / keyup) and the browser Gamepad API
// ("standard" mapping), each turned into a stick command {forward_mps, yaw_rate_radps,
// vertical_mps} by the mapping file (mapping.yaml, served as mapping.json).

const round6 = (v) => Math.round(v * 1e6) / 1e6 + 0;  // + 0: no -0 in the log

// Held keys. command() is null while no mapped key is held; opposite keys cancel. Leaving the
// page (blur, hidden) releases every key, so a key held while the window lost focus never
// keeps the vehicle flying. The release is handled in a task of its own: when the page is being
// closed, pagehide comes first in the same task and the page sends nothing more (the operator
// centres the stick after its silence timeout), so what the page sent is known before it closes.
export class KeyboardInput {
  constructor(mapping, onChange) {
    this.mapping = mapping;
    this.onChange = onChange;
    this.held = new Set();  // actions: forward, backward, left, right, up, down
    this.actionByCode = new Map();
    for (const [action, codes] of Object.entries(mapping.keys)) {
      for (const code of [].concat(codes)) this.actionByCode.set(code, action);
    }
    window.addEventListener("keydown", (e) => this.onKey(e, true));
    window.addEventListener("keyup", (e) => this.onKey(e, false));
    window.addEventListener("blur", () => setTimeout(() => this.releaseAll(), 0));
    document.addEventListener("visibilitychange", () => {
      if (document.hidden) setTimeout(() => this.releaseAll(), 0);
    });
  }

  onKey(event, down) {
    const action = this.actionByCode.get(event.code);
    if (!action || event.ctrlKey || event.metaKey || event.altKey) return;
    event.preventDefault();
    const changed = down ? !this.held.has(action) : this.held.has(action);
    if (down) this.held.add(action);
    else this.held.delete(action);
    if (changed) this.onChange?.();
  }

  releaseAll() {
    if (this.held.size === 0) return;
    this.held.clear();
    this.onChange?.();
  }

  command() {
    if (this.held.size === 0) return null;
    const k = this.mapping;
    const axis = (plus, minus) => (this.held.has(plus) ? 1 : 0) - (this.held.has(minus) ? 1 : 0);
    return {
      forward_mps: round6(axis("forward", "backward") * k.forward_mps),
      yaw_rate_radps: round6(axis("left", "right") * k.yaw_rate_radps),
      vertical_mps: round6(axis("up", "down") * k.vertical_mps),
    };
  }
}

// One axis of the stick: dead zone, rescaled to [-1, 1], rounded to `step`, times full scale.
export function shapeAxis(raw, { full_scale }, deadZone, step) {
  if (!Number.isFinite(raw)) return 0;
  const a = Math.min(1, Math.abs(raw));
  if (a <= deadZone) return 0;
  const v = Math.sign(raw) * Math.round((a - deadZone) / (1 - deadZone) / step) * step;
  return round6(v * full_scale);
}

// The first connected gamepad (the one in use stays chosen while connected). poll() returns
// {connected, id, deadman, command}: command is the sticks' command while the deadman is held,
// else null.
export class GamepadInput {
  constructor(mapping) {
    this.mapping = mapping;
    this.index = null;
    window.addEventListener("gamepaddisconnected", (e) => {
      if (e.gamepad && e.gamepad.index === this.index) this.index = null;
    });
  }

  pad() {
    const pads = navigator.getGamepads ? Array.from(navigator.getGamepads() || []) : [];
    const alive = (p) => p && p.connected !== false;
    if (this.index !== null) {
      const p = pads.find((q) => alive(q) && q.index === this.index);
      if (p) return p;
      this.index = null;
    }
    const p = pads.find(alive);
    if (p) this.index = p.index;
    return p || null;
  }

  poll() {
    const p = this.pad();
    if (!p) return { connected: false, id: null, deadman: false, command: null };
    const m = this.mapping;
    const button = p.buttons?.[m.deadman.button];
    // An analog trigger reports value in [0, 1]; a digital button may report pressed only.
    const value = !button ? 0 : typeof button.value === "number" ? button.value : button.pressed ? 1 : 0;
    const deadman = value >= m.deadman.min_value;
    if (!deadman) return { connected: true, id: p.id, deadman, command: null };
    const axis = (spec) => shapeAxis(p.axes?.[spec.axis], spec, m.dead_zone, m.step);
    return {
      connected: true,
      id: p.id,
      deadman,
      command: {
        forward_mps: axis(m.forward),
        yaw_rate_radps: axis(m.yaw_rate),
        vertical_mps: axis(m.vertical),
      },
    };
  }
}
