// dicycle's one 3D viewer (three.js): the report's players, `simulate --animate` pages and
// the lab draw runs with it. A run is the JSON of docs/formats.md, "Animation": samples
// (t, x, ẋ, θ), the bodies' shapes and every body's pose per sample, and for a spatial run
// the track (px, py), yaw and wheel rates. World frame: x forward (the initial heading),
// y to the left, z up, metres.
//   new Viewer(root, run)        a player: play/pause, scrub, speed, cameras, read-outs
//   new Viewer(root, run, {live: true})  no timeline: the lab's Ride sets poses itself
//   viewer.setRun(run)           a new run in the same view (the lab's re-simulation)
// mountAll() mounts a player on every <div class="dicycle-player" data-run="ID"> with the
// run in <script type="application/json" id="ID">, as window.dicycle.players.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const DEG = 180 / Math.PI;
const SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4];
const SKY = 0xf4f6fa, EARTH = 0xe4e8e1, GRID = 0xb4bcc6, TRACK = 0x2a9d8f, START = 0xbf616a;
// Cameras: `follow` keeps the vehicle centred from where the old player sat (offset
// [1.6, -3.4, 1.1] m from the followed point), `trail` sits behind the rider and turns with
// the heading (spatial runs), `orbit` looks at the whole run, `side` from the rider's right.
const FOLLOW = new THREE.Vector3(1.6, -3.4, 1.1);
const TRAIL = new THREE.Vector3(-4.2, -1.5, 1.6);
const SIDE = new THREE.Vector3(0, -4.2, 0.2);
const HEIGHT = 0.7; // the followed point above the axle midpoint, m

function el(tag, attrs, parent) {
  const e = document.createElement(tag);
  for (const k in attrs) if (k === "text") e.textContent = attrs[k]; else e.setAttribute(k, attrs[k]);
  if (parent) parent.appendChild(e);
  return e;
}

// A machine without a GPU draws WebGL on the CPU (SwiftShader, llvmpipe), where every
// pixel costs: there the viewer renders without multisampling, at one pixel per CSS pixel,
// with a coarser shadow map, so that a redraw stays within a frame (docs/decisions.md).
// `?gl=full` in the page's URL keeps full quality anyway.
let software = null;
function softwareGL() {
  if (software !== null) return software;
  software = false;
  if (/[?&]gl=full\b/.test(window.location.search)) return software;
  try {
    const gl = document.createElement("canvas").getContext("webgl2");
    if (!gl) return software;
    const info = gl.getExtension("WEBGL_debug_renderer_info");
    software = /swiftshader|llvmpipe|softpipe|software/i.test(String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER)));
    const lose = gl.getExtension("WEBGL_lose_context");
    if (lose) lose.loseContext();
  } catch (e) {
    software = false;
  }
  return software;
}

function signed(v, d) { return (v >= 0 ? "+" : "") + v.toFixed(d); }

// Three's cylinders run along +y: the rotation that takes +y to `axis`.
function alongAxis(axis) {
  const a = new THREE.Vector3(axis[0], axis[1], axis[2]).normalize();
  return new THREE.Quaternion().setFromUnitVectors(new THREE.Vector3(0, 1, 0), a);
}

// One body's meshes in its own frame, with materials from `material(…)`. A
// wheel-sized cylinder carries a darker spoke on each face, so that it shows its spin.
function bodyObject(body, material) {
  const s = body.shape || {};
  const color = new THREE.Color(/^#[0-9a-f]{6}$/i.test(body.color || "") ? body.color : "#888888");
  const mat = material(color, 0.65, 0.05);
  const group = new THREE.Group();
  group.name = body.name;
  let geo;
  if (s.kind === "cuboid") geo = new THREE.BoxGeometry(s.lx, s.ly, s.lz);
  else if (s.kind === "sphere") geo = new THREE.SphereGeometry(s.radius, 24, 16);
  else if (s.kind === "cylinder") geo = new THREE.CylinderGeometry(s.radius, s.radius, s.height, 32);
  else geo = new THREE.OctahedronGeometry(Math.max(s.radius || 0.05, 0.02));
  const mesh = new THREE.Mesh(geo, mat);
  mesh.castShadow = true;
  mesh.receiveShadow = true;
  if (s.kind === "cylinder") {
    mesh.quaternion.copy(alongAxis(s.axis || [0, 0, 1]));
    if (s.radius >= 0.05) {
      const dark = material(color.clone().multiplyScalar(0.45), 0.8, 0);
      const spoke = new THREE.Mesh(new THREE.BoxGeometry(1.9 * s.radius, s.height * 1.02, 0.18 * s.radius), dark);
      mesh.add(spoke);
    }
  }
  group.add(mesh);
  return group;
}

// The ground's texture: one 0.5 m square, a line along two of its edges.
function gridTexture(renderer) {
  const c = document.createElement("canvas");
  c.width = c.height = 128;
  const g = c.getContext("2d");
  g.fillStyle = "#" + EARTH.toString(16);
  g.fillRect(0, 0, 128, 128);
  g.fillStyle = "#" + GRID.toString(16);
  g.fillRect(0, 0, 128, 3);
  g.fillRect(0, 0, 3, 128);
  const t = Object.assign(new THREE.CanvasTexture(c), { colorSpace: THREE.SRGBColorSpace, wrapS: THREE.RepeatWrapping, wrapT: THREE.RepeatWrapping });
  t.repeat.set(4000, 4000);
  // Anisotropic sampling is what a software ground costs most (SwiftShader: 16× took the
  // lab's redraw from about 0.35 s to 0.7 s on a loaded 2-core machine).
  t.anisotropy = software ? 1 : renderer.capabilities.getMaxAnisotropy();
  return t;
}

// A flat strip `width` wide along points [x, y] at height z, unlit: the track and the
// start line (WebGL draws lines one pixel wide). Six vertices per segment, in a buffer that
// doubles when full, so that a live ride's track grows by a segment a frame (one small
// buffer upload) and a player's is drawn up to the frame shown by its draw range.
class Ribbon {
  constructor(width, material, z, cap) {
    Object.assign(this, { width, z, points: 0, segs: 0, cap: 0, x: 0, y: 0, mesh: new THREE.Mesh(undefined, material) });
    this.grow(Math.max(cap, 1));
  }

  grow(cap) {
    const v = new Float32Array(18 * cap);
    if (this.v) { v.set(this.v.subarray(0, 18 * this.segs)); this.mesh.geometry.dispose(); }
    Object.assign(this, { v, cap });
    this.attr = new THREE.BufferAttribute(v, 3).setUsage(THREE.DynamicDrawUsage);
    this.mesh.geometry = new THREE.BufferGeometry().setAttribute("position", this.attr);
    this.mesh.geometry.setDrawRange(0, 6 * this.segs);
  }

  // The next point; one closer than `min` m to the last is left out. Returns whether it was added.
  add(bx, by, min) {
    const ax = this.x, ay = this.y, len = Math.hypot(bx - ax, by - ay);
    if (this.points > 0 && len < (min || 0)) return false;
    this.x = bx; this.y = by;
    if (this.points++ === 0) return true;
    if (this.segs === this.cap) this.grow(2 * this.cap);
    const w = this.width / 2, nx = -(by - ay) / (len || 1) * w, ny = (bx - ax) / (len || 1) * w, z = this.z;
    this.v.set([ax - nx, ay - ny, z, bx - nx, by - ny, z, bx + nx, by + ny, z,
      ax - nx, ay - ny, z, bx + nx, by + ny, z, ax + nx, ay + ny, z], 18 * this.segs);
    this.attr.addUpdateRange(18 * this.segs, 18);
    this.attr.needsUpdate = true;
    this.show(++this.segs);
    return true;
  }

  // Draws the first k segments (all: k = this.segs).
  show(k) { this.mesh.geometry.setDrawRange(0, 6 * Math.min(k, this.segs)); }

  dispose() { this.mesh.geometry.dispose(); }
}

// The extent of a run on the ground: centre and half sizes of its box, in m.
function extent(run) {
  const xs = run.px || run.x, ys = run.py || null;
  let x0 = Infinity, x1 = -Infinity, y0 = 0, y1 = 0;
  for (let i = 0; i < xs.length; i++) {
    x0 = Math.min(x0, xs[i]); x1 = Math.max(x1, xs[i]);
    if (ys) { y0 = Math.min(y0, ys[i]); y1 = Math.max(y1, ys[i]); }
  }
  return { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, hx: (x1 - x0) / 2, hy: (y1 - y0) / 2 };
}

export class Viewer {
  constructor(root, run, opts) {
    this.opts = opts || {};
    this.root = root;
    this.k = 0;
    this.f = 0;
    this.playing = false;
    this.speed = 1;
    this.drawn = 0;
    this.view = "follow";
    root.classList.add("dicycle-player", "dicycle-ready");
    this.titleEl = el("div", { class: "dp-title" }, root);
    this.bar = el("div", { class: "dp-bar" }, root);
    if (!this.opts.live) this.timeline();
    const camLabel = el("label", { class: "dp-cam", text: "camera " }, this.bar);
    this.camSel = el("select", { class: "dp-camera", "aria-label": "camera" }, camLabel);
    this.readout = el("div", { class: "dp-readout" }, root);
    // Live, the page writes its own read-out from the server's frames.
    this.readout.hidden = !!this.opts.live;
    this.views = el("div", { class: "dp-views" }, root);
    this.note = el("div", { class: "dp-note" }, root);
    this.build();
    this.camSel.addEventListener("change", () => { this.setView(this.camSel.value); });
    this.setRun(run);
    if (window.ResizeObserver) new ResizeObserver(() => this.fit()).observe(this.views);
    else window.addEventListener("resize", () => this.fit());
  }

  timeline() {
    this.button = el("button", { type: "button", class: "dp-play", text: "Play" }, this.bar);
    this.scrub = el("input", { type: "range", min: 0, max: 1, step: 1, value: 0, class: "dp-scrub", "aria-label": "time" }, this.bar);
    const speedLabel = el("label", { class: "dp-speed", text: "speed " }, this.bar);
    this.speedSel = el("select", { "aria-label": "playback speed" }, speedLabel);
    for (const s of SPEEDS) {
      const o = el("option", { value: s, text: s + "\u00d7" }, this.speedSel);
      if (s === 1) o.selected = true;
    }
    this.button.addEventListener("click", () => { if (this.playing) this.pause(); else this.play(); });
    this.scrub.addEventListener("input", () => { this.pause(); this.show(parseInt(this.scrub.value, 10)); });
    this.speedSel.addEventListener("change", () => { this.speed = parseFloat(this.speedSel.value); });
  }

  // The renderer, lights, ground, grid, track and cameras: made once per viewer.
  build() {
    const soft = softwareGL();
    const r = new THREE.WebGLRenderer({ antialias: !soft, preserveDrawingBuffer: true });
    r.setPixelRatio(soft ? 1 : window.devicePixelRatio || 1);
    r.shadowMap.enabled = true;
    r.shadowMap.type = soft ? THREE.BasicShadowMap : THREE.PCFShadowMap;
    this.software = soft;
    r.domElement.setAttribute("aria-label", "3D view of the transporter");
    this.views.appendChild(r.domElement);
    this.renderer = r;
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(SKY);
    this.fog = new THREE.Fog(SKY, 30, 120);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f80, 1.4));
    const sun = new THREE.DirectionalLight(0xffffff, 2.2);
    sun.castShadow = true;
    sun.shadow.mapSize.set(soft ? 512 : 1024, soft ? 512 : 1024);
    Object.assign(sun.shadow.camera, { left: -4, right: 4, top: 4, bottom: -4, near: 0.1, far: 30 });
    sun.shadow.bias = -0.0005;
    scene.add(sun, sun.target);
    this.sun = sun;
    // The ground, 2 km square, a grid line every 0.5 m painted on it (mipmapped, so the
    // far grid fades instead of shimmering); it takes the bodies' shadows. In 10 m cells:
    // one quad clipped by the near plane loses the depth precision the track needs.
    const ground = new THREE.Mesh(new THREE.PlaneGeometry(2000, 2000, 200, 200),
      new THREE.MeshStandardMaterial({ map: gridTexture(r), roughness: 1 }));
    ground.receiveShadow = true;
    scene.add(ground);
    this.scene = scene;
    this.camera = new THREE.PerspectiveCamera(40, 16 / 9, 0.05, 400);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, r.domElement);
    this.controls.maxPolarAngle = Math.PI / 2 - 0.02;
    this.controls.addEventListener("change", () => this.render());
    this.target = new THREE.Vector3();
    // Materials by colour, kept across runs: a disposed material's shader program is
    // recompiled by the next one that needs it, a second on a software GL.
    const mats = new Map(), kept = (key, make) => mats.get(key) || mats.set(key, make()).get(key);
    this.material = (color, roughness, metalness) => kept([color.getHexString(), roughness, metalness].join(),
      () => new THREE.MeshStandardMaterial({ color, roughness, metalness }));
    this.flat = (color) => kept(color, () => new THREE.MeshBasicMaterial({ color, side: THREE.DoubleSide,
      polygonOffset: true, polygonOffsetFactor: -2, polygonOffsetUnits: -2 }));
  }

  // A new run: new bodies when they differ, the track, the time line and the camera menu.
  setRun(run) {
    this.run = run;
    this.n = run.t.length;
    this.spatial = !!(run.px && run.py && run.yaw);
    this.titleEl.textContent = run.title || "";
    // The lab's re-runs mostly keep their bodies: their meshes stay, and so do their buffers.
    const shapes = JSON.stringify(run.bodies);
    if (shapes !== this.shapes) {
      if (this.bodies) for (const b of this.bodies) { this.scene.remove(b); b.traverse((o) => o.geometry && o.geometry.dispose()); }
      this.bodies = run.bodies.map((b) => bodyObject(b, this.material));
      for (const b of this.bodies) this.scene.add(b);
      this.shapes = shapes;
    }
    this.trackLines(run);
    const views = this.spatial ? ["follow", "trail", "orbit", "side"] : ["follow", "orbit", "side"];
    const names = { follow: "follow", trail: "trail heading", orbit: "orbit (whole run)", side: "side" };
    if (this.camSel.options.length !== views.length) {
      this.camSel.textContent = "";
      for (const v of views) el("option", { value: v, text: names[v] }, this.camSel);
    }
    if (!views.includes(this.view)) this.view = "follow";
    this.camSel.value = this.view;
    if (this.scrub) this.scrub.max = this.n - 1;
    this.ext = extent(run);
    this.note.textContent = (run.geometry || "") + (this.spatial
      ? ". On the ground x is the initial heading, y to its left, z up; the green line is the axle midpoint's track, the red one the start. Grid every 0.5 m; drag the view to turn the camera, scroll to zoom."
      : ". x forward, z up; the red line is the start; grid every 0.5 m; drag the view to turn the camera, scroll to zoom.");
    this.fit();
    this.scene.fog = this.view === "orbit" ? null : this.fog;
    this.placeCamera(true);
    this.show(Math.min(this.k, this.n - 1));
  }

  // The start line and, for a spatial run, the track: every sample of a player's run (one
  // segment a sample, drawn up to the frame shown), a live ride's points so far (grown by live()).
  trackLines(run) {
    for (const o of [this.track, this.start]) if (o) { this.scene.remove(o.mesh); o.dispose(); }
    const x0 = this.spatial ? run.px[0] : run.x[0], y0 = this.spatial ? run.py[0] : 0;
    const a = this.spatial ? run.yaw[0] : 0;
    const n = [-Math.sin(a) * 1.5, Math.cos(a) * 1.5];
    this.start = new Ribbon(0.03, this.flat(START), 0.004, 1);
    this.start.add(x0 - n[0], y0 - n[1]);
    this.start.add(x0 + n[0], y0 + n[1]);
    this.scene.add(this.start.mesh);
    this.track = null;
    if (!this.spatial) return;
    // 6 cm wide by the vehicle; seen from afar (orbit) as wide as a few pixels.
    const e = extent(run), far = this.view === "orbit" ? 0.004 * (Math.max(e.hx, e.hy) + 2) : 0;
    const m = run.px.length;
    this.track = new Ribbon(Math.max(0.06, far), this.flat(TRACK), 0.006, this.opts.live ? Math.max(1024, 2 * m) : m - 1);
    for (let i = 0; i < m; i++) this.track.add(run.px[i], run.py[i]);
    this.scene.add(this.track.mesh);
  }

  // A live frame (the lab's Ride): a spatial one extends the track by the places [px, py]
  // passed since the last (points 1 cm apart at least, kept in the run so that a change of
  // camera redraws them) and the frame's own, then one render.
  live(fr, passed) {
    for (const [x, y] of (passed || []).concat([[fr.px, fr.py]])) {
      if (this.track && this.track.add(x, y, 0.01)) { this.run.px.push(x); this.run.py.push(y); }
    }
    this.pathShown = this.track ? this.track.points : 0;
    this.draw(fr, false);
  }

  fit() {
    const w = Math.max(200, Math.floor(this.views.clientWidth));
    const h = Math.round(Math.min(620, Math.max(220, w * 0.6)));
    if (w === this.w && h === this.h) return;
    this.w = w;
    this.h = h;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    if (this.fr) this.render();
  }

  setView(name) {
    const wasOrbit = this.view === "orbit";
    this.view = name;
    if (this.opts.live) this.ext = extent(this.run);
    if (wasOrbit !== (name === "orbit")) {
      this.trackLines(this.run);
      if (this.opts.live) this.pathShown = this.track ? this.track.points : 0; else this.show(this.k, this.f);
    }
    // Fog hides the far ground near the horizon; the orbit view of a long ride sits past it.
    this.scene.fog = name === "orbit" ? null : this.fog;
    this.placeCamera(true);
    if (this.fr) this.follow(this.fr, true);
    this.render();
  }

  // Where the camera goes for the view shown; `reset` forgets the user's orbit.
  placeCamera(reset) {
    if (!reset) return;
    const e = this.ext;
    if (this.view === "orbit") {
      const size = Math.max(e.hx, e.hy) + 2;
      const dist = size / Math.tan(THREE.MathUtils.degToRad(this.camera.fov / 2)) * 1.1;
      this.target.set(e.cx, e.cy, 0.4);
      this.camera.position.set(e.cx + 0.35 * dist, e.cy - 0.75 * dist, 0.6 * dist);
    }
    this.offset = null;
  }

  // The followed point: the axle midpoint raised by HEIGHT.
  followed(fr) {
    return this.spatial ? new THREE.Vector3(fr.px, fr.py, HEIGHT) : new THREE.Vector3(fr.x, 0, HEIGHT);
  }

  // Moves the camera with the vehicle, keeping the user's orbit offset (follow, side,
  // trail) or the whole-run view (orbit).
  follow(fr, fresh) {
    const p = this.followed(fr);
    if (this.view !== "orbit") {
      if (!this.offset || fresh) {
        const base = this.view === "side" ? SIDE : this.view === "trail" ? TRAIL : FOLLOW;
        this.offset = base.clone();
      } else {
        this.offset.copy(this.camera.position).sub(this.controls.target);
      }
      let off = this.offset.clone();
      if (this.view === "trail") {
        if (!fresh && this.lastYaw !== undefined) off.applyAxisAngle(new THREE.Vector3(0, 0, 1), fr.yaw - this.lastYaw);
        else off.applyAxisAngle(new THREE.Vector3(0, 0, 1), fr.yaw || 0);
        this.lastYaw = fr.yaw;
      }
      this.controls.target.copy(p);
      this.camera.position.copy(p).add(off);
    } else {
      this.controls.target.copy(this.target);
      if (fresh) this.camera.lookAt(this.target);
    }
    // The sun's shadow box goes with the vehicle.
    this.sun.target.position.set(p.x, p.y, 0);
    this.sun.position.set(p.x + 3, p.y - 4, 8);
    this.controls.update();
  }

  play() {
    if (this.k >= this.n - 1) { this.k = 0; this.f = 0; }
    this.playing = true;
    this.simT = this.run.t[this.k];
    this.button.textContent = "Pause";
    let last = null;
    const tick = (now) => {
      if (!this.playing) return;
      // A frame over 0.25 s (a hidden tab) does not jump the run.
      if (last !== null) this.simT += Math.min(0.25, (now - last) / 1000) * this.speed;
      last = now;
      const ts = this.run.t;
      if (this.simT >= ts[this.n - 1]) { this.show(this.n - 1); this.pause(); return; }
      const k = this.index(this.simT);
      const f = ts[k + 1] > ts[k] ? (this.simT - ts[k]) / (ts[k + 1] - ts[k]) : 0;
      this.show(k, f);
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  pause() {
    this.playing = false;
    if (this.button) this.button.textContent = "Play";
  }

  // The last sample at or before t.
  index(t) {
    const ts = this.run.t;
    let lo = 0, hi = this.n - 1;
    if (t >= ts[hi]) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid; else hi = mid;
    }
    return lo;
  }

  seek(t) { this.pause(); this.show(this.index(t)); }

  // The state a fraction f of the way from sample k to k + 1: linear in t, x, ẋ, θ and
  // positions, normalised-linear in the quaternions, so slow playback stays smooth.
  frame(k, f) {
    const run = this.run, k1 = Math.min(k + 1, this.n - 1);
    const mix = (a) => a[k] + f * (a[k1] - a[k]);
    const p0 = run.poses[k], p1 = run.poses[k1];
    let pose = p0;
    if (f > 0) {
      pose = new Array(p0.length);
      for (let o = 0; o < p0.length; o += 7) {
        for (let i = 0; i < 3; i++) pose[o + i] = p0[o + i] + f * (p1[o + i] - p0[o + i]);
        const dot = p0[o + 3] * p1[o + 3] + p0[o + 4] * p1[o + 4] + p0[o + 5] * p1[o + 5] + p0[o + 6] * p1[o + 6];
        const sgn = dot < 0 ? -1 : 1;
        let n = 0;
        for (let i = 0; i < 4; i++) { pose[o + 3 + i] = p0[o + 3 + i] + f * (sgn * p1[o + 3 + i] - p0[o + 3 + i]); n += pose[o + 3 + i] ** 2; }
        n = Math.sqrt(n) || 1;
        for (let i = 0; i < 4; i++) pose[o + 3 + i] /= n;
      }
    }
    const fr = { t: mix(run.t), x: mix(run.x), xdot: mix(run.xdot), theta: mix(run.theta), pose };
    if (this.spatial) {
      fr.px = mix(run.px);
      fr.py = mix(run.py);
      fr.yaw = mix(run.yaw);
      if (run.wheel_speed_left) fr.wheels = [mix(run.wheel_speed_left), mix(run.wheel_speed_right)];
    }
    return fr;
  }

  show(k, f) {
    f = f || 0;
    this.k = k;
    this.f = f;
    if (!this.playing) this.simT = this.run.t[k];
    if (this.scrub) this.scrub.value = k;
    const fr = this.frame(k, f);
    // Six vertices a segment: the track up to sample k.
    if (this.track) this.track.show(k);
    this.pathShown = this.track ? k + 1 : 0;
    let text = this.text(fr);
    if (k === this.n - 1) text += "   end: " + this.run.end.reason + " at " + this.run.end.t.toFixed(4) + " s";
    this.readout.textContent = text;
    this.draw(fr, this.drawn === 0);
  }

  // Poses and camera for frame `fr`, then one render.
  draw(fr, fresh) {
    const pose = fr.pose;
    for (let b = 0; b < this.bodies.length; b++) {
      const o = 7 * b;
      this.bodies[b].position.set(pose[o], pose[o + 1], pose[o + 2]);
      this.bodies[b].quaternion.set(pose[o + 4], pose[o + 5], pose[o + 6], pose[o + 3]);
    }
    this.fr = fr;
    this.follow(fr, fresh);
    this.render();
    this.drawn++;
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }

  // Resolves once the GPU has run what was drawn so far (WebGL 2's fence, polled a frame at a time).
  finished() {
    const gl = this.renderer.getContext();
    if (!gl.fenceSync) return Promise.resolve();
    const sync = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
    gl.flush();
    return new Promise((done) => {
      const poll = () => { if (gl.clientWaitSync(sync, 0, 0) === gl.TIMEOUT_EXPIRED) requestAnimationFrame(poll); else { gl.deleteSync(sync); done(); } };
      poll();
    });
  }

  text(fr) {
    const run = this.run, v = fr.xdot, th = fr.theta;
    let text = "t = " + fr.t.toFixed(3) + " s   x = " + signed(fr.x, 4) + " m   \u1e8b = " + signed(v, 4) +
      " m/s (" + signed(v * 3.6, 2) + " km/h)   \u03b8 = " + signed(th, 4) + " rad (" + signed(th * DEG, 2) + "\u00b0)";
    if (run.stop_rule === "handlebar") {
      // The handlebar rule stops on the handlebar angle θ + β, not on θ.
      const hb = th + run.beta;
      text += "   \u03b8 + \u03b2 = " + signed(hb, 4) + " rad (" + signed(hb * DEG, 2) + "\u00b0; the handlebar rule stops at \u00b190\u00b0)";
    }
    if (this.spatial) {
      text += "\npx = " + signed(fr.px, 3) + " m   py = " + signed(fr.py, 3) + " m   yaw \u03c8 = " + signed(fr.yaw, 4) +
        " rad (" + signed(fr.yaw * DEG, 1) + "\u00b0)";
      if (fr.wheels) text += "   wheels: left " + signed(fr.wheels[0], 2) + " rad/s, right " + signed(fr.wheels[1], 2) + " rad/s";
    }
    return text;
  }
}

export function mountAll() {
  const players = [];
  for (const root of document.querySelectorAll(".dicycle-player")) {
    const src = document.getElementById(root.getAttribute("data-run"));
    if (!src) throw new Error("dicycle viewer: no run data for " + root.getAttribute("data-run"));
    players.push(new Viewer(root, JSON.parse(src.textContent)));
  }
  window.dicycle = { players };
  if (window.location.hash === "#autoplay") for (const p of players) p.play();
  return players;
}
