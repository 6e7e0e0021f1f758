// The viewer of a turning ride (model = "spatial"), loaded by check.mjs: the yaw and both
// wheel rates in the readout; the camera menu (follow, trail heading, orbit, side) changes
// the view, and a drag turns it; the axle midpoint's track is drawn up to the frame shown
// (its pixels counted, and the viewer's count of track points); following, the camera
// stays by the vehicle at the far end of a 100 m ride, on the ground grid; trailing, it
// sits behind the vehicle's heading.




// What the viewer shows at frame k with the current camera, read from its canvas.
function look(page, k) {
  return page.evaluate(([k]) => {
    const p = window.dicycle.players[0];
    p.pause();
    p.show(k);
    const c = p.renderer.domElement, copy = document.createElement("canvas");
    copy.width = c.width;
    copy.height = c.height;
    const g = copy.getContext("2d");
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    const near = (i, rgb, tol) => Math.abs(d[i] - rgb[0]) <= tol && Math.abs(d[i + 1] - rgb[1]) <= tol &&
      Math.abs(d[i + 2] - rgb[2]) <= tol;
    let sum = 0, trackPx = 0;
    for (let i = 0; i < d.length; i += 4) {
      sum = (sum * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) % 1000000007;
      // The track is the only teal thing: green well over red, at or over blue.
      if (d[i + 1] - d[i] > 60 && d[i + 1] >= d[i + 2] && d[i + 1] > 100) trackPx++;
    }
    // Grid lines crossing the row at 85 % of the height: runs darker than their row's median.
    const row = Math.floor(0.85 * c.height) * c.width * 4, lum = [];
    for (let x = 0; x < c.width; x++) lum.push(d[row + 4 * x] + d[row + 4 * x + 1] + d[row + 4 * x + 2]);
    const median = lum.slice().sort((a, b) => a - b)[lum.length >> 1];
    let lines = 0, inLine = false;
    for (const v of lum) {
      const off = v < median - 24;
      if (off && !inLine) lines++;
      inLine = off;
    }
    const run = p.run, eye = p.camera.position;
    return {
      k: p.k, sum, trackPx, shown: p.pathShown, lines, view: p.view,
      eyeFrom: Math.hypot(eye.x - run.px[k], eye.y - run.py[k]),
      // The camera's place along the heading, from the vehicle: < 0 behind it.
      ahead: Math.cos(run.yaw[k]) * (eye.x - run.px[k]) + Math.sin(run.yaw[k]) * (eye.y - run.py[k]),
      from: Math.hypot(run.px[k], run.py[k]),
    };
  }, [k]);
}

async function camera(page, view) {
  await page.selectOption(".dicycle-player select.dp-camera", view);
}

export async function checkSpatial({ open, fail, checkPlayers, checkNarrow, outDir }, file) {
  const name = "spatial";
  const page = await open(name, file);
  const played = await checkPlayers(name, page, 1);
  const readout = played[0].readout;
  if (!/yaw \u03c8 = [+-]\d+\.\d+ rad/.test(readout)) fail(name, `no yaw in the readout: ${readout}`);
  if (!/wheels: left [+-]\d+\.\d+ rad\/s, right [+-]\d+\.\d+ rad\/s/.test(readout)) fail(name, `no wheel rates in the readout: ${readout}`);
  const views = await page.evaluate(() => Array.from(document.querySelectorAll(".dicycle-player select.dp-camera option")).map((o) => o.value));
  if (views.join() !== "follow,trail,orbit,side") fail(name, `camera menu: ${views.join()}`);
  const n = await page.evaluate(() => window.dicycle.players[0].n);
  const [first, mid, last] = [0, Math.floor(n * 0.3), n - 1];

  // Following: by the vehicle, on a grid, the track behind it.
  const follow = await look(page, last);
  if (!(follow.from > 100)) fail(name, `the ride ends ${follow.from} m from the start, not 100 m`);
  if (follow.view !== "follow" || !(follow.eyeFrom < 6)) fail(name, `following, the camera is ${follow.eyeFrom} m from the vehicle`);
  if (!(follow.lines >= 8)) fail(name, `following at ${follow.from.toFixed(0)} m, ${follow.lines} grid lines cross the lower view`);
  if (!(follow.trackPx > 50 && follow.shown > 1)) fail(name, `following, the track is not drawn (${follow.trackPx} px, ${follow.shown} points)`);
  await look(page, mid);
  await page.screenshot({ path: `${outDir}/spatial.png`, fullPage: true });

  // The orbit view: the whole track so far, which grows with the frame.
  await camera(page, "orbit");
  const orbit = await look(page, last), start = await look(page, first), part = await look(page, mid);
  if (orbit.view !== "orbit" || orbit.sum === follow.sum || !(orbit.eyeFrom > 20)) fail(name, `the orbit view did not leave the vehicle (${orbit.eyeFrom} m away)`);
  if (orbit.shown !== last + 1 || part.shown !== mid + 1) fail(name, `orbit: ${orbit.shown} of ${last + 1}, ${part.shown} of ${mid + 1} track points drawn`);
  if (!(orbit.trackPx > 100 && part.trackPx > 20 && part.trackPx < 0.8 * orbit.trackPx)) fail(name, `orbit: track ${part.trackPx} px at frame ${mid}, ${orbit.trackPx} px at the end`);
  if (!(start.trackPx < 0.05 * orbit.trackPx)) fail(name, `orbit: ${start.trackPx} track pixels at the start`);
  await look(page, last);
  await page.screenshot({ path: `${outDir}/spatial-orbit.png`, fullPage: true });

  // A drag turns the camera (OrbitControls).
  const box = await (await page.$(".dicycle-player canvas")).boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 120, box.y + box.height / 2 + 30, { steps: 5 });
  await page.mouse.up();
  const dragged = await look(page, last);
  if (dragged.sum === orbit.sum || dragged.shown !== last + 1) fail(name, "a drag on the 3D view did not turn the camera");

  // Back to following: the same view as before; trailing the heading sits behind the rider.
  await camera(page, "follow");
  const again = await look(page, last);
  if (again.view !== "follow" || !(again.eyeFrom < 6)) fail(name, "following again did not come back to the vehicle");
  await camera(page, "trail");
  for (const k of [mid, last]) {
    await camera(page, "trail");
    const trail = await look(page, k);
    if (trail.view !== "trail" || trail.sum === follow.sum) fail(name, `trailing the heading did not change the view at frame ${k}`);
    if (!(trail.eyeFrom < 6 && trail.ahead < -3)) fail(name, `trailing at frame ${k}, the camera is ${trail.ahead} m ahead of the vehicle`);
  }
  await look(page, last);
  await page.screenshot({ path: `${outDir}/spatial-trail.png`, fullPage: true });
  await camera(page, "side");
  const side = await look(page, mid);
  if (side.view !== "side" || !(side.eyeFrom > 3 && side.eyeFrom < 6)) fail(name, `side view: the camera is ${side.eyeFrom} m from the vehicle`);
  console.log(`spatial: ${readout.replace(/\n/g, " | ")}`);
  console.log(`spatial: follow ${follow.lines} grid lines at ${follow.from.toFixed(1)} m, ${follow.trackPx} track px; orbit ${orbit.trackPx} track px, ${orbit.shown} points`);
  await page.close();
  await checkNarrow(name, file, "spatial-390.png");
}
