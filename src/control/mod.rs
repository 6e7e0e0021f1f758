//! Control: the balance and speed-limit controller the seed recommends (Sec. 5.2).
//!
//! ```text
//! Planar ─linearise─▶ (A, b) ─LQR (CARE)─▶ K
//! rider command v_target ─rate limit─▶ (x_ref, v_ref, a_ref) ─trim─▶ θ_ref, F_ff
//! F = sat(F_ff − K·(y − y_ref)) ─▶ plant (nonlinear or linear) ─▶ Run + closed_loop stats
//! ```

pub mod lqr;
