//! The balance and speed controller: its design, the largest push it survives, and a
//! Monte Carlo over riders.

use super::{Error, ScenarioSpec};
use crate::control::lqr::Lqr;
use crate::model::linear::StateSpace;
use crate::scenario::ValidScenario;
use crate::study::control::{self as cs, PushLimits, Robustness, Sample};

/// What push-limit adds to the controlled cruise: a 200 N push for 0.2 s at t = 5 s,
/// and 15 s of riding.
pub const PUSH_DEFAULTS: [(&str, &str); 2] = [
    ("input.push", "{ force = 200.0, t0 = 5.0, duration = 0.2 }"),
    ("stop.t_end", "15"),
];

/// The scenario a control use case runs on: without a scenario file, the controlled
/// cruise ([`cs::CRUISE`]) and then `defaults`, under the request's own overrides;
/// with a file, the file and the overrides alone.
pub fn control_scenario(
    spec: &ScenarioSpec,
    defaults: &[(&str, &str)],
) -> Result<ValidScenario, Error> {
    let pair = |(k, v): &(&str, &str)| (k.to_string(), v.to_string());
    let mut sets: Vec<(String, String)> = match spec.has_source() {
        true => vec![],
        false => cs::CRUISE.iter().chain(defaults).map(pair).collect(),
    };
    sets.extend(spec.sets.iter().cloned());
    spec.resolve_with(&sets)
}

/// An LQR design: the weights, the linear model it was designed on and the gains.
pub struct Design {
    /// The diagonal of Q, for e = [x, ẋ, θ, θ̇].
    pub q: [f64; 4],
    pub r: f64,
    pub ss: StateSpace,
    pub lqr: Lqr,
}

/// The LQR gains for the scenario's `control` weights on the design vehicle's linear
/// model (docs/control.md).
pub fn design(scenario: &ValidScenario) -> Result<Design, Error> {
    if scenario.model == crate::model::ModelKind::Spatial {
        return Err(Error::input(
            "model: \"spatial\": control design shows the planar force-input LQR; the spatial controller's gains come from linearize --model spatial (docs/control.md, \"Riding the spatial model\")",
        ));
    }
    let (_, ss, lqr) = scenario.lqr_design()?;
    Ok(Design {
        q: scenario.control.q,
        r: scenario.control.r,
        ss,
        lqr,
    })
}

/// The largest push, forward and backward, after which the controlled rider stays up
/// and within 20 km/h (by bisection).
pub fn push_limits(scenario: &ValidScenario) -> Result<PushLimits, Error> {
    cs::push_limits(scenario)
}

/// The smallest hub-motor current limit that survives the scenario's push
/// (`dicycle control motor-size`).
pub fn size_motor(scenario: &ValidScenario) -> Result<crate::study::motor::MotorSizing, Error> {
    crate::study::motor::size_motor(scenario)
}

/// The range on one charge at each steady speed \[m/s\] (`dicycle control range`).
pub fn range(
    scenario: &ValidScenario,
    speeds: &[f64],
) -> Result<Vec<crate::study::range::Cruise>, Error> {
    crate::study::range::cruise(scenario, speeds)
}

/// The steepest slope held at each steady speed (`dicycle control climb`).
pub fn climb(
    scenario: &ValidScenario,
    speeds: &[f64],
) -> Result<Vec<crate::study::climb::Climb>, Error> {
    crate::study::climb::climb(scenario, speeds)
}

/// A Monte Carlo over riders on the scenario's fixed gains.
#[derive(Debug, Clone)]
pub struct RobustnessRequest {
    pub scenario: ValidScenario,
    pub samples: u64,
    pub seed: u64,
}

impl RobustnessRequest {
    /// The sample count alone, checked before anything else is read.
    pub fn check_samples(samples: u64) -> Result<(), Error> {
        if !(1..=cs::MAX_SAMPLES).contains(&samples) {
            return Err(Error::input(format!(
                "--samples = {samples}: must be in [1, {}]",
                cs::MAX_SAMPLES
            )));
        }
        Ok(())
    }

    /// Bad input, found before any rider is run (and before a caller creates files).
    pub fn check(&self) -> Result<(), Error> {
        Self::check_samples(self.samples)?;
        cs::robustness_check(&self.scenario, self.samples).map(|_| ())
    }
}

/// Runs the riders of `req`; `sink` gets the samples in index order, a block at a time
/// (to stream them to a file), and its error ends the run.
pub fn robustness(
    req: &RobustnessRequest,
    sink: impl FnMut(&[Sample]) -> Result<(), Error>,
) -> Result<Robustness, Error> {
    cs::robustness_each(&req.scenario, req.samples, req.seed, sink).map_err(|e| match e {
        cs::RobustnessError::Scenario(e) | cs::RobustnessError::Sink(e) => e,
    })
}
