// dicycle player: replays one run in a 3D view and a side view, from the poses embedded
// in the page (docs/formats.md, "Animation"). Plain JavaScript and Canvas 2D: no
// libraries, no network. Each <div class="dicycle-player" data-run="ID"> gets the run in
// <script type="application/json" id="ID">.
(function () {
  "use strict";

  var DEG = 180 / Math.PI;
  var SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4];

  // --- geometry -------------------------------------------------------------------

  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }
  function unit(a) { var n = Math.sqrt(dot(a, a)) || 1; return scale(a, 1 / n); }

  // v rotated by the unit quaternion q = [w, x, y, z].
  function rotate(q, v) {
    var w = q[0], u = [q[1], q[2], q[3]];
    var t = scale(cross(u, v), 2);
    return add(add(v, scale(t, w)), cross(u, t));
  }

  // Meshes in the body frame: vertices and faces wound counter-clockwise seen from
  // outside. A face with `mark` is drawn darker, so that a spinning wheel shows it.
  function cuboid(lx, ly, lz) {
    var v = [];
    for (var i = 0; i < 8; i++) {
      v.push([(i & 1 ? 0.5 : -0.5) * lx, (i & 2 ? 0.5 : -0.5) * ly, (i & 4 ? 0.5 : -0.5) * lz]);
    }
    var f = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    return { v: v, f: f.map(function (i) { return { i: i, mark: false }; }) };
  }

  function basis(axis) {
    var a = unit(axis);
    var helper = Math.abs(a[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
    var b = unit(cross(a, helper));
    return [a, b, cross(a, b)];
  }

  function cylinder(r, h, axis, n) {
    var e = basis(axis), v = [], f = [];
    for (var k = 0; k < n; k++) {
      var c = Math.cos(2 * Math.PI * k / n), s = Math.sin(2 * Math.PI * k / n);
      var rim = add(scale(e[1], r * c), scale(e[2], r * s));
      v.push(add(rim, scale(e[0], -h / 2)), add(rim, scale(e[0], h / 2)));
    }
    var top = [], bottom = [];
    for (k = 0; k < n; k++) {
      var k1 = (k + 1) % n;
      f.push({ i: [2 * k, 2 * k1, 2 * k1 + 1, 2 * k + 1], mark: k % 6 === 0 });
      top.push(2 * k + 1);
      bottom.unshift(2 * k);
    }
    f.push({ i: top, mark: false }, { i: bottom, mark: false });
    return { v: v, f: f };
  }

  function glyph(r) {
    // An octahedron: a general body has no drawn shape, only a marker at its frame.
    var v = [[r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0], [0, 0, r], [0, 0, -r]];
    var f = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
    return { v: v, f: f.map(function (i) { return { i: i, mark: false }; }) };
  }

  // A latitude-longitude sphere (the sketch's head).
  function sphere(r, n) {
    var v = [], f = [], rows = n / 2;
    for (var i = 0; i <= rows; i++) {
      var a = Math.PI * i / rows;
      for (var k = 0; k < n; k++) {
        var b = 2 * Math.PI * k / n;
        v.push([r * Math.sin(a) * Math.cos(b), r * Math.sin(a) * Math.sin(b), r * Math.cos(a)]);
      }
    }
    for (i = 0; i < rows; i++) {
      for (k = 0; k < n; k++) {
        var k1 = (k + 1) % n;
        f.push({ i: [i * n + k, (i + 1) * n + k, (i + 1) * n + k1, i * n + k1], mark: false });
      }
    }
    return { v: v, f: f };
  }

  function mesh(shape) {
    if (shape.kind === "cuboid") return cuboid(shape.lx, shape.ly, shape.lz);
    if (shape.kind === "sphere") return sphere(shape.radius, 16);
    if (shape.kind === "cylinder") return cylinder(shape.radius, shape.height, shape.axis, 24);
    return glyph(Math.max(shape.radius || 0.05, 0.02));
  }

  function rgb(hex) {
    var m = /^#([0-9a-f]{6})$/i.exec(hex || "");
    var n = m ? parseInt(m[1], 16) : 0x888888;
    return [(n >> 16) & 255, (n >> 8) & 255, n & 255];
  }

  function shade(c, k) {
    return "rgb(" + Math.round(c[0] * k) + "," + Math.round(c[1] * k) + "," + Math.round(c[2] * k) + ")";
  }

  // --- cameras --------------------------------------------------------------------

  // A camera maps a world point to [screen x, screen y, depth].
  function perspective(eye, target, focal, w, h) {
    var f = unit(sub(target, eye));
    var r = unit(cross(f, [0, 0, 1]));
    var u = cross(r, f);
    return {
      eye: eye,
      view: function (p) { return unit(sub(p, eye)); },
      project: function (p) {
        var d = sub(p, eye), z = Math.max(dot(d, f), 1e-3);
        return [w / 2 + focal * dot(d, r) / z, h / 2 - focal * dot(d, u) / z, z];
      }
    };
  }

  // Seen from -y (the rider's right): x to the right, z up.
  function side(x0, z0, s, w, h) {
    return {
      view: function () { return [0, 1, 0]; },
      project: function (p) { return [w / 2 + (p[0] - x0) * s, h - 24 - (p[2] - z0) * s, p[1]]; }
    };
  }

  var LIGHT = unit([0.4, -0.6, 0.9]);

  // Painter's algorithm over every body's faces: back faces culled, far faces first.
  function drawBodies(ctx, cam, bodies, pose) {
    var faces = [];
    for (var b = 0; b < bodies.length; b++) {
      var body = bodies[b], o = 7 * b;
      var pos = [pose[o], pose[o + 1], pose[o + 2]];
      var q = [pose[o + 3], pose[o + 4], pose[o + 5], pose[o + 6]];
      var world = body.mesh.v.map(function (v) { return add(rotate(q, v), pos); });
      var screen = world.map(cam.project);
      for (var j = 0; j < body.mesh.f.length; j++) {
        var face = body.mesh.f[j], idx = face.i;
        var p0 = world[idx[0]], p1 = world[idx[1]], p2 = world[idx[2]];
        var n = unit(cross(sub(p1, p0), sub(p2, p0)));
        if (dot(n, cam.view(p0)) >= 0) continue;
        var depth = 0;
        for (var k = 0; k < idx.length; k++) depth += screen[idx[k]][2];
        var light = 0.45 + 0.55 * Math.max(0, dot(n, LIGHT));
        faces.push({ pts: idx.map(function (i) { return screen[i]; }), depth: depth / idx.length,
          fill: shade(body.rgb, face.mark ? light * 0.55 : light) });
      }
    }
    faces.sort(function (a, b) { return b.depth - a.depth; });
    for (var i = 0; i < faces.length; i++) {
      var pts = faces[i].pts;
      ctx.beginPath();
      ctx.moveTo(pts[0][0], pts[0][1]);
      for (var m = 1; m < pts.length; m++) ctx.lineTo(pts[m][0], pts[m][1]);
      ctx.closePath();
      ctx.fillStyle = faces[i].fill;
      ctx.strokeStyle = faces[i].fill;
      ctx.lineWidth = 0.6;
      ctx.fill();
      ctx.stroke();
    }
  }

  function line(ctx, cam, a, b) {
    var p = cam.project(a), q = cam.project(b);
    ctx.beginPath();
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
    ctx.stroke();
  }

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
    el("div", { class: "dp-note", text: run.geometry + ". x forward, z up; grid and ticks every 0.5 m." }, root);

    this.button.addEventListener("click", function () { self.playing ? self.pause() : self.play(); });
    this.scrub.addEventListener("input", function () {
      self.pause();
      self.show(parseInt(self.scrub.value, 10));
    });
    this.speedSel.addEventListener("change", function () { self.speed = parseFloat(self.speedSel.value); });
    this.show(0);
  }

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
    return { t: mix(run.t), x: mix(run.x), xdot: mix(run.xdot), theta: mix(run.theta), pose: pose };
  };

  Player.prototype.show = function (k, f) {
    var run = this.run;
    f = f || 0;
    this.k = k;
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
    if (k === this.n - 1) text += "   end: " + run.end.reason + " at " + run.end.t.toFixed(4) + " s";
    this.readout.textContent = text;
    this.draw3d(fr);
    this.drawSide(fr);
    this.drawn++;
  };

  Player.prototype.draw3d = function (fr) {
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
    drawBodies(ctx, cam, this.bodies, fr.pose);
    ctx.fillStyle = "#3b4252";
    ctx.font = "12px sans-serif";
    ctx.fillText("side view, from the rider's right", 8, 16);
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
