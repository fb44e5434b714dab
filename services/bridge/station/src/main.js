// trustfly's pilot station: a first-person view of the mission from the vehicle's camera, a
// top-down map, the system's trust and the method, and the operator's stick from the keyboard
// or a gamepad, sent to /cmd_vel. Everything comes from trustfly-bridge on the page's own host
// and port: the page (/), mapping.json, station.json (the mission), and the Foxglove WebSocket.
//
// URL flags: ?study=1 hides the trust and the method (a study's pilot must not know the
// method); ?trust=0 or ?method=0 hides one of them; ?ws=ws://HOST:PORT another bridge.
//
// window.trustflyStation exposes what the page does for tests and curious pilots: fps,
// framesRendered, commandsSent, commandLog (the distinct commands sent, in order), connected,
// simTimeS, pose, trust, method, trees, pathPoints, input.
import { FoxgloveClient } from "./foxglove_client.js";
import { GamepadInput, KeyboardInput } from "./input.js";
import { Commander } from "./commander.js";
import { FirstPersonView } from "./view3d.js";
import { MiniMap } from "./minimap.js";
import { readerFor, yawOf } from "./messages.js";

const DEFAULT_STATION = {
  // simulator/config/simulator.yaml depth_sensor, used when the bridge serves no station.json
  camera: { horizontal_fov_deg: 90, vertical_fov_deg: 60, offset_m: [0.1, 0, 0], follow_body_tilt: false },
  goal_x_m: 70,
};
const TOPICS = ["/trustfly/odom", "/trustfly/forest", "/trustfly/planned_path", "/trustfly/trust"];

async function fetchJson(name) {
  try {
    const r = await fetch(name, { cache: "no-store" });
    return r.ok ? await r.json() : null;
  } catch {
    return null;
  }
}

const $ = (id) => document.getElementById(id);

async function main() {
  const params = new URLSearchParams(location.search);
  const study = params.get("study") === "1";
  const [mapping, stationJson] = await Promise.all([fetchJson("mapping.json"), fetchJson("station.json")]);
  const station = { ...DEFAULT_STATION, ...(stationJson || {}),
                    camera: { ...DEFAULT_STATION.camera, ...(stationJson?.camera || {}) } };
  const showTrust = !study && params.get("trust") !== "0";
  const showMethod = !study && params.get("method") !== "0" && !station.hide_method;
  $("trust-box").hidden = !showTrust;
  $("method-box").hidden = !showMethod;
  if (showMethod) $("method").textContent = station.method || "unknown";

  const api = {
    fps: 0, framesRendered: 0, commandsSent: 0, commandLog: [], connected: false, simTimeS: -1,
    pose: null, speedMps: 0, trust: null, method: showMethod ? station.method || null : null,
    trees: 0, pathPoints: 0, input: null, study, showTrust, showMethod, mappingLoaded: Boolean(mapping),
    errors: [],
  };
  window.trustflyStation = api;

  const view = new FirstPersonView($("view"), station.camera, station.goal_x_m);
  const map = new MiniMap($("minimap"), station.goal_x_m);
  window.addEventListener("resize", () => view.resize());

  // Latest raw payloads of the high-rate channels, decoded once per frame.
  const pending = new Map();  // topic -> {channel, bytes}
  const decode = (topic, fn) => {
    const p = pending.get(topic);
    if (!p) return;
    pending.delete(topic);
    const reader = readerFor(p.channel);
    if (reader) fn(reader.readMessage(p.bytes));
  };
  const decodePending = () => {
    decode("/trustfly/odom", (m) => {
      const { position, orientation } = m.pose.pose;
      view.setPose(position, orientation);
      api.pose = { x: position.x, y: position.y, z: position.z, yaw: yawOf(orientation) };
      api.speedMps = Math.hypot(m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z);
      map.vehicle = api.pose;
    });
    decode("/trustfly/planned_path", (m) => {
      const points = m.poses.map((p) => p.pose.position);
      view.setPath(points);
      map.path = points;
      api.pathPoints = points.length;
    });
  };

  const wsUrl = params.get("ws") || `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/`;
  let commander = null;
  const client = new FoxgloveClient(wsUrl, {
    open: () => {
      api.connected = true;
      commander?.onConnected();
    },
    close: () => {
      api.connected = false;
      commander?.onDisconnected();
    },
    advertise: (channels) => {
      for (const ch of channels) {
        if (TOPICS.includes(ch.topic) && ch.encoding === "cdr") client.subscribe(ch);
      }
    },
    message: (channel, _timestampNs, bytes) => {
      // Copied: the socket's buffer is not ours to keep.
      const copy = bytes.slice();
      if (channel.topic === "/trustfly/forest" || channel.topic === "/trustfly/trust") {
        const reader = readerFor(channel);
        if (!reader) return;
        const m = reader.readMessage(copy);
        if (channel.topic === "/trustfly/trust") {
          api.trust = m.data;
        } else {
          map.trees = view.setForest(m);
          api.trees = map.trees.length;
        }
      } else {
        pending.set(channel.topic, { channel, bytes: copy });
      }
    },
    time: (ns) => {
      api.simTimeS = Number(ns) / 1e9;
    },
    status: (s) => {
      api.errors.push(s.message);
      if (api.errors.length > 50) api.errors.shift();
    },
  });

  if (mapping) {
    const gamepad = new GamepadInput(mapping.gamepad);
    let keyboard = null;
    const poll = () => {
      const pad = gamepad.poll();
      const keys = keyboard ? keyboard.command() : null;
      let input;
      if (pad.command) input = { active: true, source: "gamepad", command: pad.command };
      else if (keys) input = { active: true, source: "keyboard", command: keys };
      else input = { active: false, source: pad.connected ? "gamepad" : "keyboard", command: null };
      api.input = { ...input, gamepad: pad.id, deadman: pad.deadman };
      return input;
    };
    commander = new Commander(client, mapping.send_rate_hz, poll, () => api.simTimeS);
    keyboard = new KeyboardInput(mapping.keyboard, () => commander.tick());
    if (client.connected) commander.onConnected();
    api.commandLog = commander.log;
  } else {
    $("input-line").textContent = "mapping.json missing: no input (view only)";
  }

  // Frames: the 3-D view every animation frame, the map and the text a few times a second.
  const frameTimes = [];
  let lastHud = 0;
  const frame = (now) => {
    requestAnimationFrame(frame);
    decodePending();
    view.render();
    api.framesRendered += 1;
    frameTimes.push(now);
    while (frameTimes.length > 0 && frameTimes[0] < now - 1000) frameTimes.shift();
    if (now - lastHud < 200) return;
    lastHud = now;
    api.fps = frameTimes.length > 1 ? (1000 * (frameTimes.length - 1)) / (now - frameTimes[0]) : 0;
    if (commander) api.commandsSent = commander.commandsSent;
    map.draw();
    updateHud(api, commander);
  };
  requestAnimationFrame(frame);
}

function updateHud(api, commander) {
  $("fps").textContent = `${api.fps.toFixed(1)} fps`;
  $("link").textContent = api.connected ? "connected" : "connecting…";
  $("link").className = api.connected ? "ok" : "bad";
  $("clock").textContent = api.simTimeS >= 0 ? `t = ${api.simTimeS.toFixed(1)} s` : "";
  if (api.showTrust && api.trust !== null) {
    $("trust").textContent = api.trust.toFixed(2);
    $("trust-bar").style.width = `${Math.max(0, Math.min(1, api.trust)) * 100}%`;
  }
  const p = api.pose;
  $("pose").textContent = p ? `x ${p.x.toFixed(1)} m  y ${p.y.toFixed(1)} m  z ${p.z.toFixed(1)} m  ${api.speedMps.toFixed(1)} m/s` : "";
  if (!commander || !api.input) return;
  const c = commander.current;
  const what = c ? `${api.input.source}: forward ${c.forward_mps.toFixed(2)} m/s, yaw ${c.yaw_rate_radps.toFixed(2)} rad/s, climb ${c.vertical_mps.toFixed(2)} m/s`
                 : "stick centred";
  const pad = api.input.gamepad ? ` | gamepad ${api.input.deadman ? "deadman held" : "deadman released"}` : "";
  $("input-line").textContent = `${what}${pad} | sent ${commander.commandsSent}`;
}

main().catch((e) => {
  document.body.dataset.error = String(e);
  console.error(e);
});
