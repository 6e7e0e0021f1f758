// The lab (`dicycle serve`, docs/serve.md) in headless Debian Chromium: starts the server on
// a free port with its own data dir and checks what issue 14 asks for:
//   - Simulate: moving the force slider re-runs and redraws the scopes and the end state,
//     whose numbers equal `dicycle simulate --format json`'s to the digits shown;
//   - the share link reproduces the view (the same end state, the same overlays);
//   - Ride: holding W for 3 s makes the speed rise and stay at or under 20 km/h, the rider up;
//     with scenarios/slalom.toml (the spatial model) D steers right (the heading falls) and
//     the view takes the trail camera;
//   - Studies: the Table 5 study runs to 100 % with the CLI's best variant;
//   - no console error, no page error; screenshots in OUTDIR.
//   - a burst of slider changes ends on the last one's end state (stale runs dropped);
//   - the spatial ride's track grows on the ground as it goes;
// It prints, as figures, the latency from a slider change to the redrawn plots and to the
// redrawn 3D view (p50, p95 over 50 changes), the Ride frame rate and the drift of
// simulated time from the wall clock.
// Usage: node tests/browser/lab.mjs DICYCLE_BINARY OUTDIR
// LAB_URL=http://…/ drives a server already running; LAB_WEB=DIR serves the page's files
// from DIR instead of those built into the binary (while working on the page).
import { chromium } from "playwright-core";
import { spawn, execFileSync } from "node:child_process";
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { createServer } from "node:net";

const [bin, outDir] = process.argv.slice(2);
if (!bin || !outDir) { console.error("usage: node lab.mjs DICYCLE OUTDIR"); process.exit(2); }
mkdirSync(outDir, { recursive: true });
const failures = [];
const fail = (what, msg) => failures.push(`${what}: ${msg}`);

let server = null, data = null, base = process.env.LAB_URL;
if (!base) {
  const port = await new Promise((done) => {
    const s = createServer();
    s.listen(0, "127.0.0.1", () => { const p = s.address().port; s.close(() => done(p)); });
  });
  data = mkdtempSync(join(tmpdir(), "dicycle-lab-"));
  server = spawn(bin, ["serve", "--port", String(port), "--data-dir", data], { stdio: ["ignore", "pipe", "inherit"] });
  base = await new Promise((done, reject) => {
    let out = "";
    server.stdout.on("data", (b) => { out += b; const m = /(http:\/\/\S+)/.exec(out); if (m) done(m[1].replace(/\/?$/, "/")); });
    server.on("exit", (c) => reject(new Error(`dicycle serve exited ${c}: ${out}`)));
    setTimeout(() => reject(new Error("dicycle serve printed no URL in 30 s")), 30000);
  });
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    // A page fulfilled from LAB_WEB has no address: Chromium would treat it as public and block its WebSocket to loopback.
    ...(process.env.LAB_WEB ? ["--disable-features=LocalNetworkAccessChecks"] : [])],
});

// The page's own files (not the API's, not the report's) from DIR.
async function servePage(page, dir) {
  const types = { js: "text/javascript", css: "text/css", html: "text/html" };
  const file = (u) => join(dir, u.pathname === "/" ? "index.html" : u.pathname.slice(1));
  await page.route((u) => !/^\/(api|report)\b/.test(u.pathname) && existsSync(file(u)), (route) => {
    const f = file(new URL(route.request().url()));
    route.fulfill({ body: readFileSync(f), contentType: types[f.split(".").pop()] || "application/octet-stream" });
  });
}

async function open(name, hash) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  page.on("console", (m) => { if (m.type() === "error") fail(name, `console error: ${m.text()}`); });
  page.on("pageerror", (e) => fail(name, `page error: ${e.message}`));
  if (process.env.LAB_WEB) await servePage(page, process.env.LAB_WEB);
  page.on("request", (r) => { const u = r.url(); if (!u.startsWith(base.replace(/\/$/, "")) && !u.startsWith("ws://127.0.0.1") && !u.startsWith("blob:") && !u.startsWith("data:")) fail(name, `request off the server: ${u}`); });
  await page.goto(base + (hash || ""), { waitUntil: "load" });
  await page.waitForFunction(() => window.dicycleLab && window.dicycleLab.ready, null, { timeout: 60000 });
  return page;
}

const cliEnd = (args) => JSON.parse(execFileSync(bin, ["simulate", ...args, "--format", "json"]).toString()).end;
const pct = (xs, p) => { const s = xs.slice().sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(p * s.length))]; };

// The runs the Simulate page has plotted, its end-state text and the latencies of its last run.
const simState = (page) => page.evaluate(() => { const s = window.dicycleLab.pages.simulate; return { runs: s.runs, latency: s.latency, viewLatency: s.viewLatency, end: document.getElementById("sim-end").textContent, busy: s.busy, errors: s.errors || 0 }; });
// Done: the newest change plotted and its 3D view drawn.
const settled = (n) => { const s = window.dicycleLab.pages.simulate; return s.runs > n && !s.busy && s.viewed === s.runs; };

// Moves the force slider to each of `values` in turn, one input event each, `gap` ms apart.
async function slide(page, values, gap) {
  const before = (await simState(page)).runs;
  await page.evaluate(async ([vs, gap]) => {
    const s = document.querySelector('[data-key="input.force"] input[type=range]');
    for (const v of vs) {
      s.value = String(v);
      s.dispatchEvent(new Event("input"));
      if (gap) await new Promise((done) => setTimeout(done, gap));
    }
  }, [values, gap || 0]);
  await page.waitForFunction(settled, before, { timeout: 30000 });
  return simState(page);
}

// The end state's numbers equal the CLI's to the digits shown.
function sameEnd(what, shown, force) {
  const end = cliEnd(["--force", String(force)]);
  for (const k of ["x", "xdot", "theta", "thetadot"]) {
    const want = end[k].toFixed(9);
    if (!shown.includes(` ${want} `)) fail(what, `end ${k}: the page does not show the CLI's ${want} (force ${force} N):\n${shown}`);
  }
  if (!shown.includes(`${end.reason} at t = ${end.t.toFixed(9)} s`)) fail(what, `end reason/t differ from the CLI's ${end.reason} ${end.t}`);
}

try {
  // Simulate.
  const page = await open("simulate", "#simulate");
  await page.waitForFunction(() => window.dicycleLab.pages.simulate && window.dicycleLab.pages.simulate.runs > 0, null, { timeout: 30000 });
  const first = await simState(page);
  const moved = await slide(page, [82]);
  if (moved.end === first.end) fail("simulate", "moving the force slider did not change the end state");
  const plotted = await page.evaluate(() => { const sc = window.dicycleLab.pages.simulate.scopes; return Object.keys(sc).map((k) => [k, sc[k].plot ? sc[k].plot.data[0].length : 0]); });
  for (const [k, n] of plotted) if (!(n > 10)) fail("simulate", `scope ${k} holds ${n} samples`);
  if (plotted.length < 3) fail("simulate", `${plotted.length} scopes, want x, θ, ẋ`);
  sameEnd("simulate", moved.end, 82);
  await page.screenshot({ path: `${outDir}/lab-simulate.png`, fullPage: true });

  // 50 slider changes: the latency from the change to the painted plots, and to the painted 3D view.
  const lat = [], vlat = [];
  for (let i = 0; i < 50; i++) { const s = await slide(page, [60 + i]); lat.push(s.latency); vlat.push(s.viewLatency); }
  const soft = await page.evaluate(() => !!window.dicycleLab.pages.simulate.viewer.software);
  const ms = (xs) => `p50 ${pct(xs, 0.5).toFixed(1)} ms, p95 ${pct(xs, 0.95).toFixed(1)} ms`;
  console.log(`lab: slider change over 50 changes: to the redrawn plots ${ms(lat)}; to the redrawn 3D view ${ms(vlat)} (WebGL ${soft ? "on the CPU: light mode" : "on a GPU"})`);

  // Bursts of changes faster than the runs: the page ends on the last one's numbers.
  for (const gap of [0, 3]) {
    const burst = await slide(page, [10, 20, 30, 40, 55 + gap], gap);
    sameEnd(`simulate burst ${gap} ms apart`, burst.end, 55 + gap);
    if (burst.errors !== moved.errors) fail("simulate burst", `${burst.errors - moved.errors} runs failed`);
  }

  // Overlays and the share link.
  await page.check('#page-simulate .overlay[value="linear"]');
  await page.waitForFunction(() => { const s = window.dicycleLab.pages.simulate; return !s.busy && location.hash.includes("overlay=linear"); }, null, { timeout: 30000 });
  await page.waitForTimeout(500);
  const shared = await page.evaluate(() => ({ url: location.href, end: document.getElementById("sim-end").textContent, series: window.dicycleLab.pages.simulate.scopes.x.names }));
  if (!shared.series.some((n) => /linear/.test(n)) || shared.series.length < 2) fail("simulate", `overlay: x scope series ${shared.series}`);
  const again = await open("share link", shared.url.slice(base.length));
  await again.waitForFunction(() => window.dicycleLab.pages.simulate && window.dicycleLab.pages.simulate.runs > 0 && !window.dicycleLab.pages.simulate.busy, null, { timeout: 30000 });
  const seen = await again.evaluate(() => ({ end: document.getElementById("sim-end").textContent, series: window.dicycleLab.pages.simulate.scopes.x.names }));
  if (seen.end !== shared.end) fail("share link", `end state differs:\n${seen.end}\nvs\n${shared.end}`);
  if (seen.series.join() !== shared.series.join()) fail("share link", `series ${seen.series} vs ${shared.series}`);
  await again.close();
  await page.close();

  // Ride: hold W for 3 s.
  const ride = await open("ride", "#ride");
  await ride.waitForFunction(() => { const r = window.dicycleLab.pages.ride; return r && r.stats.frames > 30; }, null, { timeout: 30000 });
  const v0 = await ride.evaluate(() => window.dicycleLab.pages.ride.last.speed);
  await ride.evaluate(() => { const r = window.dicycleLab.pages.ride; r.clear(); });
  await ride.keyboard.down("w");
  const speeds = [];
  for (let i = 0; i < 30; i++) { await ride.waitForTimeout(100); speeds.push(await ride.evaluate(() => window.dicycleLab.pages.ride.last.speed)); }
  await ride.keyboard.up("w");
  const r = await ride.evaluate(() => { const p = window.dicycleLab.pages.ride; return { m: p.measure(), ended: p.ended || null, max: Math.max(...p.hist.speed) }; });
  if (!(speeds[speeds.length - 1] > v0 + 0.5)) fail("ride", `holding W 3 s: speed ${v0} → ${speeds[speeds.length - 1]} m/s`);
  if (!(r.max <= 20 + 1e-6)) fail("ride", `speed reached ${r.max} km/h, over the 20 km/h limit`);
  if (r.ended) fail("ride", `the rider fell: ${JSON.stringify(r.ended)}`);
  if (r.m) console.log(`lab: ride ${r.m.frames} frames in ${r.m.wall.toFixed(2)} s wall: ${r.m.fps.toFixed(1)} frames/s received, ${(r.m.painted / r.m.wall).toFixed(1)} painted/s; simulated ${r.m.sim.toFixed(3)} s in ${r.m.server.toFixed(3)} s of the server's wall clock: drift ${(1000 * r.m.drift).toFixed(1)} ms`);
  await ride.screenshot({ path: `${outDir}/lab-ride.png`, fullPage: true });

  // Ride the spatial model: W for 1.5 s, then D as well for 1.5 s.
  await ride.selectOption("#ride-scenario", "scenarios/slalom.toml");
  await ride.click("#ride-start");
  await ride.waitForFunction(() => { const r = window.dicycleLab.pages.ride; return r.hello && r.hello.model === "spatial" && r.stats.frames > 30; }, null, { timeout: 30000 });
  // The track on the ground: its points so far, the segments drawn, how far its end lies from the vehicle drawn.
  const trackNow = () => ride.evaluate(() => { const v = window.dicycleLab.pages.ride.viewer, tr = v.track;
    return tr ? { points: v.pathShown, drawn: tr.mesh.geometry.drawRange.count, gap: Math.hypot(tr.x - v.fr.px, tr.y - v.fr.py) } : null; });
  const track0 = await trackNow();
  await ride.keyboard.down("w");
  await ride.waitForTimeout(1500);
  const track1 = await trackNow();
  await ride.keyboard.down("d");
  await ride.waitForTimeout(1500);
  await ride.keyboard.up("d");
  await ride.keyboard.up("w");
  const track2 = await trackNow();
  const turn = await ride.evaluate(() => { const p = window.dicycleLab.pages.ride; return { psi: p.last.pose.psi, speed: p.last.speed, ended: p.ended || null, spatial: p.viewer.spatial, view: p.viewer.view, leanAxis: p.scopes.lean.plot.axes[1].label }; });
  if (!track0 || !(track1.points > track0.points && track2.points > track1.points)) fail("ride spatial", `the track does not grow: ${JSON.stringify([track0, track1, track2])} points`);
  for (const t of [track1, track2]) {
    if (t && t.drawn !== 6 * (t.points - 1)) fail("ride spatial", `the track has ${t.points} points and draws ${t.drawn / 6} segments`);
    if (t && !(t.gap < 0.02)) fail("ride spatial", `the track ends ${t.gap} m from the vehicle drawn`);
  }
  if (!(turn.psi < -0.3)) fail("ride spatial", `holding D 1.5 s: heading ${turn.psi} rad, want a right turn (< -0.3)`);
  if (!turn.spatial || turn.view !== "trail") fail("ride spatial", `the view is ${turn.view} (spatial: ${turn.spatial}), want the trail camera`);
  if (turn.leanAxis !== "lean \u03b8 [deg]") fail("ride spatial", `the lean scope is labelled ${turn.leanAxis}; the spatial frames' lean is θ`);
  if (turn.ended) fail("ride spatial", `the ride ended: ${JSON.stringify(turn.ended)}`);
  console.log(`lab: spatial ride, W 1.5 s then D 1.5 s: heading ${turn.psi.toFixed(3)} rad at ${turn.speed.toFixed(2)} m/s; track ${track0 && track0.points} → ${track1 && track1.points} → ${track2 && track2.points} points`);
  await ride.screenshot({ path: `${outDir}/lab-ride-spatial.png`, fullPage: true });
  await ride.close();

  // Studies: Table 5 to 100 %, the CLI's best variant.
  const st = await open("studies", "#studies");
  await st.selectOption("#study-bundled", "studies/table5-iteration1.toml");
  await st.click("#study-run");
  await st.waitForFunction(() => { const s = window.dicycleLab.pages.studies; return s && s.done; }, null, { timeout: 300000 });
  const done = await st.evaluate(() => { const s = window.dicycleLab.pages.studies; return { state: s.done.state, best: s.best, rows: s.rows.length, bar: [document.getElementById("study-progress").value, document.getElementById("study-progress").max], count: document.getElementById("study-count").textContent }; });
  const cli = JSON.parse(execFileSync(bin, ["sweep", "studies/table5-iteration1.toml", "--format", "json"]).toString());
  if (done.state !== "done" || !/100 %/.test(done.count) || done.bar[0] !== done.bar[1]) fail("studies", `not at 100 %: ${JSON.stringify(done)}`);
  if (JSON.stringify(done.best) !== JSON.stringify(cli.best)) fail("studies", `best ${JSON.stringify(done.best)} vs the CLI's ${JSON.stringify(cli.best)}`);
  if (done.rows !== cli.counts.variants) fail("studies", `${done.rows} rows streamed, the CLI has ${cli.counts.variants} variants`);
  await st.screenshot({ path: `${outDir}/lab-studies.png`, fullPage: true });
  console.log(`lab: Table 5 study ${done.state}, ${done.rows} rows, best ${JSON.stringify(done.best)}`);
  await st.close();
} catch (e) {
  fail("lab", e.stack || String(e));
} finally {
  await browser.close();
  if (server) server.kill("SIGTERM");
  if (data) rmSync(data, { recursive: true, force: true });
}
if (failures.length) {
  for (const f of failures) console.error(`FAIL ${f}`);
  process.exit(1);
}
console.log(`lab check passed; screenshots in ${outDir}`);
