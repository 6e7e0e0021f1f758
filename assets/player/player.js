// dicycle player, part 3 of 3: replays one run in a 3D view and a side view, from the poses
// embedded in the page (docs/formats.md, "Animation"). Plain JavaScript and Canvas 2D: no
// libraries, no network. Each <div class="dicycle-player" data-run="ID"> gets the run in
// <script type="application/json" id="ID">. Drawing: scene.js; spatial runs: ground.js.
(function () {
  "use strict";

  var S = dicycleScene, G = dicycleGround;
  var add = S.add, mesh = S.mesh, rgb = S.rgb, perspective = S.perspective, side = S.side;
  var drawBodies = S.drawBodies, line = S.line;
  var DEG = 180 / Math.PI;
  var SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4];

  // --- the player -----------------------------------------------------------------

  function el(tag, attrs, parent) {
    var e = document.createElement(tag);
    for (var k in attrs) {
      if (k === "text") e.textContent = attrs[k]; else e.setAttribute(k, attrs[k]);
    }
    if (parent) parent.appendChild(e);
    return e;
  }

  // A canvas `aspect` times as high as it is wide (h between minH and maxH px).
  function canvas(parent, aspect, minH, maxH, label) {
    var c = el("canvas", { "aria-label": label }, parent);
    var view = { el: c, ctx: c.getContext("2d"), w: 0, h: 0 };
    view.fit = function (w) {
      var h = Math.round(Math.min(maxH, Math.max(minH, w * aspect)));
      var ratio = window.devicePixelRatio || 1;
      c.width = Math.round(w * ratio);
      c.height = Math.round(h * ratio);
      c.style.width = w + "px";
      c.style.height = h + "px";
      view.ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
      view.w = w;
      view.h = h;
    };
    return view;
  }

  function fixed(v, d) { return (v >= 0 ? "+" : "") + v.toFixed(d); }

  function Player(root, run) {
    var self = this;
    this.run = run;
    this.n = run.t.length;
    this.k = 0;
    this.playing = false;
    this.simT = run.t[0];
    this.speed = 1;
    this.drawn = 0;
    this.bodies = run.bodies.map(function (b) {
      return { name: b.name, mesh: mesh(b.shape), rgb: rgb(b.color) };
    });
    // A turning run carries its track and heading; the planar runs keep the views they had.
    this.spatial = !!(run.px && run.py && run.yaw);

    root.classList.add("dicycle-ready");
    el("div", { class: "dp-title", text: run.title }, root);
    var bar = el("div", { class: "dp-bar" }, root);
    this.button = el("button", { type: "button", class: "dp-play", text: "Play" }, bar);
    this.scrub = el("input", { type: "range", min: 0, max: this.n - 1, step: 1, value: 0,
      class: "dp-scrub", "aria-label": "time" }, bar);
    var speedLabel = el("label", { class: "dp-speed", text: "speed " }, bar);
    this.speedSel = el("select", { "aria-label": "playback speed" }, speedLabel);
    SPEEDS.forEach(function (s) {
      var o = el("option", { value: s, text: s + "\u00d7" }, self.speedSel);
      if (s === 1) o.selected = true;
    });
    this.readout = el("div", { class: "dp-readout" }, root);
    var views = el("div", { class: "dp-views" }, root);
    this.view3d = canvas(views, 0.6, 220, 620, "3D view of the transporter");
    this.viewSide = canvas(views, 0.32, 170, 320, "side view of the transporter");
    // The views fill the player's width, on a phone as on a wide screen.
    this.views = views;
    this.fit();
    if (window.ResizeObserver) new ResizeObserver(function () { self.fit(true); }).observe(views);
    else window.addEventListener("resize", function () { self.fit(true); });
    if (this.spatial) this.cameraControls(bar);
    el("div", { class: "dp-note", text: run.geometry + (this.spatial
      ? ". On the ground X is the initial heading, Y to its left, z up; the green line is the axle midpoint's track, the red one the start; the side view is in the vehicle's own frame. Grid every 0.5 m (coarser over a long ride in the orbit view); drag the 3D view to turn the camera."
      : ". x forward, z up; grid and ticks every 0.5 m.") }, root);

    this.button.addEventListener("click", function () { self.playing ? self.pause() : self.play(); });
    this.scrub.addEventListener("input", function () {
      self.pause();
      self.show(parseInt(self.scrub.value, 10));
    });
    this.speedSel.addEventListener("change", function () { self.speed = parseFloat(self.speedSel.value); });
    this.show(0);
  }

  // Follow (keep the vehicle centred) or orbit the whole ride; following, the camera can
  // trail the heading. A drag on the 3D view turns the camera of the view shown.
  Player.prototype.cameraControls = function (bar) {
    var self = this;
    this.ext = G.extent(this.run);
    this.cams = G.views();
    this.follow = true;
    this.trail = false;
    this.pathShown = 0;
    var box = function (cls, text, on) {
      var label = el("label", { class: "dp-cam", text: " " + text }, bar);
      var input = el("input", { type: "checkbox", class: cls }, null);
      input.checked = on;
      label.insertBefore(input, label.firstChild);
      return input;
    };
    this.followBox = box("dp-follow", "follow", true);
    this.trailBox = box("dp-trail", "trail heading", false);
    this.followBox.addEventListener("change", function () {
      self.follow = self.followBox.checked;
      self.trailBox.disabled = !self.follow;
      self.redraw();
    });
    this.trailBox.addEventListener("change", function () { self.trail = self.trailBox.checked; self.redraw(); });
    var c = this.view3d.el, from = null;
    // Sideways drags turn the camera; up and down still scroll the page on a phone.
    c.style.touchAction = "pan-y";
    c.style.cursor = "grab";
    c.addEventListener("pointerdown", function (e) {
      from = [e.clientX, e.clientY];
      if (c.setPointerCapture) c.setPointerCapture(e.pointerId);
    });
    c.addEventListener("pointermove", function (e) {
      if (!from) return;
      var v = self.cams[self.camName()];
      v.az -= (e.clientX - from[0]) * 0.01;
      v.el = Math.min(1.45, Math.max(0.03, v.el + (e.clientY - from[1]) * 0.01));
      from = [e.clientX, e.clientY];
      self.redraw();
    });
    var stop = function () { from = null; };
    c.addEventListener("pointerup", stop);
    c.addEventListener("pointercancel", stop);
  };

  Player.prototype.camName = function () { return this.follow ? (this.trail ? "trail" : "follow") : "orbit"; };

  // Draws the frame shown again (a camera change while paused).
  Player.prototype.redraw = function () { if (!this.playing) this.show(this.k, this.f); };

  Player.prototype.fit = function (redraw) {
    var w = Math.max(200, Math.floor(this.views.clientWidth));
    if (w === this.view3d.w) return;
    this.view3d.fit(w);
    this.viewSide.fit(w);
    if (redraw) this.show(this.k);
  };

  Player.prototype.play = function () {
    var self = this, run = this.run;
    if (this.k >= this.n - 1) { this.k = 0; this.simT = run.t[0]; }
    this.playing = true;
    this.button.textContent = "Pause";
    var last = null;
    function tick(now) {
      if (!self.playing) return;
      if (last !== null) self.simT += Math.min(now - last, 100) / 1000 * self.speed;
      last = now;
      var k = self.index(self.simT);
      var f = k < self.n - 1 ? (self.simT - run.t[k]) / (run.t[k + 1] - run.t[k]) : 0;
      self.show(k, f);
      if (k >= self.n - 1) { self.pause(); self.button.textContent = "Replay"; return; }
      window.requestAnimationFrame(tick);
    }
    window.requestAnimationFrame(tick);
  };

  Player.prototype.pause = function () {
    this.playing = false;
    this.button.textContent = "Play";
  };

  // The last sample at or before t.
  Player.prototype.index = function (t) {
    var ts = this.run.t, lo = 0, hi = this.n - 1;
    if (t >= ts[hi]) return hi;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid; else hi = mid;
    }
    return lo;
  };

  Player.prototype.seek = function (t) { this.pause(); this.show(this.index(t)); };

  // The state a fraction f of the way from sample k to k + 1: linear in t, x, ẋ, θ and
  // positions, normalised-linear in the quaternions, so slow playback stays smooth.
  Player.prototype.frame = function (k, f) {
    var run = this.run, k1 = Math.min(k + 1, this.n - 1);
    var mix = function (a) { return a[k] + f * (a[k1] - a[k]); };
    var p0 = run.poses[k], p1 = run.poses[k1], pose = p0;
    if (f > 0) {
      pose = new Array(p0.length);
      for (var o = 0; o < p0.length; o += 7) {
        for (var i = 0; i < 3; i++) pose[o + i] = p0[o + i] + f * (p1[o + i] - p0[o + i]);
        var sgn = p0[o + 3] * p1[o + 3] + p0[o + 4] * p1[o + 4] + p0[o + 5] * p1[o + 5] + p0[o + 6] * p1[o + 6] < 0 ? -1 : 1;
        var q = [0, 0, 0, 0], n = 0;
        for (i = 0; i < 4; i++) { q[i] = p0[o + 3 + i] + f * (sgn * p1[o + 3 + i] - p0[o + 3 + i]); n += q[i] * q[i]; }
        n = Math.sqrt(n) || 1;
        for (i = 0; i < 4; i++) pose[o + 3 + i] = q[i] / n;
      }
    }
    var fr = { t: mix(run.t), x: mix(run.x), xdot: mix(run.xdot), theta: mix(run.theta), pose: pose };
    if (this.spatial) {
      fr.px = mix(run.px);
      fr.py = mix(run.py);
      fr.yaw = mix(run.yaw);
      if (run.wheel_speed_left) fr.wheels = [mix(run.wheel_speed_left), mix(run.wheel_speed_right)];
    }
    return fr;
  };

  Player.prototype.show = function (k, f) {
    var run = this.run;
    f = f || 0;
    this.k = k;
    this.f = f;
    if (!this.playing) this.simT = run.t[k];
    this.scrub.value = k;
    var fr = this.frame(k, f), v = fr.xdot, th = fr.theta;
    var text = "t = " + fr.t.toFixed(3) + " s   x = " + fixed(fr.x, 4) + " m   \u1e8b = " +
      fixed(v, 4) + " m/s (" + fixed(v * 3.6, 2) + " km/h)   \u03b8 = " + fixed(th, 4) + " rad (" +
      fixed(th * DEG, 2) + "\u00b0)";
    if (run.stop_rule === "handlebar") {
      // The handlebar rule stops on the handlebar angle θ + β, not on θ.
      var hb = th + run.beta;
      text += "   \u03b8 + \u03b2 = " + fixed(hb, 4) + " rad (" + fixed(hb * DEG, 2) +
        "\u00b0; the handlebar rule stops at \u00b190\u00b0)";
    }
    if (this.spatial) {
      text += "\npx = " + fixed(fr.px, 3) + " m   py = " + fixed(fr.py, 3) + " m   yaw \u03c8 = " +
        fixed(fr.yaw, 4) + " rad (" + fixed(fr.yaw * DEG, 1) + "\u00b0)";
      if (fr.wheels) {
        text += "   wheels: left " + fixed(fr.wheels[0], 2) + " rad/s, right " + fixed(fr.wheels[1], 2) + " rad/s";
      }
    }
    if (k === this.n - 1) text += "   end: " + run.end.reason + " at " + run.end.t.toFixed(4) + " s";
    this.readout.textContent = text;
    this.draw3d(fr);
    this.drawSide(fr);
    this.drawn++;
  };

  Player.prototype.draw3dSpatial = function (fr) {
    var c = this.view3d, ctx = c.ctx, name = this.camName();
    var cam = G.camera(name, this.cams[name], fr, this.ext, c.w, c.h);
    G.drawGround(ctx, cam, c.w, c.h);
    this.pathShown = G.drawTrack(ctx, cam, this.run, this.k, fr);
    this.eye = cam.eye;
    drawBodies(ctx, cam, this.bodies, fr.pose);
    ctx.fillStyle = "#3b4252";
    ctx.font = "12px sans-serif";
    var what = { follow: "following", trail: "trailing the heading", orbit: "orbit of the whole ride" }[name];
    ctx.fillText("3D view, " + what + " (green: track, red: start)", 8, 16);
  };

  Player.prototype.draw3d = function (fr) {
    if (this.spatial) return this.draw3dSpatial(fr);
    var c = this.view3d, ctx = c.ctx, run = this.run, x = fr.x;
    ctx.fillStyle = "#f4f6fa";
    ctx.fillRect(0, 0, c.w, c.h);
    var target = [x, 0, 0.7];
    var cam = perspective(add(target, [1.6, -3.4, 1.1]), target, c.h * 1.5, c.w, c.h);
    ctx.strokeStyle = "#c8ced8";
    ctx.lineWidth = 1;
    var x0 = Math.floor((x - 3) * 2) / 2;
    for (var gx = x0; gx <= x + 4; gx += 0.5) line(ctx, cam, [gx, -1.5, 0], [gx, 1.5, 0]);
    for (var gy = -1.5; gy <= 1.5; gy += 0.5) line(ctx, cam, [x0, gy, 0], [x + 4, gy, 0]);
    ctx.strokeStyle = "#bf616a";
    ctx.lineWidth = 2;
    line(ctx, cam, [run.x[0], -1.5, 0], [run.x[0], 1.5, 0]);
    drawBodies(ctx, cam, this.bodies, fr.pose);
    ctx.fillStyle = "#3b4252";
    ctx.font = "12px sans-serif";
    ctx.fillText("3D view (red line: start)", 8, 16);
  };

  Player.prototype.drawSide = function (fr) {
    var c = this.viewSide, ctx = c.ctx, run = this.run, x = fr.x;
    var s = (c.h - 40) / 2.0;
    var cam = side(x, 0, s, c.w, c.h);
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, c.w, c.h);
    ctx.strokeStyle = "#4c566a";
    ctx.lineWidth = 1;
    line(ctx, cam, [x - 10, 0, 0], [x + 10, 0, 0]);
    ctx.fillStyle = "#4c566a";
    ctx.font = "11px sans-serif";
    var half = c.w / 2 / s;
    for (var m = Math.ceil((x - half) * 2) / 2; m <= x + half; m += 0.5) {
      var p = cam.project([m, 0, 0]);
      var whole = Math.abs(m - Math.round(m)) < 1e-9;
      ctx.fillRect(p[0], p[1], 1, whole ? 7 : 4);
      if (whole) ctx.fillText(m.toFixed(0) + " m", p[0] + 2, p[1] + 16);
    }
    ctx.strokeStyle = "#bf616a";
    line(ctx, cam, [run.x[0], 0, 0], [run.x[0], 2, 0]);
    // A turning vehicle is seen in its own frame, its rolled distance along the ticks.
    drawBodies(ctx, cam, this.bodies, this.spatial ? G.vehicleFrame(fr.pose, fr) : fr.pose);
    ctx.fillStyle = "#3b4252";
    ctx.font = "12px sans-serif";
    ctx.fillText(this.spatial ? "side view in the vehicle's frame; ticks: distance rolled"
      : "side view, from the rider's right", 8, 16);
  };

  function mountAll() {
    var roots = document.querySelectorAll(".dicycle-player");
    var players = [];
    for (var i = 0; i < roots.length; i++) {
      var src = document.getElementById(roots[i].getAttribute("data-run"));
      if (!src) throw new Error("dicycle player: no run data for " + roots[i].getAttribute("data-run"));
      players.push(new Player(roots[i], JSON.parse(src.textContent)));
    }
    window.dicycle = { players: players };
    if (window.location.hash === "#autoplay") players.forEach(function (p) { p.play(); });
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", mountAll);
  else mountAll();
})();
