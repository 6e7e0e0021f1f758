//! The reference governor (docs/control.md): the speed command that keeps the nominal
//! ride under the seed's 20 km/h.

use super::Setup;
use crate::control::SPEED_LIMIT;

/// The reference governor: the largest commanded speed, up to the rider's target, for
/// which the nominal closed loop (no push) keeps the *actual* max |ẋ| at or under the
/// limit. The max speed is found exactly (ẍ = 0 events), so the check is exact for the
/// nominal ride; bisection narrows the command to 1e-9 m/s.
pub fn govern(setup: &Setup) -> f64 {
    let Some(ctrl) = setup.control else {
        return 0.0;
    };
    let target = ctrl.reference.v_target;
    let mut nominal = setup.clone();
    nominal.push = None;
    let peak = |v: f64| -> Option<f64> {
        let mut s = nominal.clone();
        if let Some(c) = s.control.as_mut() {
            c.reference.v_target = v;
        }
        s.corners
            .push(s.control.as_ref().map_or(0.0, |c| c.reference.ramp_end()));
        s.corners.sort_by(f64::total_cmp);
        s.run().ok().map(|r| r.max_speed.v)
    };
    let ok = |v: f64| peak(v).is_some_and(|p| p <= SPEED_LIMIT);
    if ok(target) {
        return target;
    }
    let (mut lo, mut hi) = (ctrl.reference.v0, target);
    if !ok(lo) {
        return lo;
    }
    while (hi - lo).abs() > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The spatial ride's governor (docs/control.md, "The spatial ride's limits"): the
/// largest speed and lateral acceleration to clip the rider's commands to for which the
/// nominal ride keeps the *actual* max |v| and max |v·ψ̇| (both located exactly) at or
/// under `control.speed_limit` and `control.lateral_limit`. The speed first, judged on
/// the speed alone with the yaw rate clipped at the lateral limit; then the lateral
/// acceleration, judged on both. Each by bisection to 1e-9 of its limit. Sets the clips
/// and the corners they add; `setup.corners` holds the others.
pub fn govern_ride(setup: &mut Setup) {
    let Some(limits) = setup
        .spatial
        .as_ref()
        .and_then(|s| s.control.as_ref())
        .map(|c| c.limits)
    else {
        return;
    };
    let base = setup.corners.clone();
    let with = |speed: f64, lateral: f64| -> Setup {
        let mut s = setup.clone();
        let ctrl = s
            .spatial
            .as_mut()
            .and_then(|r| r.control.as_mut())
            .expect("checked above");
        ctrl.govern(speed, lateral);
        s.corners = base.clone();
        s.corners.extend(ctrl.corners());
        s.corners.sort_by(f64::total_cmp);
        s.corners.dedup();
        s
    };
    let peaks = |speed: f64, lateral: f64| -> Option<(f64, f64)> {
        // As for the planar governor: the nominal ride, without the push.
        let mut nominal = with(speed, lateral);
        if let Some(run) = nominal.spatial.as_mut() {
            run.push = None;
        }
        let r = nominal.run().ok()?;
        Some((r.max_speed.v, r.closed_loop?.ride?.max_lateral))
    };
    let within = |p: (f64, f64)| p.0 <= limits.speed && p.1 <= limits.lateral;
    let (mut speed, mut lateral) = (limits.speed, limits.lateral);
    if !peaks(speed, lateral).is_some_and(within) {
        let speed_ok = |v: f64| peaks(v, lateral).is_some_and(|p| p.0 <= limits.speed);
        speed = largest(speed_ok, speed);
        lateral = largest(|a| peaks(speed, a).is_some_and(within), lateral);
    }
    *setup = with(speed, lateral);
}

/// The largest level in [0, `limit`] that passes `ok`, by bisection to 1e-9·limit; the
/// limit itself where it passes, or where not even 0 does (the command is not the
/// cause) or the limit is infinite.
fn largest(ok: impl Fn(f64) -> bool, limit: f64) -> f64 {
    if !limit.is_finite() || ok(limit) || !ok(0.0) {
        return limit;
    }
    let (mut lo, mut hi) = (0.0, limit);
    while hi - lo > 1e-9 * limit {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}
