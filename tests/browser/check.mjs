// Loads dicycle's report and an animation in headless Debian Chromium through the
// DevTools protocol (playwright-core) and checks what a person would see:
//   - no console errors, no page errors, no request that leaves file://;
//   - every table holds numbers, every figure loads;
//   - the three.js viewer mounts (WebGL, SwiftShader in headless Chromium); after Play,
//     every player's canvas is drawn (not blank) and has moved;
//   - players fill their container; at a phone's width (390 px) nothing overflows
//     sideways; under the handlebar rule the readout shows θ + β;
//   - a turning ride's player: camera toggles, track, ground (spatial.mjs).
// Screenshots go to OUTDIR (CI artefacts).
// Usage: node tests/browser/check.mjs REPORT_DIR/index.html ANIMATION.html OUTDIR [SKETCH.html
// [SPATIAL.html]] (SKETCH.html: an analytic-model run under the handlebar rule; SPATIAL.html:
// a spatial-model ride over 100 m.)
import { chromium } from "playwright-core";
import { mkdirSync } from "node:fs";
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";
import { checkSpatial } from "./spatial.mjs";

const [reportPath, animationPath, outDir, sketchPath, spatialPath] = process.argv.slice(2);
if (!reportPath || !animationPath || !outDir) {
  console.error("usage: node check.mjs REPORT/index.html ANIMATION.html OUTDIR");
  process.exit(2);
}
mkdirSync(outDir, { recursive: true });

// WebGL without a GPU: SwiftShader through ANGLE (the viewer is three.js on WebGL).
const FLAGS = [
  "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
];
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: FLAGS,
});
const failures = [];
const fail = (page, msg) => failures.push(`${page}: ${msg}`);

async function open(name, file, width = 1280) {
  const page = await browser.newPage({ viewport: { width, height: 900 } });
  page.on("console", (m) => { if (m.type() === "error") fail(name, `console error: ${m.text()}`); });
  page.on("pageerror", (e) => fail(name, `page error: ${e.message}`));
  page.on("request", (r) => {
    const u = r.url();
    if (!u.startsWith("file:") && !u.startsWith("data:") && !u.startsWith("blob:")) fail(name, `network request: ${u}`);
  });
  page.on("requestfailed", (r) => fail(name, `failed to load ${r.url()}`));
  await page.goto(pathToFileURL(resolve(file)).href, { waitUntil: "load" });
  // The viewer's modules load from blob: URLs after the page: wait for its players.
  await page.waitForFunction(() => window.dicycle && window.dicycle.players, null, { timeout: 30000 })
    .catch(() => fail(name, "the viewer did not mount (window.dicycle.players)"));
  return page;
}

// Fraction of pixels unlike the corner pixel (the background), and a checksum. The WebGL
// canvas keeps its drawing buffer (preserveDrawingBuffer) and is read through a 2D copy.
async function canvasState(page) {
  return page.evaluate(() => Array.from(document.querySelectorAll(".dicycle-player canvas")).map((c) => {
    const copy = document.createElement("canvas");
    copy.width = c.width;
    copy.height = c.height;
    const g = copy.getContext("2d");
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let differ = 0, sum = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i] !== d[0] || d[i + 1] !== d[1] || d[i + 2] !== d[2]) differ++;
      sum = (sum * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) % 1000000007;
    }
    return { ink: differ / (d.length / 4), sum };
  }));
}

async function checkPlayers(name, page, minPlayers) {
  const n = await page.evaluate(() => (window.dicycle ? window.dicycle.players.length : 0));
  if (n < minPlayers) fail(name, `expected at least ${minPlayers} player(s), found ${n}`);
  const before = await canvasState(page);
  const buttons = await page.$$(".dicycle-player .dp-play");
  for (const b of buttons) await b.click();
  // SwiftShader renders on the CPU: wait until every player has moved on (at most 30 s).
  await page.waitForFunction(() => window.dicycle.players.every((p) => p.k > 0 && p.drawn > 2), null,
    { timeout: 30000, polling: 100 }).catch(() => {});
  await page.waitForTimeout(300);
  // Paused, the viewers stop rendering: a full-page screenshot is then quick.
  await page.evaluate(() => window.dicycle.players.forEach((p) => p.pause()));
  const after = await canvasState(page);
  const state = await page.evaluate(() => window.dicycle.players.map((p) => ({
    k: p.k, drawn: p.drawn, readout: p.readout.textContent,
    webgl: !!(p.renderer && p.renderer.getContext() instanceof WebGL2RenderingContext),
  })));
  after.forEach((c, i) => {
    if (!(c.ink > 0.02)) fail(name, `canvas ${i} is blank after play (${(100 * c.ink).toFixed(2)} % drawn)`);
    if (c.sum === before[i].sum) fail(name, `canvas ${i} did not change during play`);
  });
  state.forEach((p, i) => {
    if (!p.webgl) fail(name, `player ${i} draws without a WebGL2 context`);
    if (!(p.k > 0 && p.drawn > 2)) fail(name, `player ${i} did not advance (frame ${p.k}, ${p.drawn} draws)`);
    if (!/t = \d+\.\d+ s/.test(p.readout) || !/x = [+-]\d/.test(p.readout)) fail(name, `player ${i} readout: ${p.readout}`);
  });
  return state;
}

// Players fill their container: each canvas is as wide as its player's content.
async function checkWidths(name, page) {
  const w = await page.evaluate(() => Array.from(document.querySelectorAll(".dicycle-player")).map((p) => ({
    inner: p.querySelector(".dp-views").clientWidth,
    canvases: Array.from(p.querySelectorAll("canvas")).map((c) => c.getBoundingClientRect().width),
  })));
  w.forEach((p, i) => p.canvases.forEach((cw) => {
    if (Math.abs(cw - p.inner) > 2) fail(name, `player ${i}: canvas ${cw} px wide in a ${p.inner} px player`);
  }));
  return w;
}

// At a phone's width nothing is wider than the screen.
async function checkNarrow(name, file, shot) {
  const page = await open(`${name} at 390 px`, file, 390);
  await page.waitForTimeout(200);
  const o = await page.evaluate(() => ({
    scroll: document.documentElement.scrollWidth,
    widest: Math.max(...Array.from(document.querySelectorAll("canvas, img")).map((e) => e.getBoundingClientRect().right)),
  }));
  if (o.scroll > 390) fail(`${name} at 390 px`, `page is ${o.scroll} px wide: it overflows sideways`);
  if (o.widest > 390) fail(`${name} at 390 px`, `a canvas or figure reaches ${o.widest} px`);
  await checkWidths(`${name} at 390 px`, page);
  await page.screenshot({ path: `${outDir}/${shot}`, fullPage: true });
  console.log(`${name} at 390 px: ${o.scroll} px wide`);
  await page.close();
}

// The report.
{
  const page = await open("report", reportPath);
  const tables = await page.evaluate(() => Array.from(document.querySelectorAll("table")).map((t) => ({
    caption: t.caption ? t.caption.textContent : "",
    nums: Array.from(t.querySelectorAll("td.num")).map((td) => td.textContent.trim()),
  })));
  if (tables.length < 8) fail("report", `expected at least 8 tables, found ${tables.length}`);
  let count = 0;
  for (const t of tables) {
    if (t.nums.length === 0) fail("report", `table "${t.caption}" holds no numbers`);
    for (const v of t.nums) {
      count++;
      if (!/^-?\d+(\.\d+)?$/.test(v) || !Number.isFinite(Number(v))) fail("report", `table "${t.caption}": "${v}" is not a number`);
    }
  }
  const images = await page.evaluate(() => Array.from(document.images).map((i) => ({ src: i.getAttribute("src"), w: i.naturalWidth })));
  if (images.length < 10) fail("report", `expected at least 10 figures, found ${images.length}`);
  for (const im of images) if (!(im.w > 0)) fail("report", `figure ${im.src} did not load`);
  const players = await checkPlayers("report", page, 2);
  const widths = await checkWidths("report", page);
  if (!(widths[0].inner > 700)) fail("report", `the player is ${widths[0].inner} px wide on a 1280 px screen`);
  await page.screenshot({ path: `${outDir}/report.png`, fullPage: true });
  console.log(`report: ${tables.length} tables, ${count} numbers, ${images.length} figures, ${players.length} players`);
  await page.close();
}

// One animation page.
{
  const page = await open("animation", animationPath);
  const players = await checkPlayers("animation", page, 1);
  await page.screenshot({ path: `${outDir}/animation.png`, fullPage: true });
  console.log(`animation: frame ${players[0].k} after play: ${players[0].readout}`);
  // The speed menu: at 0.25x, the run advances at a quarter of the wall clock or slower
  // (a frame over 0.25 s is cut short): 0.1 s of the run takes at least 0.4 s.
  await page.evaluate(() => { const p = window.dicycle.players[0]; p.pause(); p.show(0); });
  await page.selectOption(".dicycle-player select", "0.25");
  const wall = await page.evaluate(() => new Promise((done) => {
    const p = window.dicycle.players[0], t0 = performance.now();
    p.play();
    const poll = () => (p.simT >= 0.1 ? done((performance.now() - t0) / 1000) : setTimeout(poll, 10));
    poll();
  }));
  const t = await page.evaluate(() => window.dicycle.players[0].simT);
  if (!(wall >= 0.4 && wall < 20)) fail("animation", `at 0.25x speed, t = ${t} s of the run took ${wall} s`);
  // Scrubbing pauses and shows that sample.
  await page.evaluate(() => {
    const s = document.querySelector(".dicycle-player .dp-scrub");
    s.value = "40";
    s.dispatchEvent(new Event("input"));
  });
  const scrubbed = await page.evaluate(() => ({ k: window.dicycle.players[0].k, playing: window.dicycle.players[0].playing }));
  if (scrubbed.k !== 40 || scrubbed.playing) fail("animation", `scrub to 40 gave frame ${scrubbed.k}, playing ${scrubbed.playing}`);
  console.log(`animation: at 0.25x speed, t = ${t.toFixed(3)} s took ${wall.toFixed(2)} s; scrub ok`);
  await page.close();
}

await checkNarrow("report", reportPath, "report-390.png");
await checkNarrow("animation", animationPath, "animation-390.png");

// The analytic sketch under the handlebar rule: θ + β beside θ.
if (sketchPath) {
  const page = await open("sketch", sketchPath);
  const players = await checkPlayers("sketch", page, 1);
  if (!/\u03b8 \+ \u03b2 = [+-]\d/.test(players[0].readout)) fail("sketch", `no θ + β in the readout: ${players[0].readout}`);
  await page.evaluate(() => { const p = window.dicycle.players[0]; p.pause(); p.show(Math.floor(p.n / 2)); });
  await page.screenshot({ path: `${outDir}/sketch.png`, fullPage: true });
  console.log(`sketch: ${players[0].readout}`);
  await page.close();
}

if (spatialPath) await checkSpatial({ open, fail, checkPlayers, checkNarrow, outDir }, spatialPath);

await browser.close();
if (failures.length) {
  for (const f of failures) console.error(`FAIL ${f}`);
  process.exit(1);
}
console.log(`browser check passed; screenshots in ${outDir}`);
