// The viewer's run for a planar simulation the server sent as channels only: a
// transporter and rider sized from the wheel radius R and L_G, as the CLI's
// `simulate --animate` draws the analytic models (src/output/animate.rs, Scene::schematic):
// wheels rolling by ψ = x/R under a base, the column, bar and rider leaning at θ + β.
// Used until /api/simulate returns the animation's bodies and poses itself.
const Y = [0, 1, 0], Z = [0, 0, 1];

function cyl(radius, height, axis) { return { kind: "cylinder", radius, height, axis }; }

// The parts: [name, colour, shape, frame (base | wheel | lean), centre from the axle].
function parts(r, track, h) {
  const gx = 0.12 * h, gz = 0.56 * h, sy = 0.12 * h, sz = 0.79 * h, leg = 0.48 * h;
  const out = [
    ["base", "#4c566a", { kind: "cuboid", lx: Math.max(2.6 * r, 2 * gx + 0.06), ly: 2 * track - r, lz: 0.2 * r }, "base", [0, 0, 0]],
    ["wheel1", "#2e3440", cyl(r, 0.6 * r, Y), "wheel", [0, track, 0]],
    ["wheel2", "#2e3440", cyl(r, 0.6 * r, Y), "wheel", [0, -track, 0]],
    ["column", "#d08770", cyl(0.018, gz, Z), "lean", [gx, 0, 0.5 * gz]],
    ["handlebar", "#d08770", cyl(0.016, 0.3 * h, Y), "lean", [gx, 0, gz]],
    ["leg1", "#3b4252", cyl(0.032 * h, leg, Z), "lean", [0, 0.06 * h, 0.5 * leg]],
    ["leg2", "#3b4252", cyl(0.032 * h, leg, Z), "lean", [0, -0.06 * h, 0.5 * leg]],
    ["torso", "#5e81ac", { kind: "cuboid", lx: 0.12 * h, ly: 0.2 * h, lz: 0.34 * h }, "lean", [0, 0, leg + 0.17 * h]],
  ];
  for (const [name, y] of [["arm1", sy], ["arm2", -sy]]) {
    const dx = gx, dz = gz - sz, n = Math.hypot(dx, dz);
    out.push([name, "#5e81ac", cyl(0.022 * h, n, [dx / n, 0, dz / n]), "lean", [0.5 * gx, y, 0.5 * (sz + gz)]]);
  }
  out.push(["head", "#e5c29f", { kind: "sphere", radius: 0.065 * h }, "lean", [0, 0, 0.9 * h]]);
  return out;
}

// Every part's [px, py, pz, qw, qx, qy, qz] at axle position x, lean φ = θ + β.
export function sketchPose(ps, r, x, phi) {
  const pose = [];
  const c = Math.cos(phi), s = Math.sin(phi);
  const lean = [Math.cos(phi / 2), 0, Math.sin(phi / 2), 0], spin = [Math.cos(x / r / 2), 0, Math.sin(x / r / 2), 0];
  for (const [, , , frame, at] of ps) {
    if (frame === "lean") pose.push(x + at[0] * c + at[2] * s, at[1], r - at[0] * s + at[2] * c, ...lean);
    else pose.push(x + at[0], at[1], r + at[2], ...(frame === "wheel" ? spin : [1, 0, 0, 0]));
  }
  return pose;
}

export function sketchParts(r, lg) {
  return parts(r, 0.3 + 0.5 * r, Math.max(lg / 0.55, 0.3));
}

// A viewer run from a simulate response's trajectory (t, x, xdot, theta) and end.
export function sketchRun(title, traj, end, r, lg, beta, stopRule) {
  const ps = sketchParts(r, lg);
  return {
    title, beta, stop_rule: stopRule, t: traj.t, x: traj.x, xdot: traj.xdot, theta: traj.theta,
    end: { reason: end.reason, t: end.t },
    geometry: `A sketch sized from the vehicle parameters (wheel radius ${r} m, L_G = ${lg} m)`,
    bodies: ps.map(([name, color, shape]) => ({ name, color, shape })),
    poses: traj.t.map((_, i) => sketchPose(ps, r, traj.x[i], traj.theta[i] + beta)),
  };
}
