// Drives the pilot station in Debian's chromium (headless, WebGL on SwiftShader) through
// puppeteer-core during a live `fly --pilot web` mission, and prints one JSON line with what it
// saw: frame rates, screenshot statistics, the phases' sim times and positions, and the page's
// log of the distinct commands it sent. test_pilot_station.py checks the mission against it.
//   node drive_station.cjs URL CHROMIUM
// Phases: ?study=1 hides trust and method; the page renders (not blank, changes as the vehicle
// moves); W held flies >= 10 m in +x; a gamepad (navigator.getGamepads stubbed, standard
// mapping, deadman = buttons[7]) takes over and flies >= 10 m more; releasing the deadman,
// unplugging the gamepad and closing the page (W held) each centre the stick.
"use strict";
const zlib = require("zlib");
const puppeteer = require("puppeteer-core");

const [url, chromium] = process.argv.slice(2);
const report = { phases: {}, fps: [], shots: {}, notes: [] };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const VIEW = { width: 800, height: 500 };
const CLIP = { x: 0, y: 100, width: 800, height: 280 };  // the 3-D view between the HUD panels
// After a release: long enough for the centring check (0.5 s timeout + 0.5 s margin + a few
// timeline rows), short of the backward creep that turns the vehicle round.
const PAUSE_MS = 1400;

// A PNG (8-bit RGB or RGBA, as chromium writes screenshots) -> {width, height, channels, data}.
function decodePng(buf) {
  let pos = 8, width = 0, height = 0, type = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos), kind = buf.toString("ascii", pos + 4, pos + 8);
    const body = buf.subarray(pos + 8, pos + 8 + len);
    if (kind === "IHDR") {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4);
      if (body[8] !== 8 || body[12] !== 0) throw new Error("PNG: not 8-bit, non-interlaced");
      type = body[9];
    } else if (kind === "IDAT") idat.push(body);
    pos += 12 + len;
  }
  const channels = type === 6 ? 4 : type === 2 ? 3 : 0;
  if (!channels) throw new Error(`PNG colour type ${type}`);
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels, data = Buffer.alloc(stride * height);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)], src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? data[y * stride + x - channels] : 0;
      const b = y > 0 ? data[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? data[(y - 1) * stride + x - channels] : 0;
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      const pred = [0, a, b, (a + b) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? b : c][f];
      data[y * stride + x] = (src[x] + pred) & 0xff;
    }
  }
  return { width, height, channels, data };
}

function luminance(img) {
  const n = img.width * img.height, out = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    const k = i * img.channels;
    out[i] = 0.299 * img.data[k] + 0.587 * img.data[k + 1] + 0.114 * img.data[k + 2];
  }
  return out;
}

async function shot(page, name) {
  const img = decodePng(Buffer.from(await page.screenshot({ clip: CLIP, type: "png" })));
  const lum = luminance(img);
  let mean = 0;
  for (const v of lum) mean += v;
  mean /= lum.length;
  let sq = 0;
  const colours = new Set();
  for (let i = 0; i < lum.length; i++) {
    sq += (lum[i] - mean) ** 2;
    const k = i * img.channels;
    colours.add(((img.data[k] >> 4) << 8) | ((img.data[k + 1] >> 4) << 4) | (img.data[k + 2] >> 4));
  }
  report.shots[name] = { mean: +mean.toFixed(2), stddev: +Math.sqrt(sq / lum.length).toFixed(2),
                         colours: colours.size };
  return lum;
}

function meanAbsDiff(a, b) {
  let s = 0;
  for (let i = 0; i < a.length; i++) s += Math.abs(a[i] - b[i]);
  return +(s / a.length).toFixed(3);
}

const state = (page) => page.evaluate(() => {
  const s = window.trustflyStation;
  return s && { fps: s.fps, frames: s.framesRendered, sent: s.commandsSent, connected: s.connected,
                sim: s.simTimeS, pose: s.pose, speed: s.speedMps, trees: s.trees, trust: s.trust,
                method: s.method, input: s.input, mapping: s.mappingLoaded };
});

async function waitState(page, what, pred, timeoutMs) {
  const t0 = Date.now();
  for (;;) {
    const s = await state(page);
    if (s && pred(s)) return s;
    if (Date.now() - t0 > timeoutMs) throw new Error(`timeout waiting for ${what}: ${JSON.stringify(s)}`);
    await sleep(100);
  }
}

async function sampleFps(page) {
  const s = await state(page);
  if (s && s.fps > 0) report.fps.push(+s.fps.toFixed(1));
}

// Holds until the vehicle is `metres` further in +x than at the start; returns both states.
async function flyForward(page, metres, timeoutMs, onHalf) {
  const start = await waitState(page, "a pose", (s) => s.pose, 10000);
  let half = false;
  const end = await waitState(page, `+${metres} m in x`, (s) => {
    if (!half && s.pose.x >= start.pose.x + metres / 2) { half = true; onHalf?.(); }
    return s.pose.x >= start.pose.x + metres;
  }, timeoutMs);
  return { start, end };
}

const PAD_SCRIPT = () => {
  // A "standard" gamepad the test moves: window.__setPad({axes, deadman}) or null (unplugged).
  let pad = null;
  const button = (v) => ({ pressed: v > 0, touched: v > 0, value: v });
  window.__setPad = (spec) => {
    pad = spec && { id: "trustfly test pad (STANDARD GAMEPAD)", index: 0, connected: true,
                    mapping: "standard", timestamp: performance.now(), axes: spec.axes,
                    buttons: Array.from({ length: 17 }, (_, i) => button(i === 7 ? spec.deadman : 0)) };
  };
  navigator.getGamepads = () => [pad, null, null, null];
};

async function main() {
  const browser = await puppeteer.launch({
    executablePath: chromium, headless: true, protocolTimeout: 60000,
    args: ["--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--use-gl=swiftshader",
           "--use-angle=swiftshader", "--disable-dev-shm-usage", "--no-first-run",
           "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
           `--window-size=${VIEW.width},${VIEW.height}`],
  });
  try {
    const page = await browser.newPage();
    await page.setViewport(VIEW);
    page.on("pageerror", (e) => report.notes.push(`page error: ${e.message}`));
    await page.evaluateOnNewDocument(PAD_SCRIPT);

    // A study hides the trust and the method.
    await page.goto(`${url}?study=1`, { waitUntil: "load" });
    await waitState(page, "study page connected", (s) => s.connected && s.frames > 0, 30000);
    report.study = await page.evaluate(() => ({
      trust_hidden: document.getElementById("trust-box").hidden,
      method_hidden: document.getElementById("method-box").hidden,
      method_in_text: document.body.innerText.includes("trust-aware"),
      api_method: window.trustflyStation.method }));

    await page.goto(url, { waitUntil: "load" });
    const first = await waitState(page, "first frame with the forest and a pose",
                                  (s) => s.connected && s.frames > 0 && s.trees > 0 && s.pose && s.mapping, 30000);
    report.first = first;
    report.shown = await page.evaluate(() => ({
      trust_hidden: document.getElementById("trust-box").hidden,
      method: document.getElementById("method").textContent }));
    await sleep(1500);
    const s0 = await shot(page, "hover");
    await sleep(1000);
    const s0b = await shot(page, "hover_again");
    await sampleFps(page);

    // Keyboard: W held until +10 m. The gamepad takes over without a pause: with the stick
    // centred for a few seconds after a flight, the vehicle creeps backwards and its yaw then
    // follows that velocity, which would turn "forward" into -x.
    let halfShot = null;
    await page.keyboard.down("w");
    const kb = await flyForward(page, 10, 60000, () => { halfShot = shot(page, "keyboard_halfway"); });
    const s1 = await halfShot;
    report.phases.keyboard = { start: kb.start, end: kb.end };
    await sampleFps(page);

    // Gamepad: deadman held, left stick fully up (it wins over the held key), until +10 m more;
    // then the deadman released.
    await page.evaluate(() => window.__setPad({ axes: [0, -1, 0, 0], deadman: 1 }));
    await sleep(300);
    await page.keyboard.up("w");
    const gp = await flyForward(page, 10, 60000);
    const s2 = await shot(page, "gamepad_end");
    report.image = { hover_vs_hover: meanAbsDiff(s0, s0b), hover_vs_flying: meanAbsDiff(s0, s1),
                     flying_vs_later: meanAbsDiff(s1, s2) };
    const deadmanOff = (await state(page)).sim;
    await page.evaluate(() => window.__setPad({ axes: [0, -1, 0, 0], deadman: 0 }));
    report.phases.deadman = { start: gp.start, end: gp.end, released_sim_s: deadmanOff };
    await sleep(PAUSE_MS);
    await sampleFps(page);

    // Gamepad again, then unplugged while the deadman is held.
    await page.evaluate(() => window.__setPad({ axes: [0, -1, 0, 0], deadman: 1 }));
    await sleep(2500);
    const before = await state(page);
    await page.evaluate(() => window.__setPad(null));
    report.phases.unplug = { before, released_sim_s: before.sim };
    await sleep(PAUSE_MS);

    // W held, then the page closed without a key-up.
    await page.keyboard.down("w");
    await sleep(2500);
    const last = await page.evaluate(() => ({ log: window.trustflyStation.commandLog,
                                              sent: window.trustflyStation.commandsSent,
                                              sim: window.trustflyStation.simTimeS,
                                              state: window.trustflyStation.input }));
    await sampleFps(page);
    await page.close();
    report.phases.close = { released_sim_s: last.sim, input: last.state };
    report.command_log = last.log;
    report.commands_sent = last.sent;
    await sleep(2000);
  } finally {
    await browser.close();
  }
}

main().then(() => {
  process.stdout.write(JSON.stringify(report) + "\n");
}, (e) => {
  report.error = String(e && e.stack || e);
  process.stdout.write(JSON.stringify(report) + "\n");
  process.exit(1);
});
