//! # dicycle
//!
//! A simulator and design tool for two-wheeled self-balancing transporters, after the
//! MTE 351 "Human Transporter" report (the *seed*). The rooms, lowest first; a room names
//! only rooms above it in this list (`tests/suite/layers.rs` checks it):
//!
//! - [`error`]: the one error type, whose [`error::Kind`] gives the exit status;
//! - [`units`], [`text`], [`files`], [`bundled`]: quantities typed by people (`5deg`,
//!   `20 km/h`) into SI, TOML tables and `--set`, atomic writes and `--out` locks, the
//!   seed's scenario and study files embedded;
//! - [`vehicle`], [`input`]: physical parameters and the seed's constants A, B, C; the
//!   thrust force F(t) (step, ramp, pulse, table);
//! - [`ode`]: the integrator (DP5(4), DOP853, dense output, events) — knows no Segways;
//! - [`model`]: right-hand sides (seed eq. A–B and 9–10), state space, exact solution,
//!   trim, and the multibody vehicle of seed Sec. 3.5 ([`model::multibody`]);
//! - [`drive`]: actuation, command → generalised forces: the seed's thrust, a hub torque,
//!   DC hub motors on a battery;
//! - [`control`]: LQR design and the balance and speed controller (seed Sec. 5.2);
//! - [`scenario`]: the TOML schema, `--set` overrides, validation;
//! - [`sim`]: a scenario planned into a [`sim::Setup`] and run into a [`sim::Run`];
//! - [`study`]: sweeps, constraints, refinement, the optimiser, the controller studies;
//! - [`app`]: the use cases every front-end calls, typed requests in, typed outcomes out;
//! - [`output`]: JSON, CSV and tables of outcomes, plots, the animation player, files;
//! - [`report`]: `dicycle report`, every bundled file run through [`app`] into one page.
//!
//! The `dicycle` binary is a thin clap layer over [`app`] and [`output`]. Start with the
//! [`prelude`]:
//!
//! ```
//! use dicycle::prelude::*;
//!
//! let scenario = ScenarioSpec::new().set("input.force", "82").resolve()?;
//! let sim = app::simulate(Simulate::new(scenario))?;
//! // Just under the trim force A·g·β = 82.18 N the rider falls forward (seed Fig. 8).
//! assert_eq!(sim.run.end.reason.name(), "fell_forward");
//! assert!(sim.run.end.x > 0.0);
//! # Ok::<(), Error>(())
//! ```

pub mod app;
pub mod bundled;
pub mod control;
pub mod drive;
pub mod error;
pub mod files;
pub mod input;
pub mod model;
pub mod ode;
pub mod output;
pub mod report;
pub mod scenario;
#[cfg(feature = "serve")]
pub mod serve;
pub mod sim;
pub mod study;
pub mod text;
pub mod units;
pub mod vehicle;

/// What a front-end needs: the use cases, their requests and outcomes, the error.
pub mod prelude {
    pub use crate::app::{
        self, Inspect, Optimize, Optimized, RobustnessRequest, ScenarioSpec, Simulate, Simulated,
        Sweep, Swept,
    };
    pub use crate::error::{Error, Kind};
    pub use crate::scenario::Scenario;
    pub use crate::sim::{Run, Sample};
    pub use crate::study::Study;
}

/// The crate version, written into every JSON output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
