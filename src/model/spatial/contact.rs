//! The ground's forces on the wheels, by Newton–Euler on the whole vehicle from the
//! solved motion (docs/model.md, "Contact forces"). In the yaw frame, with
//! `R = Σ m (a − g) − F x̂` and `M_O = Σ ρ × m (a − g) + I α + ω × I ω`:
//!
//! ```text
//! F_fwd_L + F_fwd_R = R_x        d (N_L − N_R) + r F_side = M_O,x
//! F_side            = R_y        −d (F_fwd_L − F_fwd_R)   = M_O,z
//! N_L + N_R         = R_z
//! ```
//!
//! Both sideways forces act on the line through the contact points, so rigid-body
//! theory fixes only their sum. The per-wheel split is `F_side_i = F_side N_i / ΣN`:
//! the same fraction of the available friction at both wheels, the least demanding
//! split for a common friction coefficient (docs/model.md).

use super::{Forces, STATES, Spatial};
use crate::model::multibody::spatial::V3;
use crate::ode::State;

/// The contact forces on the left and right wheel \[N\], in the yaw frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contact {
    /// Normal force, > 0 pressing the wheel on the ground.
    pub normal: [f64; 2],
    /// Force along the heading.
    pub forward: [f64; 2],
    /// Sideways force, split in proportion to the normal forces.
    pub side: [f64; 2],
    /// The sideways force on both wheels together (what rigid-body theory fixes).
    pub side_total: f64,
    /// Pitch moment the level guide puts on the base [N·m] (0 with nothing level).
    pub level_moment: f64,
}

impl Contact {
    /// The friction coefficient wheel `i` needs, `|F_tangential| / N` (∞ when N ≤ 0).
    pub fn friction_needed(&self, i: usize) -> f64 {
        let t = self.forward[i].hypot(self.side[i]);
        if self.normal[i] > 0.0 {
            t / self.normal[i]
        } else {
            f64::INFINITY
        }
    }

    /// `μ N_i − |F_i|` at the wheel that has the least: ≤ 0 where a wheel slips.
    pub fn friction_margin(&self, mu: f64) -> f64 {
        (0..2)
            .map(|i| mu * self.normal[i] - self.forward[i].hypot(self.side[i]))
            .fold(f64::INFINITY, f64::min)
    }
}

impl Spatial {
    /// The contact forces at `y` with the accelerations `udot = (v̇, θ̈, ψ̈)` the motion
    /// has under `forces` (from [`Spatial::accel`]).
    pub fn contact(&self, y: &State<STATES>, udot: &[f64; 3], forces: &Forces) -> Contact {
        let g = self.gravity(y[super::YAW]);
        let bodies = self.bodies(y);
        // The push is not the ground's either.
        let push = V3::new(forces.push, 0.0, 0.0);
        let mut r = V3::new(-forces.thrust, 0.0, 0.0) - push;
        let mut m = -bodies.list[0].rho.cross(&push);
        // The drag is not the ground's; the rolling couples are, about the axle.
        let mut couple = 0.0;
        if self.resists {
            let res = self.resisting(y, &bodies);
            let drag = V3::new(res.drag, 0.0, 0.0);
            r -= drag;
            m -= res.drag_at.cross(&drag);
            couple = res.couple;
        }
        for b in bodies.iter() {
            let (a, alpha) = b.accelerations(udot);
            let f = (a - g) * b.mass;
            r += f;
            m += b.rho.cross(&f) + b.inertia * alpha + b.omega.cross(&(b.inertia * b.omega));
        }
        let (rad, d) = (self.params.radius, self.params.half_track);
        let sum_n = r.z;
        let diff_n = (m.x - rad * r.y) / d;
        let diff_f = -m.z / d;
        let normal = [0.5 * (sum_n + diff_n), 0.5 * (sum_n - diff_n)];
        let share = |i: usize| {
            if sum_n != 0.0 {
                r.y * normal[i] / sum_n
            } else {
                0.5 * r.y
            }
        };
        Contact {
            normal,
            forward: [0.5 * (r.x + diff_f), 0.5 * (r.x - diff_f)],
            side: [share(0), share(1)],
            side_total: r.y,
            level_moment: m.y + rad * r.x - couple,
        }
    }

    /// [`Spatial::contact`] with the accelerations solved here.
    pub fn contact_at(&self, y: &State<STATES>, forces: &Forces) -> Contact {
        let udot = self.accel(y, forces);
        self.contact(y, &udot, forces)
    }
}
