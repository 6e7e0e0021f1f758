//! The digital controller (docs/control.md, "The digital controller"): the continuous
//! law, read at the sample instants through sensors with bias and noise, its command
//! applied a delay later and held until the next one takes effect.
//!
//! ```text
//! y(t_k), t_k = k/f_s ─sensors: θ + b_θ + σ_θ·n, θ̇ + b_ω + σ_ω·n'─▶ ŷ_k
//!     ─the continuous law at (t_k, ŷ_k), saturated─▶ u_k ─▶ held on [t_k + d, t_{k+1} + d)
//! ```
//!
//! The integrator stops at every instant the held command changes and at every sample
//! instant ([`Hold::next_break`]), so the right-hand side is smooth on each piece and the
//! sensors read the state exactly ([`Hold::at_break`]). Everything is fixed-size: a solve
//! with a digital controller allocates nothing.

use super::closed_loop::Controller;
use super::ride::RideController;
use crate::model::Roles;
use crate::ode::{State, due};
use crate::units;
use rand_pcg::Pcg64Mcg;
use rand_pcg::rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::cell::{Cell, RefCell};
use std::f64::consts::TAU;
use std::sync::{Arc, Mutex};

/// The pitch and pitch-rate sensors the digital controller reads: the scenario's
/// `[sensor]` table.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensor {
    /// Added to every pitch reading \[rad\].
    #[serde(deserialize_with = "units::angle")]
    pub pitch_bias: f64,
    /// Added to every pitch-rate reading \[rad/s\].
    #[serde(deserialize_with = "units::angular_speed")]
    pub rate_bias: f64,
    /// Standard deviation of the white Gaussian noise on each pitch reading \[rad\].
    #[serde(deserialize_with = "units::angle")]
    pub pitch_noise: f64,
    /// Likewise on each pitch-rate reading \[rad/s\].
    #[serde(deserialize_with = "units::angular_speed")]
    pub rate_noise: f64,
    /// Seeds the noise, so that a run is reproducible.
    pub seed: u64,
}

impl Sensor {
    pub fn is_default(&self) -> bool {
        *self == Sensor::default()
    }
}

/// The digital controller's timing and sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// f_s \[Hz\], positive and finite.
    pub rate: f64,
    /// From a sample to the time its command takes effect \[s\], ≥ 0.
    pub delay: f64,
    pub sensor: Sensor,
}

impl Sampling {
    /// The sample instant t_k = k/f_s (a division, so that 100 Hz gives the doubles
    /// nearest k/100).
    #[inline]
    pub fn instant(&self, k: u64) -> f64 {
        k as f64 / self.rate
    }
}

/// Commands in flight at most: room for a delay of [`MAX_DELAY_PERIODS`] periods.
const MAX_PENDING: usize = 128;

/// The longest delay, in sample periods, that [`Hold`] keeps commands in flight for.
pub const MAX_DELAY_PERIODS: f64 = 100.0;

/// The sensors' errors: bias plus white Gaussian noise, one draw per sample from PCG64
/// (`Pcg64Mcg`) through the Box–Muller transform, whose numbers no crate update changes
/// (docs/decisions.md, "Sensor noise").
#[derive(Debug, Clone)]
pub struct Noise {
    rng: Pcg64Mcg,
    sensor: Sensor,
}

impl Noise {
    pub fn new(sensor: Sensor) -> Self {
        Noise {
            rng: Pcg64Mcg::seed_from_u64(sensor.seed),
            sensor,
        }
    }

    /// Two independent standard normal numbers from two uniform doubles:
    /// `√(−2 ln u₁)·(cos 2πu₂, sin 2πu₂)`, u₁ ∈ (0, 1], u₂ ∈ [0, 1).
    pub fn standard_pair(&mut self) -> [f64; 2] {
        const ULP: f64 = 1.0 / (1u64 << 53) as f64;
        let u1 = ((self.rng.next_u64() >> 11) + 1) as f64 * ULP;
        let u2 = (self.rng.next_u64() >> 11) as f64 * ULP;
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (TAU * u2).sin_cos();
        [r * c, r * s]
    }

    /// What the sensors add at one sample: [pitch error \[rad\], rate error \[rad/s\]].
    /// Both normals are drawn at every sample, so one noise level does not move the
    /// other's sequence.
    pub fn draw(&mut self) -> [f64; 2] {
        let [a, b] = self.standard_pair();
        let s = &self.sensor;
        [
            s.pitch_bias + s.pitch_noise * a,
            s.rate_bias + s.rate_noise * b,
        ]
    }
}

/// The continuous law the digital controller samples.
#[derive(Debug, Clone, Copy)]
pub enum Law<'a> {
    /// The planar balance controller: a force, wheel torque or voltage, saturated.
    Balance(&'a Controller),
    /// The spatial controller: (τ_L, τ_R).
    Ride(&'a RideController),
}

/// A command as it is held: the drive's command (the planar law's in `u[0]`, the
/// spatial law's two wheel torques), and whether the law asked for more than its limit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Held {
    pub u: [f64; 2],
    pub saturated: bool,
}

impl Law<'_> {
    /// The law at `(t, y)`, as the continuous controller evaluates it (its right-hand
    /// value at a corner of the reference).
    pub fn command(&self, t: f64, y: &[f64], roles: Roles) -> Held {
        match self {
            Law::Balance(c) => {
                let p =
                    State::<4>::new(y[roles.x], y[roles.xdot], y[roles.theta], y[roles.thetadot]);
                let raw = c.raw(t, &p, c.reference.ramping_at(t));
                Held {
                    u: [raw.clamp(-c.force_limit, c.force_limit), 0.0],
                    saturated: raw.abs() >= c.force_limit,
                }
            }
            Law::Ride(c) => Held {
                u: c.torques(t, y),
                saturated: false,
            },
        }
    }
}

/// The sample counter, the sensors and the commands in flight (a ring).
#[derive(Debug, Clone)]
struct Queue {
    next: u64,
    /// A command is held: the first sample's, until the first takes effect.
    primed: bool,
    noise: Noise,
    /// (when it takes effect, the command), oldest at `head`.
    pending: [(f64, Held); MAX_PENDING],
    head: usize,
    len: usize,
}

/// The digital controller of one solve: shared by the right-hand side, which reads the
/// held command, and by the events and observers, which report it.
#[derive(Debug)]
pub struct Hold<'a> {
    law: Law<'a>,
    roles: Roles,
    sampling: Sampling,
    held: Cell<Held>,
    queue: RefCell<Queue>,
}

impl<'a> Hold<'a> {
    /// A controller at the start: nothing sampled, nothing in flight.
    pub fn new(law: Law<'a>, roles: Roles, sampling: Sampling) -> Self {
        let queue = Queue {
            next: 0,
            primed: false,
            noise: Noise::new(sampling.sensor),
            pending: [(0.0, Held::default()); MAX_PENDING],
            head: 0,
            len: 0,
        };
        let fresh = Carry {
            held: Held::default(),
            queue,
        };
        Hold::resume(law, roles, sampling, fresh)
    }

    /// A controller that goes on from `carry`, the end of a solve whose end time is this
    /// solve's t = 0: its held command, its commands in flight and its sensors' draws.
    pub fn resume(law: Law<'a>, roles: Roles, sampling: Sampling, carry: Carry) -> Self {
        Hold {
            law,
            roles,
            sampling,
            held: Cell::new(carry.held),
            queue: RefCell::new(carry.queue),
        }
    }

    /// What a solve that goes on from `t_end` needs ([`Hold::resume`]): the times
    /// shifted by −t_end, the sample counter restarted where instant 0 is t_end.
    pub fn carry(&self, t_end: f64) -> Carry {
        let mut queue = self.queue.borrow().clone();
        let s = self.sampling;
        // Whole periods from t_end to the next sample not taken (0 unless taken early).
        queue.next = ((s.instant(queue.next) - t_end) * s.rate).round().max(0.0) as u64;
        for i in 0..queue.len {
            let slot = &mut queue.pending[(queue.head + i) % MAX_PENDING];
            slot.0 -= t_end;
        }
        Carry {
            held: self.held.get(),
            queue,
        }
    }

    /// The command held now.
    #[inline]
    pub fn held(&self) -> Held {
        self.held.get()
    }

    /// The next sample instant or change of the held command after the last
    /// [`Hold::at_break`].
    pub fn next_break(&self) -> f64 {
        let q = self.queue.borrow();
        let sample = self.sampling.instant(q.next);
        match q.len {
            0 => sample,
            _ => sample.min(q.pending[q.head].0),
        }
    }

    /// At a breakpoint `t` with the state `y` there: takes the samples due (reads the
    /// sensors, evaluates the law, queues the command), then applies the commands whose
    /// time has come. Before the first command takes effect, the first is held (the
    /// controller had been reading the initial state).
    pub fn at_break<const N: usize>(&self, t: f64, y: &State<N>) {
        let mut q = self.queue.borrow_mut();
        let (s, r) = (self.sampling, self.roles);
        while due(s.instant(q.next), t) {
            let tk = s.instant(q.next);
            let mut read = *y;
            let [e_pitch, e_rate] = q.noise.draw();
            read[r.theta] += e_pitch;
            read[r.thetadot] += e_rate;
            let cmd = self.law.command(tk, read.as_slice(), r);
            if !q.primed {
                self.held.set(cmd);
                q.primed = true;
            }
            assert!(
                q.len < MAX_PENDING,
                "control.delay spans more than {MAX_DELAY_PERIODS} sample periods (validation refuses it)"
            );
            let slot = (q.head + q.len) % MAX_PENDING;
            q.pending[slot] = (tk + s.delay, cmd);
            q.len += 1;
            q.next += 1;
        }
        while q.len > 0 && due(q.pending[q.head].0, t) {
            self.held.set(q.pending[q.head].1);
            q.head = (q.head + 1) % MAX_PENDING;
            q.len -= 1;
        }
    }
}

/// The state of a digital controller at the end of a solve, for the solve that goes on
/// from there ([`Hold::carry`], [`Hold::resume`]).
#[derive(Debug, Clone)]
pub struct Carry {
    held: Held,
    queue: Queue,
}

/// Hands a digital controller from one solve of a setup to the next solve that continues
/// it (the live ride's frames, `app::ride`): the solve starts from the [`Carry`] it holds
/// (a fresh controller when empty) and leaves its own end there. Clones share the cell.
#[derive(Debug, Clone, Default)]
pub struct Handover(Arc<Mutex<Option<Carry>>>);

impl Handover {
    /// Takes what the last solve left (None: start afresh).
    pub fn take(&self) -> Option<Carry> {
        self.lock().take()
    }

    /// Leaves a solve's end for the next.
    pub fn put(&self, carry: Carry) {
        *self.lock() = Some(carry);
    }

    /// Forgets what is held: the next solve starts afresh.
    pub fn clear(&self) {
        *self.lock() = None;
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Option<Carry>> {
        // A panic while held leaves a Carry that is whole (it is only moved in or out).
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The same cell (a setup and its clones).
impl PartialEq for Handover {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}
