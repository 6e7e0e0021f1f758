// The player of a turning ride (model = "spatial"), loaded by check.mjs: the yaw and both
// wheel rates in the readout; the follow toggle and the trail-heading toggle change the
// 3D view, and a drag turns it; the axle midpoint's track is drawn up to the frame shown
// (its pixels counted, and the player's count of track points); in the follow view the
// ground grid is still under the vehicle at the far end of a 100 m ride; the side view
// keeps the vehicle in the middle along the whole ride.

const TRACK = [42, 157, 143]; // ground.js TRACK, #2a9d8f
const EARTH = [228, 232, 225]; // ground.js EARTH, #e4e8e1

// What the player shows at frame k with the current camera, read from its canvases.
function look(page, k) {
  return page.evaluate(([k, track, earth]) => {
    const p = window.dicycle.players[0];
    p.pause();
    p.show(k);
    const c = p.view3d.el, d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    const near = (i, rgb, tol) => Math.abs(d[i] - rgb[0]) <= tol && Math.abs(d[i + 1] - rgb[1]) <= tol &&
      Math.abs(d[i + 2] - rgb[2]) <= tol;
    let sum = 0, trackPx = 0;
    for (let i = 0; i < d.length; i += 4) {
      sum = (sum * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) % 1000000007;
      if (near(i, track, 3)) trackPx++;
    }
    // Grid lines crossing the row at 85 % of the height: runs of pixels unlike the ground.
    let lines = 0, inLine = false;
    const row = Math.floor(0.85 * c.height) * c.width * 4;
    for (let x = 0; x < c.width; x++) {
      const off = !near(row + 4 * x, earth, 6);
      if (off && !inLine) lines++;
      inLine = off;
    }
    // Where the side view's bodies are: the mean column of drawn pixels between the
    // label and the ground line.
    const s = p.viewSide.el, e = s.getContext("2d").getImageData(0, 0, s.width, s.height).data;
    const ratio = s.width / p.viewSide.w;
    let n = 0, cx = 0;
    for (let y = Math.ceil(24 * ratio); y < s.height - 26 * ratio; y++) {
      for (let x = 0; x < s.width; x++) {
        const i = 4 * (y * s.width + x);
        if (e[i] < 240 || e[i + 1] < 240 || e[i + 2] < 240) { n++; cx += x; }
      }
    }
    const run = p.run, eye = p.eye;
    return {
      k: p.k, sum, trackPx, shown: p.pathShown, lines, follow: p.follow, trail: p.trail,
      eyeFrom: Math.hypot(eye[0] - run.px[k], eye[1] - run.py[k]),
      // The camera's place along the heading, from the vehicle: < 0 behind it.
      ahead: Math.cos(run.yaw[k]) * (eye[0] - run.px[k]) + Math.sin(run.yaw[k]) * (eye[1] - run.py[k]),
      side: n ? cx / n / s.width : -1, from: Math.hypot(run.px[k], run.py[k]),
    };
  }, [k, TRACK, EARTH]);
}

export async function checkSpatial({ open, fail, checkPlayers, checkNarrow, outDir }, file) {
  const name = "spatial";
  const page = await open(name, file);
  const played = await checkPlayers(name, page, 1);
  const readout = played[0].readout;
  if (!/yaw \u03c8 = [+-]\d+\.\d+ rad/.test(readout)) fail(name, `no yaw in the readout: ${readout}`);
  if (!/wheels: left [+-]\d+\.\d+ rad\/s, right [+-]\d+\.\d+ rad\/s/.test(readout)) fail(name, `no wheel rates in the readout: ${readout}`);
  const boxes = await page.evaluate(() => ["dp-follow", "dp-trail"].map((c) => {
    const b = document.querySelector(`.dicycle-player input.${c}`);
    return b ? { checked: b.checked, label: b.parentElement.textContent.trim() } : null;
  }));
  if (!boxes[0] || !boxes[0].checked || boxes[0].label !== "follow") fail(name, `no follow toggle, on by default: ${JSON.stringify(boxes[0])}`);
  if (!boxes[1] || boxes[1].checked) fail(name, `no trail-heading toggle, off by default: ${JSON.stringify(boxes[1])}`);
  const n = await page.evaluate(() => window.dicycle.players[0].n);
  const [first, mid, last] = [0, Math.floor(n * 0.3), n - 1];

  // Following: centred on the vehicle, on a grid, the track behind it.
  const follow = await look(page, last);
  if (!(follow.from > 100)) fail(name, `the ride ends ${follow.from} m from the start, not 100 m`);
  if (!follow.follow || !(follow.eyeFrom < 6)) fail(name, `following, the camera is ${follow.eyeFrom} m from the vehicle`);
  if (!(follow.lines >= 8)) fail(name, `following at ${follow.from.toFixed(0)} m, ${follow.lines} grid lines cross the lower view`);
  if (!(follow.trackPx > 50 && follow.shown > 1)) fail(name, `following, the track is not drawn (${follow.trackPx} px, ${follow.shown} points)`);
  for (const k of [first, mid, last]) {
    const s = (await look(page, k)).side;
    if (!(Math.abs(s - 0.5) < 0.08)) fail(name, `side view at frame ${k}: the vehicle is at ${(100 * s).toFixed(1)} % of the width`);
  }
  await look(page, mid);
  await page.screenshot({ path: `${outDir}/spatial.png`, fullPage: true });

  // The orbit view: the whole track so far, which grows with the frame.
  await page.click(".dicycle-player input.dp-follow");
  const orbit = await look(page, last), start = await look(page, first), part = await look(page, mid);
  if (orbit.follow || orbit.sum === follow.sum || !(orbit.eyeFrom > 20)) fail(name, `the follow toggle did not leave the vehicle (${orbit.eyeFrom} m away)`);
  if (orbit.shown !== last + 1 || part.shown !== mid + 1) fail(name, `orbit: ${orbit.shown} of ${last + 1}, ${part.shown} of ${mid + 1} track points drawn`);
  if (!(orbit.trackPx > 1000 && part.trackPx > 200 && part.trackPx < 0.8 * orbit.trackPx)) fail(name, `orbit: track ${part.trackPx} px at frame ${mid}, ${orbit.trackPx} px at the end`);
  if (!(start.trackPx < 0.05 * orbit.trackPx)) fail(name, `orbit: ${start.trackPx} track pixels at the start`);
  await look(page, last);
  await page.screenshot({ path: `${outDir}/spatial-orbit.png`, fullPage: true });

  // A drag turns the camera.
  const box = await (await page.$(".dicycle-player canvas")).boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 120, box.y + box.height / 2 + 30, { steps: 5 });
  await page.mouse.up();
  const dragged = await look(page, last);
  if (dragged.sum === orbit.sum || dragged.shown !== last + 1) fail(name, "a drag on the 3D view did not turn the camera");

  // Back to following: the same view as before; trailing the heading changes it.
  await page.click(".dicycle-player input.dp-follow");
  const again = await look(page, last);
  if (!again.follow || again.sum !== follow.sum) fail(name, "following again did not give the follow view back");
  await page.click(".dicycle-player input.dp-trail");
  for (const [k, plain] of [[mid, await lookFollow(page, mid)], [last, follow]]) {
    const trail = await look(page, k);
    if (!trail.trail || trail.sum === plain.sum) fail(name, `trailing the heading did not change the view at frame ${k}`);
    if (!(trail.eyeFrom < 6 && trail.ahead < -3)) fail(name, `trailing at frame ${k}, the camera is ${trail.ahead} m ahead of the vehicle`);
  }
  await look(page, last);
  await page.screenshot({ path: `${outDir}/spatial-trail.png`, fullPage: true });
  console.log(`spatial: ${readout.replace(/\n/g, " | ")}`);
  console.log(`spatial: follow ${follow.lines} grid lines at ${follow.from.toFixed(1)} m, ${follow.trackPx} track px; orbit ${orbit.trackPx} track px, ${orbit.shown} points`);
  await page.close();
  await checkNarrow(name, file, "spatial-390.png");
}

// The follow view at frame k, with trail heading on: switched off for the look and back on.
async function lookFollow(page, k) {
  await page.click(".dicycle-player input.dp-trail");
  const seen = await look(page, k);
  await page.click(".dicycle-player input.dp-trail");
  return seen;
}
