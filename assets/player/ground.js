// dicycle player, part 2 of 3: what a spatial run (model = "spatial") adds to the views.
// A camera that orbits the whole ride or follows the vehicle (and can trail its heading),
// the ground out to the horizon with a grid that moves with the camera, the axle
// midpoint's track up to the frame shown, and the poses in the vehicle's own frame for
// the side view. Ground coordinates: X the initial heading, Y to the left, z up.
// One global, dicycleGround.
var dicycleGround = (function () {
  "use strict";

  var S = dicycleScene;
  var SKY = "#f4f6fa", EARTH = "#e4e8e1", GRID = "200,206,216", TRACK = "#2a9d8f";
  var START = "#bf616a";
  // The views a player can take. `follow` starts where the planar player's camera sits
  // (offset [1.6, -3.4, 1.1] from the rider); `trail` sits behind and right of the rider,
  // its azimuth turning with the heading; `orbit` looks down on the whole ride.
  var DEFAULTS = {
    follow: { az: Math.atan2(-3.4, 1.6), el: Math.atan2(1.1, Math.hypot(1.6, 3.4)), dist: Math.hypot(1.6, 3.4, 1.1) },
    trail: { az: Math.PI + 0.35, el: 0.3, dist: 4.6 },
    orbit: { az: Math.atan2(-3.4, 1.6), el: 0.75, dist: 0 }
  };
  var HEIGHT = 0.7; // the followed point above the axle midpoint's track, m

  // The ride's extent on the ground: its box (centre, half sizes, half diagonal).
  function extent(run) {
    var x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (var i = 0; i < run.px.length; i++) {
      x0 = Math.min(x0, run.px[i]); x1 = Math.max(x1, run.px[i]);
      y0 = Math.min(y0, run.py[i]); y1 = Math.max(y1, run.py[i]);
    }
    return { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, hx: (x1 - x0) / 2, hy: (y1 - y0) / 2,
      r: Math.hypot(x1 - x0, y1 - y0) / 2 };
  }

  // Fresh camera settings, one per view; a drag changes only the view it is made in.
  function views() {
    var out = {};
    for (var k in DEFAULTS) out[k] = { az: DEFAULTS[k].az, el: DEFAULTS[k].el };
    return out;
  }

  // 0.5, 1, 2, 5, 10, ... m: the smallest at or above `at_least`.
  function niceStep(atLeast) {
    var step = 0.5;
    while (step < atLeast) step *= (String(step).charAt(0) === "2" ? 2.5 : 2);
    return step;
  }

  // The 3D camera of view `name` with settings `v`, at frame `fr` on a w x h canvas. Also
  // where its grid goes: centre, half sizes and spacing, in m.
  function camera(name, v, fr, ext, w, h) {
    var focal = h * 1.5, target, dist, az = v.az, grid;
    if (name === "orbit") {
      target = [ext.cx, ext.cy, 0.4];
      dist = fitDistance(target, az, v.el, ext, focal, w, h);
      grid = { cx: ext.cx, cy: ext.cy, hx: ext.hx + 3, hy: ext.hy + 3, step: niceStep(ext.r / 30) };
    } else {
      dist = DEFAULTS[name].dist;
      if (name === "trail") az += fr.yaw;
      target = [fr.px, fr.py, HEIGHT];
      grid = { cx: fr.px, cy: fr.py, hx: 20, hy: 20, step: 0.5 };
    }
    var ce = Math.cos(v.el);
    var eye = S.add(target, [dist * ce * Math.cos(az), dist * ce * Math.sin(az), dist * Math.sin(v.el)]);
    var cam = S.perspective(eye, target, focal, w, h);
    cam.grid = grid;
    cam.focal = focal;
    return cam;
  }

  // The nearest distance from `target`, looking from azimuth az and elevation el, at which
  // the ride's box (1.5 m around the track, 2 m high) fills at most 90 % of the view: at
  // distance D a point p projects to focal * (p - target)·right / (D + (p - target)·ahead).
  function fitDistance(target, az, el, ext, focal, w, h) {
    var ahead = [-Math.cos(el) * Math.cos(az), -Math.cos(el) * Math.sin(az), -Math.sin(el)];
    var right = S.unit(S.cross(ahead, [0, 0, 1])), up = S.cross(right, ahead), dist = 3;
    for (var i = 0; i < 8; i++) {
      var c = S.sub([ext.cx + (i & 1 ? 1 : -1) * (ext.hx + 1.5), ext.cy + (i & 2 ? 1 : -1) * (ext.hy + 1.5),
        i & 4 ? 2 : 0], target);
      var b = S.dot(c, ahead);
      dist = Math.max(dist, focal * Math.abs(S.dot(c, right)) / (0.45 * w) - b,
        focal * Math.abs(S.dot(c, up)) / (0.45 * h) - b);
    }
    return dist;
  }

  // Sky, the ground to the horizon, and grid lines that fade with distance.
  function drawGround(ctx, cam, w, h) {
    var g = cam.grid, yh = cam.horizon, height = Math.max(cam.eye[2], 0.1);
    ctx.fillStyle = SKY;
    ctx.fillRect(0, 0, w, h);
    ctx.fillStyle = EARTH;
    if (yh < h) ctx.fillRect(0, Math.max(0, yh), w, h - Math.max(0, yh));
    // Below the horizon a ground point's row is focal * height / distance: the grid fades
    // out over the far half of its window, so its edge never shows.
    var near = Math.hypot(cam.eye[0] - g.cx, cam.eye[1] - g.cy);
    var half = Math.max(g.hx, g.hy);
    var fade = ctx.createLinearGradient(0, yh + cam.focal * height / (near + half), 0,
      yh + cam.focal * height / (near + 0.5 * half));
    fade.addColorStop(0, "rgba(" + GRID + ",0)");
    fade.addColorStop(1, "rgba(" + GRID + ",1)");
    ctx.strokeStyle = fade;
    ctx.lineWidth = 1;
    var x0 = Math.floor((g.cx - g.hx) / g.step) * g.step, x1 = Math.ceil((g.cx + g.hx) / g.step) * g.step;
    var y0 = Math.floor((g.cy - g.hy) / g.step) * g.step, y1 = Math.ceil((g.cy + g.hy) / g.step) * g.step;
    ctx.beginPath();
    for (var gx = x0; gx <= x1 + 1e-9; gx += g.step) S.polyline(ctx, cam, [[gx, y0, 0], [gx, y1, 0]]);
    for (var gy = y0; gy <= y1 + 1e-9; gy += g.step) S.polyline(ctx, cam, [[x0, gy, 0], [x1, gy, 0]]);
    ctx.stroke();
  }

  // The start line across the first heading, and the axle midpoint's track from the first
  // sample to frame `fr` (sample k, or between k and k + 1). Returns the track's points in
  // front of the camera.
  function drawTrack(ctx, cam, run, k, fr) {
    var a = run.yaw[0], n = [-Math.sin(a), Math.cos(a), 0], p0 = [run.px[0], run.py[0], 0];
    ctx.strokeStyle = START;
    ctx.lineWidth = 2;
    ctx.beginPath();
    S.polyline(ctx, cam, [S.add(p0, S.scale(n, -1.5)), S.add(p0, S.scale(n, 1.5))]);
    ctx.stroke();
    var pts = [];
    for (var i = 0; i <= k; i++) pts.push([run.px[i], run.py[i], 0.003]);
    if (fr.px !== run.px[k] || fr.py !== run.py[k]) pts.push([fr.px, fr.py, 0.003]);
    ctx.strokeStyle = TRACK;
    ctx.lineWidth = 3;
    ctx.lineJoin = "round";
    ctx.lineCap = "round";
    ctx.beginPath();
    var shown = S.polyline(ctx, cam, pts);
    ctx.stroke();
    ctx.lineJoin = "miter";
    ctx.lineCap = "butt";
    return shown;
  }

  // Every body's pose in the vehicle's frame, moved to x along the path: the side view of
  // a turning vehicle then shows it as the planar one, rolled distance to the right.
  function vehicleFrame(pose, fr) {
    var c = Math.cos(fr.yaw), s = Math.sin(fr.yaw);
    var back = [Math.cos(fr.yaw / 2), 0, 0, -Math.sin(fr.yaw / 2)];
    var out = new Array(pose.length);
    for (var o = 0; o < pose.length; o += 7) {
      var dx = pose[o] - fr.px, dy = pose[o + 1] - fr.py;
      out[o] = fr.x + c * dx + s * dy;
      out[o + 1] = -s * dx + c * dy;
      out[o + 2] = pose[o + 2];
      var q = S.qmul(back, [pose[o + 3], pose[o + 4], pose[o + 5], pose[o + 6]]);
      for (var i = 0; i < 4; i++) out[o + 3 + i] = q[i];
    }
    return out;
  }

  return {
    extent: extent, views: views, camera: camera, drawGround: drawGround,
    drawTrack: drawTrack, vehicleFrame: vehicleFrame, niceStep: niceStep
  };
})();
