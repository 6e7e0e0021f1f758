// Ride: the controlled transporter in real time over the ride WebSocket (docs/serve.md,
// "The ride"). W/S or the arrows lean the rider (the target speed), A/D steer (spatial
// model), space pushes; a gamepad's left stick does the same. The server steps the run by
// the wall clock and sends a frame at 60 Hz; this page draws each frame as it comes, with
// live scopes of speed, lean and motor current, the 20 km/h limit and saturation flagged.
import { api, el, say } from "./app.js";
import { Scope } from "./plots.js";
import { Viewer } from "../viewer.js";
import { sketchParts, sketchPose } from "./sketch.js";

const WINDOW = 20; // s of history in the scopes
const KEYS = { lean: { w: 1, arrowup: 1, s: -1, arrowdown: -1 }, steer: { a: -1, arrowleft: -1, d: 1, arrowright: 1 } };

export class RidePage {
  constructor() {
    this.held = new Set();
    this.trail = [];
    this.frames = 0;
    this.hist = { t: [], speed: [], lean: [], current: [], limit: [] };
    this.stats = { frames: 0, first: null, last: null, wall0: null };
    this.read = document.getElementById("ride-read");
    this.endEl = document.getElementById("ride-end");
    const plots = document.getElementById("ride-plots");
    this.scopes = { speed: new Scope(plots, "speed [km/h]", { sync: "ride", height: 170 }),
      lean: new Scope(plots, "lean \u03b8 + \u03b2 [deg]", { sync: "ride", height: 170 }),
      current: new Scope(plots, "motor current [A] / command", { sync: "ride", height: 170 }) };
    this.ready = this.scenarios();
    const on = (id, f) => document.getElementById(id).addEventListener("click", f);
    on("ride-start", () => this.start());
    on("ride-pause", () => { this.paused = !this.paused; this.send({ type: "pause", paused: this.paused }); });
    on("ride-step", () => this.send({ type: "step" }));
    on("ride-reset", () => { this.endEl.hidden = true; this.clear(); this.send({ type: "reset" }); });
    document.getElementById("ride-speed").addEventListener("change", (e) => this.send({ type: "speed", factor: parseFloat(e.target.value) }));
    window.addEventListener("keydown", (e) => this.key(e, true));
    window.addEventListener("keyup", (e) => this.key(e, false));
    setInterval(() => this.input(), 1000 / 30);
    requestAnimationFrame((t) => this.paint(t));
  }

  async scenarios() {
    const b = await api("bundled");
    const sel = document.getElementById("ride-scenario");
    el("option", { value: "", text: "defaults (nonlinear, LQR)" }, sel);
    for (const s of b.scenarios) el("option", { value: s.name, text: s.name }, sel);
  }

  enter() { if (!this.ws) this.start(); }

  start() {
    if (this.ws) this.ws.close();
    this.clear();
    this.endEl.hidden = true;
    const name = document.getElementById("ride-scenario").value;
    const url = new URL("api/ride", location.href);
    url.protocol = location.protocol === "https:" ? "wss:" : "ws:";
    const ws = new WebSocket(url);
    this.ws = ws;
    ws.onopen = () => ws.send(JSON.stringify({ type: "start", scenario: name ? { bundled: name } : {} }));
    ws.onmessage = (m) => this.message(JSON.parse(m.data));
    ws.onerror = () => say("the ride's WebSocket failed", true);
  }

  send(msg) { if (this.ws && this.ws.readyState === 1) this.ws.send(JSON.stringify(msg)); }

  clear() {
    for (const k in this.hist) this.hist[k] = [];
    this.stats = { frames: 0, first: null, last: null, wall0: null, painted0: this.painted || 0 };
  }

  key(e, down) {
    if (document.getElementById("page-ride").hidden || e.target.tagName === "INPUT" || e.target.tagName === "SELECT") return;
    const k = e.key.toLowerCase();
    if (k === " " && down && !e.repeat) this.send({ type: "push", force: 150, duration: 0.2 });
    if (k in KEYS.lean || k in KEYS.steer || k === " ") e.preventDefault();
    if (down) this.held.add(k); else this.held.delete(k);
  }

  // The lean and steer commands from the keys held and the first gamepad, sent on change.
  input() {
    let lean = 0, steer = 0;
    for (const k of this.held) { lean += KEYS.lean[k] || 0; steer += KEYS.steer[k] || 0; }
    const pad = navigator.getGamepads ? Array.from(navigator.getGamepads()).find((p) => p) : null;
    if (pad) {
      const dead = (v) => (Math.abs(v) < 0.12 ? 0 : v);
      lean += -dead(pad.axes[1] || 0);
      steer += dead(pad.axes[0] || 0);
      if (pad.buttons[0] && pad.buttons[0].pressed && !this.padPush) this.send({ type: "push", force: 150, duration: 0.2 });
      this.padPush = pad.buttons[0] && pad.buttons[0].pressed;
    }
    lean = Math.max(-1, Math.min(1, lean));
    steer = Math.max(-1, Math.min(1, steer));
    if (lean !== this.lean) { this.lean = lean; this.send({ type: "command", lean }); }
    if (steer !== this.steer) { this.steer = steer; this.send({ type: "steer", value: steer }); }
  }

  message(m) {
    if (m.type === "hello") {
      this.hello = m;
      this.limit = m.speed_limit;
      this.parts = null;
      // The frames' `lean` is θ + β on the planar models and θ on the spatial one.
      const lean = this.scopes.lean;
      lean.label = m.model === "spatial" ? "lean \u03b8 [deg]" : "lean \u03b8 + \u03b2 [deg]";
      lean.names = null;
      say(`ride: ${m.model} model, frames every ${(1000 * m.dt).toFixed(1)} ms` + (m.model === "spatial" ? "; A and D steer" : ""));
    } else if (m.type === "frame") this.frame(m);
    else if (m.type === "end") {
      this.endEl.hidden = false;
      this.endEl.textContent = `The ride ended at t = ${m.t.toFixed(2)} s: ${m.message || m.reason}. Reset or start again.`;
      this.ended = m;
    } else if (m.type === "error") say(m.error.message, true);
  }

  frame(f) {
    const now = performance.now() / 1000, s = this.stats;
    if (s.first === null) { s.first = f.t; s.wall0 = now; s.server0 = f.wall; }
    s.frames++;
    // A reset takes the ride back to its start: the view starts its track again.
    if (this.last && f.t < this.last.t) { this.shown = null; this.trail = []; }
    s.last = f.t;
    s.wallLast = now;
    s.serverLast = f.wall;
    this.last = f;
    const h = this.hist;
    h.t.push(f.t); h.speed.push(f.speed * 3.6); h.lean.push(f.lean * 180 / Math.PI);
    h.current.push(f.current != null ? f.current : f.force);
    h.limit.push(this.limit * 3.6);
    while (h.t.length && h.t[0] < f.t - WINDOW) for (const k in h) h[k].shift();
    // Every frame's place goes on the track, painted or not.
    if (f.pose && f.pose.x != null) this.trail.push([f.pose.x, f.pose.y]);
    this.pending = f;
  }

  // One paint per display frame, of the newest frame received: a slow paint drops frames
  // instead of queueing them. The scopes redraw ten times a second.
  paint(now) {
    requestAnimationFrame((t) => this.paint(t));
    const f = this.pending;
    if (!f || document.getElementById("page-ride").hidden) return;
    this.pending = null;
    this.painted = (this.painted || 0) + 1;
    const flags = [];
    if (f.at_speed_limit) flags.push("AT THE 20 km/h LIMIT");
    if (f.saturated) flags.push("SATURATED");
    if (f.paused) flags.push("paused");
    this.read.textContent = "";
    this.read.append(`t = ${f.t.toFixed(2)} s   speed ${(f.speed * 3.6).toFixed(2)} km/h (target ${((f.target_speed || 0) * 3.6).toFixed(1)}, governed ${((f.governed_speed || 0) * 3.6).toFixed(1)})   lean ${(f.lean * 180 / Math.PI).toFixed(2)}\u00b0   ` +
      (f.current != null ? `current ${f.current.toFixed(1)} A   ` : `command ${f.force.toFixed(1)}   `) + `\u00d7${f.factor}   `);
    if (flags.length) el("span", { class: "limit", text: flags.join("  ") }, this.read);
    if (!(now - this.plotted < 100)) { this.plotted = now; this.plot(); }
    this.draw(f);
  }

  plot() {
    const h = this.hist;
    this.scopes.speed.set([h.t, h.speed, h.limit], ["speed", "20 km/h limit"]);
    this.scopes.lean.set([h.t, h.lean], ["lean"]);
    this.scopes.current.set([h.t, h.current], [this.last.current != null ? "current" : "command"]);
  }

  // The 3D view of the frame: the bodies and poses the server sends (those of simulate
  // --animate), else a sketch.
  draw(f) {
    const p = f.pose || {};
    let bodies, pose;
    if (p.bodies && p.bodies.length) {
      bodies = this.hello.bodies;
      pose = p.bodies.flatMap((b) => [...b.p, ...b.q]);
    } else {
      if (!this.parts) this.parts = sketchParts(0.127, 1.0);
      bodies = this.parts.map(([name, color, shape]) => ({ name, color, shape }));
      pose = sketchPose(this.parts, 0.127, f.state[0], f.lean);
    }
    const fr = { t: f.t, x: f.state[0], xdot: f.speed, theta: f.state[2], pose };
    const spatial = this.hello.model === "spatial";
    if (spatial) Object.assign(fr, { px: p.x, py: p.y, yaw: p.psi });
    // A new session (hello) or a reset may bring other bodies: the view takes them. A
    // spatial run (px, py, yaw) gets the viewer's heading cameras, starts on the trail
    // camera and draws its track as it grows.
    if (!this.viewer || this.shown !== this.hello) {
      const run = { title: "ride", t: [f.t], x: [fr.x], xdot: [fr.xdot], theta: [fr.theta], end: { reason: "", t: f.t }, bodies, poses: [pose], geometry: this.hello.geometry };
      if (spatial) Object.assign(run, { px: [fr.px], py: [fr.py], yaw: [fr.yaw] });
      this.trail = [];
      if (!this.viewer) this.viewer = new Viewer(document.getElementById("ride-view"), run, { live: true });
      else this.viewer.setRun(run);
      if (spatial && this.viewer.view !== "trail") { this.viewer.camSel.value = "trail"; this.viewer.setView("trail"); }
      this.shown = this.hello;
    }
    this.viewer.live(fr, this.trail);
    this.trail = [];
  }

  // Frames received and painted a second, and simulated time against the wall clock
  // since the first frame.
  measure() {
    const s = this.stats;
    if (s.frames < 2) return null;
    // The drift is taken on the server's clock (each frame's `wall`): the page's own clock
    // reads late whenever painting holds its main thread and frames queue.
    const wall = s.wallLast - s.wall0, sim = s.last - s.first, server = s.serverLast - s.server0;
    return { frames: s.frames, fps: (s.frames - 1) / wall, painted: (this.painted || 0) - (s.painted0 || 0), wall, sim, server, drift: sim - server * (this.last ? this.last.factor : 1) };
  }
}
