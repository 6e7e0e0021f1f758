// dicycle player, part 1 of 3: geometry, meshes, cameras and drawing on Canvas 2D, shared
// by the planar and the spatial views (ground.js, player.js). One global, dicycleScene.
var dicycleScene = (function () {
  "use strict";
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
      depth: function (p) { return dot(sub(p, eye), f); },
      // Screen row of the ground's horizon (the camera never rolls).
      horizon: h / 2 + focal * f[2] / Math.sqrt(Math.max(1 - f[2] * f[2], 1e-9)),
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

  // Adds the polyline through pts to the current path, cut at the camera's near plane:
  // a long ground track or grid line can pass behind a camera that follows the vehicle.
  // Returns how many of the points lie in front of it.
  function polyline(ctx, cam, pts) {
    var NEAR = 0.05, open = false, shown = 0;
    var d0 = pts.length ? cam.depth(pts[0]) : 0;
    if (d0 >= NEAR) shown++;
    for (var i = 1; i < pts.length; i++) {
      var a = pts[i - 1], b = pts[i], d1 = cam.depth(b);
      if (d1 >= NEAR) shown++;
      if (d0 < NEAR && d1 < NEAR) { open = false; d0 = d1; continue; }
      if (d0 < NEAR) a = add(a, scale(sub(b, a), (NEAR - d0) / (d1 - d0)));
      if (d1 < NEAR) b = add(b, scale(sub(a, b), (NEAR - d1) / (d0 - d1)));
      if (!open) { var p = cam.project(a); ctx.moveTo(p[0], p[1]); }
      var q = cam.project(b);
      ctx.lineTo(q[0], q[1]);
      open = d1 >= NEAR;
      d0 = d1;
    }
    return shown;
  }

  // The Hamilton product a b of quaternions [w, x, y, z].
  function qmul(a, b) {
    return [a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
      a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
      a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
      a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]];
  }

  function line(ctx, cam, a, b) {
    var p = cam.project(a), q = cam.project(b);
    ctx.beginPath();
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
    ctx.stroke();
  }

  return {
    add: add, sub: sub, scale: scale, dot: dot, cross: cross, unit: unit, rotate: rotate,
    mesh: mesh, rgb: rgb, perspective: perspective, side: side, drawBodies: drawBodies,
    line: line, polyline: polyline, qmul: qmul
  };
})();
