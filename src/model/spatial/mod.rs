//! The real transporter in 3D (`model = "spatial"`): it turns, and each wheel rolls
//! without slip on a plane, flat or sloped, driven by its own hub torque.
//!
//! ```text
//! component tree ─reduce─▶ Params { chassis, base, wheels, track }
//! (y, Forces{thrust, τ_L, τ_R, Q}) ─Spatial::accel─▶ (v̇, θ̈, ψ̈)     Kane, docs/model.md
//! (y, u̇, Forces)                   ─Spatial::contact─▶ N_i, F_fwd_i, F_side   Newton–Euler
//! ```
//!
//! State `y = [x, v, θ, θ̇, px, py, ψ, ψ̇]`: x is the distance the axle midpoint O
//! has rolled along its path (ẋ = v), θ the chassis pitch (> 0 forward), (px, py) O on
//! the ground plane, ψ the yaw. The wheel angles are not states: rolling makes them
//! `φ_L,R = (x ∓ d (ψ − ψ0))/r` up to their start, since `r φ̇_L,R = v ∓ d ψ̇`.
//! Conventions as in docs/spatial-reference.md (X uphill, Y left, Z the plane normal).

mod contact;
mod kane;
mod reduce;

pub use contact::Contact;
pub use kane::Linearised;
pub use reduce::{Ground, poses};

use super::multibody::spatial::{M3, V3};
use super::plant::{Channel, Effort, Plant, Roles};
use crate::ode::State;

/// A rigid group: mass \[kg\], centre of mass from the axle midpoint O \[m\] and the
/// inertia about that centre [kg·m²], in the group's own frame (the chassis frame for
/// what pitches, the yaw frame for the level base; the two agree at θ = 0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Rigid {
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [[f64; 3]; 3],
}

/// One wheel: mass \[kg\], spin inertia J about its axle and diametral inertia K [kg·m²].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Wheel {
    pub mass: f64,
    pub spin: f64,
    pub diametral: f64,
}

/// The reduced parameters the equations use (`inspect --model spatial`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Params {
    /// Everything that pitches with θ (the lean joint's subtree).
    pub chassis: Rigid,
    /// What yaws with the axle but stays level (the seed's base; empty for seed
    /// Sec. 5.1's recommended chassis).
    pub base: Rigid,
    /// Left (+y) and right (−y).
    pub wheels: [Wheel; 2],
    /// Rolling radius r \[m\].
    pub radius: f64,
    /// Half the track, d: each wheel centre is d from O along the axle \[m\].
    pub half_track: f64,
    pub gravity: f64,
    /// Ground slope α \[rad\], uphill positive along the initial heading X.
    pub slope: f64,
    /// The hub motors' stators pitch with the chassis (their reaction −τ pitches it
    /// back); false: they sit on the level base, whose guide takes the reaction.
    pub stator_on_chassis: bool,
    /// The hub motors' rotors (none unless `drive.motor.rotor_inertia` is set).
    pub rotor: Rotor,
    /// Rolling resistance and air drag (none by default).
    pub resistance: Resistance,
}

/// What resists the motion (docs/model.md, "Rolling resistance and air drag").
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Resistance {
    /// C_rr: each wheel's rolling-resistance coefficient \[1\].
    pub rolling: f64,
    /// C_d·A of the rider and vehicle \[m²\], drag at the chassis's centre of mass.
    pub drag_area: f64,
    /// ρ of the air \[kg/m³\].
    pub air_density: f64,
}

/// Below this wheel speed \[m/s\] the rolling resistance fades in as `tanh(u/U)`, so that
/// the right-hand side stays smooth through a stop.
pub const ROLLING_FADE: f64 = 0.01;

/// A hub motor's rotor, one per wheel: spin inertia only (docs/model.md, "Rotor inertia").
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Rotor {
    /// J_m about its axis \[kg·m²\].
    pub inertia: f64,
    /// n: rotor turns per wheel turn relative to the stator.
    pub gear_ratio: f64,
    /// Its energy from the rate relative to the stator only (the NXTway-GS document's
    /// convention), not its true angular velocity.
    pub relative: bool,
}

impl Default for Rotor {
    fn default() -> Self {
        Rotor {
            inertia: 0.0,
            gear_ratio: 1.0,
            relative: false,
        }
    }
}

/// What acts on the vehicle besides gravity and the ground.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Forces {
    /// The seed's thrust along the heading, at O \[N\].
    pub thrust: f64,
    /// Hub torques on the left and right wheel, forward rolling positive [N·m].
    pub torque: [f64; 2],
    /// Generalised forces on (x, θ, ψ) [N, N·m, N·m] beyond those.
    pub q: [f64; 3],
    /// A push along the heading, parallel to the ground, at the chassis's (the rider's)
    /// centre of mass \[N\] (`input.push`).
    pub push: f64,
}

/// The spatial plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spatial {
    pub params: Params,
    chassis_inertia: M3,
    chassis_com: V3,
    base_inertia: M3,
    base_com: V3,
    sin_slope: f64,
    cos_slope: f64,
    sigma: f64,
    /// M, everything together \[kg\].
    total_mass: f64,
    /// Rolling resistance or drag is on.
    resists: bool,
}

/// Indices into the spatial state.
pub const X: usize = 0;
pub const V: usize = 1;
pub const THETA: usize = 2;
pub const THETADOT: usize = 3;
pub const PX: usize = 4;
pub const PY: usize = 5;
pub const YAW: usize = 6;
pub const YAWDOT: usize = 7;
/// The spatial state's size.
pub const STATES: usize = 8;

pub const CHANNELS: &[Channel] = &[
    Channel {
        name: "x",
        unit: "m",
        doc: "signed distance the axle midpoint has rolled along its path",
    },
    Channel {
        name: "xdot",
        unit: "m/s",
        doc: "forward speed of the axle midpoint",
    },
    Channel {
        name: "theta",
        unit: "rad",
        doc: "pitch of the chassis from the plane normal, > 0 leaning forward",
    },
    Channel {
        name: "thetadot",
        unit: "rad/s",
        doc: "pitch rate",
    },
    Channel {
        name: "px",
        unit: "m",
        doc: "axle midpoint on the ground plane, along its X axis (uphill; the heading at initial.yaw = 0)",
    },
    Channel {
        name: "py",
        unit: "m",
        doc: "axle midpoint on the ground plane, along its Y axis (to the left of X)",
    },
    Channel {
        name: "yaw",
        unit: "rad",
        doc: "heading from the ground's X axis (uphill), > 0 to the left",
    },
    Channel {
        name: "yawdot",
        unit: "rad/s",
        doc: "yaw rate",
    },
];

pub const ROLES: Roles = Roles {
    x: X,
    xdot: V,
    theta: THETA,
    thetadot: THETADOT,
};

fn m3(a: &[[f64; 3]; 3]) -> M3 {
    M3::from_fn(|i, j| a[i][j])
}

impl Spatial {
    pub fn new(params: Params) -> Self {
        Spatial {
            chassis_inertia: m3(&params.chassis.inertia),
            chassis_com: V3::from(params.chassis.com),
            base_inertia: m3(&params.base.inertia),
            base_com: V3::from(params.base.com),
            sin_slope: params.slope.sin(),
            cos_slope: params.slope.cos(),
            sigma: if params.stator_on_chassis { 1.0 } else { 0.0 },
            total_mass: params.chassis.mass
                + params.base.mass
                + params.wheels[0].mass
                + params.wheels[1].mass,
            resists: params.resistance.rolling != 0.0
                || params.resistance.drag_area * params.resistance.air_density != 0.0,
            params,
        }
    }

    /// The same vehicle on another slope.
    pub fn with_slope(&self, slope: f64) -> Self {
        Spatial::new(Params {
            slope,
            ..self.params
        })
    }

    /// Gravity in the yaw frame at heading ψ: `g (−sin α cos ψ, sin α sin ψ, −cos α)`.
    #[inline]
    fn gravity(&self, yaw: f64) -> V3 {
        let g = self.params.gravity;
        let (s, c) = yaw.sin_cos();
        V3::new(
            -g * self.sin_slope * c,
            g * self.sin_slope * s,
            -g * self.cos_slope,
        )
    }

    /// Each wheel's rate about the axle relative to the yaw frame, `(v ∓ d ψ̇)/r` \[rad/s\].
    #[inline]
    pub fn wheel_rates(&self, y: &State<STATES>) -> [f64; 2] {
        let (r, d) = (self.params.radius, self.params.half_track);
        [(y[V] - d * y[YAWDOT]) / r, (y[V] + d * y[YAWDOT]) / r]
    }

    /// Each motor's rate relative to its stator, `φ̇_i − σ θ̇` \[rad/s\]: what a hub motor
    /// turns at, and what makes `τ_i` times it the mechanical power.
    #[inline]
    pub fn motor_rates(&self, y: &State<STATES>) -> [f64; 2] {
        let w = self.wheel_rates(y);
        [
            w[0] - self.sigma * y[THETADOT],
            w[1] - self.sigma * y[THETADOT],
        ]
    }

    /// Total mechanical energy T + V \[J\], V from the plane at O's start: constant when
    /// nothing but gravity and the ground acts (the rolling constraints do no work).
    pub fn energy(&self, y: &State<STATES>) -> f64 {
        let (s, c) = y[YAW].sin_cos();
        let g = self.params.gravity;
        let mut e = 0.0;
        for b in self.bodies(y).iter() {
            let v = b.v[0] * y[V] + b.v[1] * y[THETADOT] + b.v[2] * y[YAWDOT];
            let kinetic =
                0.5 * b.mass * v.norm_squared() + 0.5 * b.omega.dot(&(b.inertia * b.omega));
            let uphill = y[PX] + c * b.rho.x - s * b.rho.y;
            let height = self.params.radius + b.rho.z;
            e += kinetic + b.mass * g * (self.sin_slope * uphill + self.cos_slope * height);
        }
        e
    }

    /// The rates of the whole state under `forces`.
    #[inline]
    pub fn rates_with(&self, y: &State<STATES>, forces: &Forces) -> State<STATES> {
        let a = self.accel(y, forces);
        let (s, c) = y[YAW].sin_cos();
        let mut out = State::<STATES>::zeros();
        out[X] = y[V];
        out[V] = a[0];
        out[THETA] = y[THETADOT];
        out[THETADOT] = a[1];
        out[PX] = y[V] * c;
        out[PY] = y[V] * s;
        out[YAW] = y[YAWDOT];
        out[YAWDOT] = a[2];
        out
    }
}

impl Plant<STATES> for Spatial {
    const CHANNELS: &'static [Channel] = CHANNELS;
    const ROLES: Roles = ROLES;

    fn rates(&self, y: &State<STATES>, e: &Effort) -> State<STATES> {
        let forces = Forces {
            thrust: e.thrust,
            torque: [0.0; 2],
            q: [e.q[0], e.q[1], 0.0],
            push: 0.0,
        };
        self.rates_with(y, &forces)
    }
}
