// Scope plots on uPlot (vendor/uplot, a global): one per channel, x against t, every run
// of an overlay as its own series, cursors in step, drag to zoom (double-click: back),
// legend with the hovered values, units on the axes.
const COLORS = ["#5e81ac", "#bf616a", "#a3be8c", "#d08770", "#b48ead"];

export class Scope {
  // `label`: the y axis's name with its unit, e.g. "x [m]".
  constructor(parent, label, opts) {
    this.parent = parent;
    this.label = label;
    this.opts = opts || {};
    this.names = null;
    this.plot = null;
    this.box = document.createElement("div");
    this.box.className = "scope";
    parent.appendChild(this.box);
  }

  width() { return Math.max(300, Math.floor(this.box.clientWidth || this.parent.clientWidth / 2 || 420)); }

  // data: [xs, ys1, ys2, …] (uPlot's aligned columns); names: a label per y series.
  set(data, names, xLabel) {
    const same = this.plot && this.names && names.join("|") === this.names.join("|");
    if (same) { this.plot.setData(data); this.drawn = performance.now(); return; }
    if (this.plot) this.plot.destroy();
    this.names = names;
    const series = [{ label: xLabel || "t [s]", value: (u, v) => (v == null ? "–" : v.toFixed(3)) }];
    names.forEach((n, i) => series.push({ label: n, stroke: COLORS[i % COLORS.length], width: 1.5,
      value: (u, v) => (v == null ? "–" : v.toPrecision(6)), ...(this.opts.points ? { paths: () => null, points: { show: true, size: 5 } } : {}) }));
    this.plot = new uPlot({
      width: this.width(), height: this.opts.height || 200, series,
      scales: { x: { time: false } },
      axes: [{ label: xLabel || "t [s]" }, { label: this.label, size: 60 }],
      cursor: { sync: { key: this.opts.sync || "scopes" } },
      hooks: this.opts.hooks || {},
    }, data, this.box);
    this.drawn = performance.now();
  }
}

// Merges runs with different time grids onto one x column (uPlot's aligned data): the
// union of the t's, each run's values where it has a sample, null elsewhere.
export function align(runs) {
  if (runs.length === 1) return runs[0];
  const ts = Array.from(new Set(runs.flatMap((r) => r[0]))).sort((a, b) => a - b);
  const out = [ts];
  for (const r of runs) {
    for (let c = 1; c < r.length; c++) {
      const at = new Map(r[0].map((t, i) => [t, r[c][i]]));
      out.push(ts.map((t) => (at.has(t) ? at.get(t) : null)));
    }
  }
  return out;
}
