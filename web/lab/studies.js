// Studies: a bundled or uploaded study run as a sweep job (POST /api/jobs), its progress
// and rows streamed over Server-Sent Events: a progress bar, distance against each varied
// key and, with two varied keys, a heat map with a colour bar, filling as rows arrive.
// Clicking a variant opens its run in Simulate; variants.csv comes from the server.
import { api, el, say } from "./app.js";
import { Scope } from "./plots.js";

// A row event is one line of variants.csv keyed by its header (docs/serve.md); the job's
// `varied` names the inputs among its columns, the numeric rest are the metrics.
function normalise(r, i, varied) {
  const values = {}, metrics = {};
  for (const k in r) {
    if (varied.includes(k)) values[k] = r[k];
    else if (typeof r[k] === "number") metrics[k] = r[k];
  }
  return { index: i, values, metrics, "end.reason": r["end.reason"], feasible: r.feasible, error: r.error };
}

export class StudiesPage {
  constructor() {
    this.rows = [];
    this.ready = this.list();
    document.getElementById("study-run").addEventListener("click", () => this.run());
    document.getElementById("study-cancel").addEventListener("click", () => { if (this.job) fetch("api/jobs/" + this.job, { method: "DELETE" }); });
    document.getElementById("study-file").addEventListener("change", async (e) => {
      const f = e.target.files[0];
      this.upload = f ? await f.text() : null;
    });
    // An uploaded component file for the study's multibody or spatial base scenario.
    document.getElementById("study-components").addEventListener("change", async (e) => {
      const f = e.target.files[0];
      this.components = f ? await f.text() : null;
    });
  }

  // #studies?study=NAME (a report section's link) chooses that study.
  enter(params) {
    const name = params.get("study");
    if (name) document.getElementById("study-bundled").value = name;
  }

  async list() {
    const b = await api("bundled");
    const sel = document.getElementById("study-bundled");
    for (const s of b.studies) el("option", { value: s.name, text: s.name + (s.title ? " — " + s.title : "") }, sel);
  }

  async run() {
    if (this.events) this.events.close();
    this.rows = [];
    this.done = null;
    const study = this.upload ? { toml: this.upload } : { bundled: document.getElementById("study-bundled").value };
    const base = await this.base(study);
    let job;
    const req = this.components ? { study, components: { toml: this.components } } : { study };
    try { job = await api("jobs", req); } catch (e) { say(e.message, true); return; }
    this.job = job.id;
    this.total = job.total;
    const varied = job.varied || [];
    this.base0 = base;
    document.getElementById("study-cancel").disabled = false;
    const csv = document.getElementById("study-csv");
    csv.href = `api/jobs/${job.id}/variants.csv`;
    csv.hidden = false;
    this.events = new EventSource(`api/jobs/${job.id}/events`);
    this.events.addEventListener("progress", (e) => this.progress(JSON.parse(e.data)));
    this.events.addEventListener("row", (e) => { this.rows.push(normalise(JSON.parse(e.data), this.rows.length, varied)); this.dirty = true; });
    this.events.addEventListener("done", (e) => this.finish(JSON.parse(e.data)));
    this.timer = setInterval(() => { if (this.dirty) { this.dirty = false; this.plot(); } }, 250);
  }

  // The study's own scenario keys (its [base] and scenario_file), for "open in Simulate".
  async base(study) {
    if (!study.bundled) return {};
    try {
      const text = await (await fetch("api/bundled/" + study.bundled)).text();
      const m = /scenario_file\s*=\s*"([^"]+)"/.exec(text);
      return m ? { scenario: m[1] } : {};
    } catch (e) { return {}; }
  }

  progress(p) {
    const bar = document.getElementById("study-progress");
    bar.max = p.total;
    bar.value = p.done;
    document.getElementById("study-count").textContent = `${p.done} of ${p.total} variants (${(100 * p.done / p.total).toFixed(0)} %)` + (p.round ? `, round ${p.round}` : "");
  }

  async finish(d) {
    clearInterval(this.timer);
    this.events.close();
    if (!d.summary && d.state === "done") d.summary = await api(`jobs/${this.job}/summary`).catch(() => null);
    this.done = d;
    this.plot();
    document.getElementById("study-cancel").disabled = true;
    const bar = document.getElementById("study-progress");
    if (d.state === "done") { bar.value = bar.max; document.getElementById("study-count").textContent = `${d.done} of ${d.total} variants (100 %), ${d.state}`; }
    else document.getElementById("study-count").textContent += `: ${d.state}` + (d.error ? ` (${d.error.message})` : "");
    const best = d.summary && d.summary.best;
    this.best = best || null;
    document.getElementById("study-best").textContent = best ? "best variant: " + Object.entries(best).map(([k, v]) => `${k} = ${v}`).join(", ") : "";
    say(`study ${d.study || ""}: ${d.state}`);
  }

  varied() { return this.rows.length ? Object.keys(this.rows[0].values) : []; }

  plot() {
    const keys = this.varied(), plots = document.getElementById("study-plots");
    if (!keys.length) return;
    this.scopes = this.scopes || {};
    for (const k of keys) {
      if (!this.scopes[k]) this.scopes[k] = new Scope(plots, "end.x [m]", { points: true, sync: "study-" + k });
      const pts = this.rows.filter((r) => r.metrics && r.metrics["end.x"] != null).map((r) => [r.values[k], r.metrics["end.x"]]).sort((a, b) => a[0] - b[0]);
      this.scopes[k].set([pts.map((p) => p[0]), pts.map((p) => p[1])], ["distance end.x"], k);
    }
    if (keys.length >= 2) this.heat(keys[0], keys[1]);
    this.table(keys);
  }

  // A heat map of end.x over the first two varied keys, with its colour bar.
  heat(kx, ky) {
    const box = document.getElementById("study-heat");
    let c = box.querySelector("canvas");
    if (!c) { c = el("canvas", { width: 560, height: 300, "aria-label": "heat map" }, box); }
    const g = c.getContext("2d"), W = 460, H = 260, L = 60;
    const xs = [...new Set(this.rows.map((r) => r.values[kx]))].sort((a, b) => a - b);
    const ys = [...new Set(this.rows.map((r) => r.values[ky]))].sort((a, b) => a - b);
    const vals = this.rows.map((r) => r.metrics && r.metrics["end.x"]).filter((v) => v != null);
    const lo = Math.min(...vals), hi = Math.max(...vals);
    const colour = (v) => { const f = hi > lo ? (v - lo) / (hi - lo) : 0.5; return `hsl(${240 - 240 * f}, 70%, 50%)`; };
    g.clearRect(0, 0, c.width, c.height);
    const cw = W / xs.length, ch = H / ys.length;
    for (const r of this.rows) {
      const v = r.metrics && r.metrics["end.x"];
      if (v == null) continue;
      g.fillStyle = colour(v);
      g.fillRect(L + xs.indexOf(r.values[kx]) * cw, H - (ys.indexOf(r.values[ky]) + 1) * ch, Math.ceil(cw), Math.ceil(ch));
    }
    g.fillStyle = "#2e3440";
    g.font = "11px sans-serif";
    g.fillText(kx, L, H + 26);
    g.save(); g.translate(12, H); g.rotate(-Math.PI / 2); g.fillText(ky, 0, 0); g.restore();
    g.fillText(String(xs[0]), L, H + 12); g.fillText(String(xs[xs.length - 1]), L + W - 30, H + 12);
    g.fillText(String(ys[0]), 20, H - 2); g.fillText(String(ys[ys.length - 1]), 20, 10);
    for (let i = 0; i < H; i++) { g.fillStyle = colour(hi - (hi - lo) * i / H); g.fillRect(L + W + 12, i, 14, 1); }
    g.fillStyle = "#2e3440";
    g.fillText(`${hi.toFixed(2)} m`, L + W + 30, 10); g.fillText(`${lo.toFixed(2)} m`, L + W + 30, H); g.fillText("end.x", L + W + 30, H / 2);
  }

  // The rows so far (first 200); a click opens the variant in Simulate.
  table(keys) {
    const box = document.getElementById("study-table");
    box.textContent = "";
    const t = el("table", {}, box);
    const head = el("tr", {}, el("thead", {}, t));
    for (const h of ["#", ...keys, "end.reason", "end.x [m]"]) el("th", { text: h }, head);
    const body = el("tbody", {}, t);
    for (const r of this.rows.slice(0, 200)) {
      const tr = el("tr", { title: "open in Simulate" }, body);
      for (const v of [r.index, ...keys.map((k) => r.values[k]), r["end.reason"], r.metrics ? r.metrics["end.x"] : ""]) el("td", { text: v == null ? "" : String(v) }, tr);
      tr.addEventListener("click", () => this.open(r));
    }
  }

  open(r) {
    const p = new URLSearchParams(this.base0 && this.base0.scenario ? { scenario: this.base0.scenario } : {});
    for (const k in r.values) p.set(k, String(r.values[k]));
    location.hash = "#simulate?" + p.toString();
  }
}
