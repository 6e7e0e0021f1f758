// Simulate: every scenario key from /api/keys, grouped as the registry groups them, as a
// field (any value the CLI takes, "5deg" too) and, for numbers with a useful range, a
// slider; its unit and one-line doc beside it. Each change re-runs /api/simulate (the last
// change wins: a change during a run aborts it) and redraws the scopes and the end state,
// then the 3D view in the next task, so that the plots' paint does not wait for WebGL. The
// hash carries the changed keys (share link).
import { api, el, say, download } from "./app.js";
import { Scope, align } from "./plots.js";
import { Viewer } from "../viewer.js";
import { sketchRun } from "./sketch.js";

// Sliders where the registry's range is open: [lo, hi, step] in SI.
const SLIDERS = {
  "input.force": [-300, 300, 1], "input.beta": [-0.5, 0.5, 0.001], "initial.theta": [-0.6, 0.6, 0.001],
  "initial.xdot": [-5, 5, 0.01], "vehicle.user_mass": [20, 150, 0.5], "vehicle.base_mass": [5, 100, 0.5],
  "vehicle.wheel_radius": [0.05, 0.5, 0.001], "vehicle.com_distance": [0.2, 2, 0.01],
  "vehicle.user_inertia": [1, 60, 0.5], "stop.t_end": [0.5, 60, 0.5], "control.target_speed": [-6, 6, 0.1],
};
// End-state rows as `dicycle simulate` prints them: name, key, unit, decimals.
const END = [["x", "x", "m", 9], ["xdot", "xdot", "m/s", 9], ["theta", "theta", "rad", 9], ["thetadot", "thetadot", "rad/s", 9]];

// The registry's texts come as plain text; this also reads the docs' markdown (`code`, [links](…)).
function plain(t) {
  return String(t == null ? "" : t).replace(/\[([^\]]*)\]\([^)]*\)/g, "$1").replace(/`/g, "");
}

// A value a field shows: a number or a name as it is typed ("nonlinear", not `"nonlinear"`).
function typed(t) {
  return plain(t).replace(/^"(.*)"$/, "$1");
}

// A name key's values, from the registry (null for numbers and free text): a select.
function choices(k) {
  return Array.isArray(k.choices) && k.choices.length ? k.choices : null;
}

// A plain default ("35.0", "nonlinear"), or null for one that is a phrase ("a step of 0 N").
function plainDefault(k) {
  const d = typed(k.default);
  if (k.number) return Number.isFinite(Number(d)) && d !== "" ? d : null;
  return /^[A-Za-z0-9_.+-]+$/.test(d) && d !== "none" ? d : null;
}

// Resolves after the browser's next paint (a task queued from an animation frame runs after it).
function painted() {
  return new Promise((done) => requestAnimationFrame(() => setTimeout(done, 0)));
}

export class SimulatePage {
  constructor({ keys }) {
    this.keys = keys.keys;
    this.groups = keys.groups;
    this.set = {};
    this.fields = {};
    this.busy = false;
    this.runs = 0; // runs whose plots are drawn
    this.viewed = 0; // the run whose 3D view is drawn (a newer run's may skip one)
    this.form();
    this.scopes = {};
    this.plots = document.getElementById("sim-plots");
    this.endEl = document.getElementById("sim-end");
    for (const box of document.querySelectorAll("#page-simulate .overlay")) box.addEventListener("change", () => this.changed());
    document.getElementById("sim-share").addEventListener("click", () => this.share());
    document.getElementById("sim-toml").addEventListener("click", () => this.files("scenario_toml", "scenario.toml"));
    document.getElementById("sim-csv").addEventListener("click", () => this.files("trajectory_csv", "trajectory.csv"));
    document.getElementById("sim-reset").addEventListener("click", () => { this.set = {}; this.bundled = null; this.fill(); this.changed(); });
    this.ready = Promise.resolve();
  }

  form() {
    const root = document.getElementById("sim-form");
    for (const g of this.groups) {
      const keys = this.keys.filter((k) => k.group === g);
      if (!keys.length) continue;
      const d = el("details", {}, root);
      if (["model", "input", "vehicle", "initial", "stop"].includes(g)) d.open = true;
      el("summary", { text: `${g} (${keys.length})` }, d);
      for (const k of keys) this.field(d, k);
    }
  }

  field(parent, k) {
    const box = el("div", { class: "key", "data-key": k.name }, parent);
    const label = el("label", { title: plain(k.doc) + (k.allowed ? ` (allowed: ${plain(k.allowed)})` : "") }, box);
    el("span", { text: k.name.replace(/^[^.]*\./, "") }, label);
    let input, slider = null;
    const names = choices(k);
    if (names) {
      input = el("select", { "aria-label": k.name }, label);
      for (const c of names) el("option", { value: c, text: c }, input);
    } else {
      input = el("input", { type: "text", "aria-label": k.name, placeholder: typed(k.default) }, label);
      const r = SLIDERS[k.name] || (k.number && k.range && k.range.lo != null && k.range.hi != null ? [k.range.lo, k.range.hi, (k.range.hi - k.range.lo) / 500] : null);
      if (r) {
        slider = el("input", { type: "range", min: r[0], max: r[1], step: r[2], "aria-label": k.name + " slider" }, label);
        slider.addEventListener("input", () => { input.value = slider.value; this.edit(k.name, slider.value); });
      }
    }
    el("span", { class: "unit", text: k.unit || "" }, label);
    el("div", { class: "doc", text: plain(k.doc) }, box);
    input.addEventListener("change", () => {
      if (slider && Number.isFinite(Number(input.value))) slider.value = input.value;
      this.edit(k.name, input.value);
    });
    this.fields[k.name] = { box, input, slider, k, def: plainDefault(k) };
  }

  edit(name, value) {
    const f = this.fields[name];
    if (value === "" || value === f.def) delete this.set[name]; else this.set[name] = value;
    this.fields[name].box.classList.toggle("changed", name in this.set);
    this.changed();
  }

  // The fields show the defaults, or the set values.
  fill() {
    for (const name in this.fields) {
      const f = this.fields[name], v = name in this.set ? this.set[name] : f.def;
      f.input.value = v == null ? "" : v;
      if (f.slider) f.slider.value = v != null && Number.isFinite(Number(v)) ? v : 0;
      f.box.classList.toggle("changed", name in this.set);
      f.box.classList.remove("bad");
    }
  }

  overlays() {
    return Array.from(document.querySelectorAll("#page-simulate .overlay")).filter((b) => b.checked).map((b) => b.value);
  }

  // The share link: #simulate?KEY=VALUE&…&overlay=linear,multibody.
  hash() {
    const p = new URLSearchParams(this.bundled ? { scenario: this.bundled } : {});
    for (const k in this.set) p.set(k, this.set[k]);
    const o = this.overlays();
    if (o.length) p.set("overlay", o.join(","));
    return "#simulate" + (p.toString() ? "?" + p.toString() : "");
  }

  share() {
    const url = location.href.split("#")[0] + this.hash();
    if (navigator.clipboard) navigator.clipboard.writeText(url).catch(() => {});
    say("share link: " + url);
  }

  enter(params) {
    const set = {};
    for (const [k, v] of params) if (k !== "overlay" && k !== "scenario") set[k] = v;
    const bundled = params.get("scenario") || null;
    const o = (params.get("overlay") || "").split(",");
    for (const b of document.querySelectorAll("#page-simulate .overlay")) b.checked = o.includes(b.value);
    if (this.entered && JSON.stringify(set) === JSON.stringify(this.set) && bundled === this.bundled) return;
    this.entered = true;
    this.bundled = bundled;
    this.set = set;
    this.fill();
    this.changed();
  }

  changed() {
    history.replaceState(null, "", this.hash());
    this.changedAt = performance.now();
    if (this.inflight) this.inflight.abort();
    this.run().catch((e) => console.error(e));
  }

  // The request's scenario: a bundled file (a study's variant, a report section) or the
  // defaults, with the changed keys over it.
  scenario(extra) {
    const s = { set: Object.assign({}, this.set, extra || {}) };
    if (this.bundled) s.bundled = this.bundled;
    return s;
  }

  async run() {
    const started = this.changedAt, ctl = new AbortController();
    this.inflight = ctl;
    this.busy = true;
    try {
      // The tree's bodies come from the server; the analytic models' sketch is drawn here
      // from the trajectory (the same sketch, a tenth of the bytes). A bundled file may
      // name a tree model: ask.
      const model = this.set.model || this.fields.model.def;
      const main = api("simulate", { scenario: this.scenario(), samples: true, player: !!this.bundled || !["linear", "nonlinear"].includes(model) }, ctl.signal);
      const others = this.overlays().filter((m) => m !== (this.set.model || this.fields.model.def));
      const extra = others.map((m) => api("simulate", { scenario: this.scenario({ model: m }), samples: true }, ctl.signal).then((r) => [m, r], (e) => [m, e]));
      const r = await main;
      const more = await Promise.all(extra);
      if (ctl.signal.aborted) return;
      for (const f of Object.values(this.fields)) f.box.classList.remove("bad");
      this.draw(r, more);
      this.last = r;
      // Measured once the browser has painted the redrawn plots; the view follows.
      await painted();
      const n = ++this.runs;
      this.latency = performance.now() - started;
      say(`${r.title}: ${this.latency.toFixed(0)} ms from the change to the redrawn plots`);
      this.viewNext = { r, n, started };
      setTimeout(() => this.drawView(), 0);
    } catch (e) {
      if (ctl.signal.aborted) return;
      const key = e.body && e.body.key;
      if (key && this.fields[key]) this.fields[key].box.classList.add("bad");
      say(e.message, true);
      this.errors = (this.errors || 0) + 1;
    } finally {
      if (this.inflight === ctl) { this.inflight = null; this.busy = false; }
    }
  }

  // The newest run's 3D view (an older one still waiting is skipped), then, once WebGL has
  // finished it (a fence: on a software GL a frame takes longer than a plot's, and frames
  // queued behind each other would hold up the next change's plots) and the page is
  // painted, the time from its change.
  async drawView() {
    const v = this.viewNext;
    if (!v || this.viewBusy) return;
    this.viewNext = null;
    this.viewBusy = true;
    try {
      this.view(v.r);
      await this.viewer.finished();
      await painted();
      this.viewed = v.n;
      this.viewLatency = performance.now() - v.started;
    } finally {
      this.viewBusy = false;
    }
    if (this.viewNext) this.drawView();
  }

  scope(name, label) {
    if (!this.scopes[name]) this.scopes[name] = new Scope(this.plots, label);
    return this.scopes[name];
  }

  draw(r, more) {
    const s = r.summary, u = r.units || {};
    const model = s.model || this.set.model || "nonlinear";
    const runs = [[model, r]].concat(more.filter(([, x]) => !(x instanceof Error)));
    const failed = more.filter(([, x]) => x instanceof Error).map(([m, x]) => `${m}: ${x.message}`);
    const chans = [["x", "x"], ["theta", "\u03b8"], ["xdot", "\u1e8b"]];
    if (r.trajectory.current) chans.push(["current", "motor current"], ["power", "power"]);
    for (const [c, label] of chans) {
      const cols = runs.filter(([, x]) => x.trajectory[c]).map(([, x]) => [x.trajectory.t, x.trajectory[c]]);
      this.scope(c, `${label} [${u[c] || ""}]`).set(align(cols), runs.filter(([, x]) => x.trajectory[c]).map(([m]) => `${c} ${m}`));
    }
    for (const c of ["current", "power"]) if (!r.trajectory.current && this.scopes[c]) { this.scopes[c].box.remove(); delete this.scopes[c]; }
    const e = s.end, lines = [`${r.title}`, `end          ${e.reason} at t = ${e.t.toFixed(9)} s`];
    for (const [name, key, unit, d] of END) if (e[key] != null) lines.push(`${name.padEnd(12)} ${e[key].toFixed(d)} ${unit}`);
    if (s.max_speed) lines.push(`max speed    ${s.max_speed.v.toFixed(9)} m/s (${(s.max_speed.v * 3.6).toFixed(4)} km/h) at t = ${s.max_speed.t.toFixed(9)} s`);
    if (failed.length) lines.push("overlay failed: " + failed.join("; "));
    this.endEl.textContent = lines.join("\n");
  }

  // The 3D view: the server's player data (the tree's bodies and poses, as simulate --animate), else a sketch.
  view(r) {
    const sc = r.summary.scenario || {}, v = sc.vehicle || {};
    const beta = sc.input && typeof sc.input.beta === "number" ? sc.input.beta : 0;
    const run = r.player || sketchRun(r.title, r.trajectory, r.summary.end, v.wheel_radius || 0.127, v.com_distance || 1, beta, sc.stop && sc.stop.rule);
    if (!this.viewer) this.viewer = new Viewer(document.getElementById("sim-view"), run);
    else this.viewer.setRun(run);
    this.viewer.show(this.viewer.n - 1);
  }

  async files(field, name) {
    try {
      const f = await api("simulate/files", { scenario: this.scenario() });
      download(name, f[field], name.endsWith(".csv") ? "text/csv" : "text/plain");
    } catch (e) { say(e.message, true); }
  }
}
