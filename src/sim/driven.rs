//! A plant driven by the thrust signal, an optional push and an optional controller:
//! the composed right-hand side the integrator sees.

use crate::control::closed_loop::Controller;
use crate::control::sampled::Hold;
use crate::input::{Affine, Force};
use crate::model::{Effort, Plant, Push};
use crate::ode::{State, System};

/// A model's right-hand side driven by the thrust signal, an optional push and an
/// optional controller. It picks each signal's piece on each smooth span, so that
/// evaluation is branch-light.
///
/// `EXTRAS = false` (what [`Driven::new`] gives) compiles the push and controller away:
/// a branch for them in every stage costs the seed's open-loop runs about 10 %.
pub struct Driven<'f, M, const EXTRAS: bool = false> {
    pub model: M,
    force: &'f Force,
    piece: Affine,
    push: Option<(Push, f64)>,
    push_on: bool,
    control: Option<&'f Controller>,
    /// The digital controller that samples `control` and holds its command.
    hold: Option<&'f Hold<'f>>,
    ramping: bool,
    nonlinear: bool,
    beta: f64,
}

impl<'f, M> Driven<'f, M, false> {
    pub fn new(model: M, force: &'f Force) -> Self {
        Driven {
            model,
            force,
            piece: force.piece(0.0),
            push: None,
            push_on: false,
            control: None,
            hold: None,
            ramping: false,
            nonlinear: true,
            beta: 0.0,
        }
    }

    /// Adds a push at the rider's centre of mass, `l_g` from the pivot. It acts as a
    /// force on x and a torque F·L_G·cos φ on θ (cos φ ≈ 1 on the linear model).
    pub fn with_push(self, push: Option<Push>, l_g: f64, nonlinear: bool) -> Driven<'f, M, true> {
        Driven {
            model: self.model,
            force: self.force,
            piece: self.piece,
            push: push.map(|p| (p, l_g)),
            push_on: false,
            control: self.control,
            hold: self.hold,
            ramping: false,
            nonlinear,
            beta: self.beta,
        }
    }
}

impl<'f, M, const EXTRAS: bool> Driven<'f, M, EXTRAS> {
    /// The thrust on the piece last entered ([`System::enter_piece`]).
    pub fn thrust_piece(&self) -> Affine {
        self.piece
    }

    /// β, for the push torque (cos(θ + β)).
    pub fn with_beta(mut self, beta: f64) -> Self {
        self.beta = beta;
        self
    }

    /// Adds the motor force of a controller to the thrust.
    pub fn with_control(mut self, control: Option<&'f Controller>) -> Self {
        self.control = control;
        self
    }

    /// Samples the controller and holds its command (docs/control.md, "The digital
    /// controller").
    pub fn with_hold(mut self, hold: Option<&'f Hold<'f>>) -> Self {
        self.hold = hold;
        self
    }
}

impl<const N: usize, M: Plant<N>, const EXTRAS: bool> System<N> for Driven<'_, M, EXTRAS> {
    // Inlined into the stage loop: the call itself would cost as much as the physics.
    #[inline]
    fn rhs(&self, t: f64, y: &State<N>, dydt: &mut State<N>) {
        let f = self.piece.at(t);
        // Open-loop runs without a push, the seed's, take the short path.
        *dydt = if !EXTRAS || (self.control.is_none() && !self.push_on) {
            self.model.rates_thrust(y, f)
        } else {
            self.driven_rates(t, y, f)
        };
    }

    fn enter_piece(&mut self, t_start: f64, t_end: f64) {
        let mid = 0.5 * (t_start + t_end);
        self.piece = self.force.piece(mid);
        self.push_on = self
            .push
            .is_some_and(|(p, _)| mid >= p.t0 && mid < p.t0 + p.duration);
        self.ramping = self.control.is_some_and(|c| c.reference.ramping_at(mid));
    }

    fn next_break(&self, _t: f64) -> f64 {
        self.hold.map_or(f64::INFINITY, Hold::next_break)
    }

    fn at_break(&mut self, t: f64, y: &State<N>) {
        if let Some(h) = self.hold {
            h.at_break(t, y);
        }
    }
}

impl<M, const EXTRAS: bool> Driven<'_, M, EXTRAS> {
    /// Controller force and push moment on top of the thrust `f`.
    #[inline(never)]
    fn driven_rates<const N: usize>(&self, t: f64, y: &State<N>, mut f: f64) -> State<N>
    where
        M: Plant<N>,
    {
        let roles = M::ROLES;
        let mut moment = 0.0;
        if let Some(c) = self.control {
            f += match self.hold {
                Some(h) => h.held().u[0],
                None => c.force(t, &roles.planar(y), self.ramping),
            };
        }
        if self.push_on
            && let Some((p, l)) = &self.push
        {
            let lever = if self.nonlinear {
                (y[roles.theta] + self.beta_hint()).cos()
            } else {
                1.0
            };
            f += p.force;
            moment = p.force * l * lever;
        }
        let effort = Effort {
            thrust: f,
            q: [0.0, moment],
        };
        self.model.rates(y, &effort)
    }

    /// β for the push torque's cos φ: the controller knows it; a push without one uses
    /// the value given to [`Driven::with_beta`].
    fn beta_hint(&self) -> f64 {
        self.control.map_or(self.beta, |c| c.beta)
    }
}
