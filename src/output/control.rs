//! The controller's use cases as the outside sees them: the LQR design, the push limits
//! and the robustness Monte Carlo, as JSON, text and CSV.

use crate::app::Design;
use crate::control::lqr;
use crate::error::Error;
use crate::files::Staged;
use crate::study::control::{self as cs, PushLimits, Robustness, Sample};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// `dicycle control design --format json`.
pub fn design_json(design: &Design) -> Value {
    let (ss, d) = (&design.ss, &design.lqr);
    let b = ss.b.column(0).into_owned();
    let rows = |m: &lqr::M4| {
        (0..4)
            .map(|i| (0..4).map(|j| m[(i, j)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>()
    };
    json!({
        "K": d.k.iter().copied().collect::<Vec<f64>>(),
        "P": rows(&d.p),
        "poles": d.poles.iter().map(|z| json!({"re": z.re, "im": z.im})).collect::<Vec<_>>(),
        "residual": d.residual,
        "law": "F = -K·e, e = [x, xdot, theta, thetadot] - reference",
        "q": design.q,
        "r": design.r,
        "A": rows(&ss.a),
        "b": b.iter().copied().collect::<Vec<f64>>(),
        // e = [x, xdot, theta, thetadot] in u = [m, m/s, rad, rad/s]; J = ∫ eᵀQe + rF² dt.
        "units": {
            "K": ["N/m", "N/(m/s)", "N/rad", "N/(rad/s)"],
            "P": "s/(u_i·u_j), u = [m, m/s, rad, rad/s]",
            "A": "(u_i/s)/u_j, u = [m, m/s, rad, rad/s]",
            "b": ["(m/s)/N", "(m/s^2)/N", "(rad/s)/N", "(rad/s^2)/N"],
            "q": ["1/m^2", "1/(m/s)^2", "1/rad^2", "1/(rad/s)^2"],
            "r": "1/N^2",
            "poles": "1/s",
            "residual": "1",
        },
        "version": crate::VERSION,
    })
}

/// `dicycle control design --format table`, from its JSON.
pub fn design_table(v: &Value) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "LQR on the linear model, q = {}, r = {}; {}",
        v["q"],
        v["r"],
        v["law"].as_str().unwrap_or("")
    );
    let _ = writeln!(s, "K     = {}  (N/m, N/(m/s), N/rad, N/(rad/s))", v["K"]);
    let poles: Vec<String> = v["poles"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|z| {
            format!(
                "{:.6}{:+.6}i",
                z["re"].as_f64().unwrap_or(f64::NAN),
                z["im"].as_f64().unwrap_or(f64::NAN)
            )
        })
        .collect();
    let _ = writeln!(s, "poles = {} (1/s)", poles.join(", "));
    let _ = writeln!(s, "CARE relative residual {}", v["residual"]);
    s
}

/// `dicycle control push-limit --format json`.
pub fn push_limits_json(limits: &PushLimits) -> Value {
    json!({
        "push_limits": limits,
        "units": {"t0": "s", "duration": "s", "speed_limit": "m/s", "forward.force": "N", "forward.max_speed": "m/s", "backward.force": "N", "backward.max_speed": "m/s"},
        "version": crate::VERSION,
    })
}

/// `dicycle control motor-size --format json`.
pub fn motor_sizing_json(m: &crate::study::motor::MotorSizing) -> Value {
    json!({
        "motor_sizing": m,
        "units": {"current_limit": "A", "tolerance": "A", "peak_torque": "N*m", "energy": "Wh"},
        "version": crate::VERSION,
    })
}

/// `dicycle control range --format json`.
pub fn range_json(rows: &[crate::study::range::Cruise]) -> Value {
    json!({
        "range": rows,
        "units": {"speed": "m/s", "torque": "N*m per wheel", "current": "A per motor", "voltage": "V per motor", "battery_power": "W", "energy_per_km": "Wh/km", "range": "km", "range_full": "km"},
        "version": crate::VERSION,
    })
}

/// `dicycle control range --format table`: one line per speed.
pub fn range_table(rows: &[crate::study::range::Cruise]) -> String {
    let mut s = String::from(
        "steady speed      torque/wheel  current  voltage  battery   energy      range (this charge, full)\n",
    );
    for c in rows {
        s.push_str(&format!(
            "{:>7.3} m/s ({:>5.1} km/h) {:>8.4} N*m {:>7.4} A {:>7.3} V ",
            c.speed,
            c.speed * 3.6,
            c.torque,
            c.current,
            c.voltage,
        ));
        match (c.battery_power, c.energy_per_km, c.range, c.range_full) {
            (Some(p), Some(e), Some(r), Some(f)) => s.push_str(&format!(
                "{p:>8.3} W {e:>8.4} Wh/km {r:>9.3} km, {f:.3} km\n"
            )),
            _ => s.push_str("beyond the motors (current limit or bus voltage): not held\n"),
        }
    }
    s
}

/// `dicycle control climb --format json`.
pub fn climb_json(rows: &[crate::study::climb::Climb]) -> Value {
    json!({
        "climb": rows,
        "units": {"speed": "m/s", "steepest": "rad", "current_limit": "rad", "bus_voltage": "rad", "slip": "rad", "lean": "rad", "slope": "rad", "torque": "N*m per wheel", "current": "A per motor", "voltage": "V per motor", "battery_power": "W", "pitch": "rad", "friction_needed": "1"},
        "version": crate::VERSION,
    })
}

/// `dicycle control climb --format table`: one line per speed, then each bound.
pub fn climb_table(rows: &[crate::study::climb::Climb]) -> String {
    let deg = |a: Option<f64>| match a {
        Some(a) => format!("{:.3} deg", a.to_degrees()),
        None => "none below 90 deg".into(),
    };
    let mut s = String::new();
    for c in rows {
        let at = &c.at_steepest;
        s.push_str(&format!(
            "{:>7.3} m/s ({:>5.1} km/h): ",
            c.speed,
            c.speed * 3.6
        ));
        match (c.steepest, c.limit) {
            (Some(a), Some(l)) => s.push_str(&format!(
                "steepest {:.3} deg ({:.1} %), limited by {}; there {:.4} N*m and {:.4} A per wheel at {:.3} V, {:.2} W, pitch {}, friction needed {}\n",
                a.to_degrees(),
                100.0 * a.tan(),
                l.describe(),
                at.torque,
                at.current,
                at.voltage,
                at.battery_power,
                at.pitch.map_or("none".into(), |p| format!("{:.4} deg", p.to_degrees())),
                at.friction_needed.map_or("none".into(), |f| format!("{f:.4}")),
            )),
            (None, Some(l)) => s.push_str(&format!("not held even on the flat: {}\n", l.describe())),
            _ => s.push_str("no bound below 90 deg\n"),
        }
        s.push_str(&format!(
            "    each bound alone: current limit {}, bus voltage {}, grip {}, lean {}\n",
            deg(c.current_limit),
            deg(c.bus_voltage),
            deg(c.slip),
            deg(c.lean)
        ));
    }
    s
}

/// `dicycle control motor-size --format table`.
pub fn motor_sizing_table(m: &crate::study::motor::MotorSizing) -> String {
    format!(
        "smallest current limit that survives: {:.3} A per motor (to {} A), {:.3} N*m of wheel torque; at the limit: {}, {:.4} Wh drawn\n",
        m.current_limit,
        m.tolerance,
        m.peak_torque,
        if m.limited {
            "held by the current limit"
        } else {
            "the limit is never reached"
        },
        m.energy
    )
}

/// `dicycle control push-limit --format table`: one line per direction.
pub fn push_limits_table(limits: &PushLimits) -> String {
    let mut text = format!(
        "push of {} s at t = {} s; survived = stays up and within 20 km/h ({:.4} m/s)\n",
        limits.duration, limits.t0, limits.speed_limit
    );
    for (name, l) in [("forward", limits.forward), ("backward", limits.backward)] {
        let sense = if l.direction > 0.0 {
            "> 0, +x"
        } else {
            "< 0, -x"
        };
        let more = if l.limited_by == "fall" {
            "the rider falls"
        } else {
            "the ride passes 20 km/h"
        };
        let _ = writeln!(
            text,
            "{name:<8} (F {sense}) largest survived {:.6} N (max speed {:.4} m/s); more: {more}",
            l.force, l.max_speed,
        );
    }
    text
}

/// `dicycle control robustness --format json` and its summary.json.
pub fn robustness_json(r: &Robustness) -> Value {
    json!({ "robustness": r, "version": crate::VERSION })
}

/// `dicycle control robustness --format table`: one line.
pub fn robustness_line(r: &Robustness) -> String {
    let num = |x: Option<f64>| x.map_or("n/a".into(), |v| format!("{v:.4}"));
    let failed = match &r.first_failure {
        Some(f) => format!(
            "; {} run{} failed (first: #{}, {})",
            r.failed,
            if r.failed == 1 { "" } else { "s" },
            f.index,
            f.error.as_deref().unwrap_or("")
        ),
        None => String::new(),
    };
    let worst = r.worst.as_ref().map_or("none".into(), |w| {
        format!(
            "#{} mass {:.1} kg, L_G {:.3} m, lean0 {:+.4} rad: stayed up {}, max speed {} m/s, max lean {} rad",
            w.index,
            w.user_mass,
            w.com_distance,
            w.lean0,
            w.stayed_up,
            num(w.max_speed),
            num(w.max_lean)
        )
    });
    format!(
        "{} of {} riders passed ({:.2} %), seed {}{failed}; worst: {worst}\n",
        r.passed,
        r.samples,
        100.0 * r.pass_fraction,
        r.seed
    )
}

/// DIR/robustness.csv, streamed block by block under a temporary name, so that a killed
/// run leaves no torn file.
pub struct RobustnessCsv {
    path: PathBuf,
    staged: Staged,
}

impl RobustnessCsv {
    /// Starts `dir/robustness.csv` with its header.
    pub fn create(dir: &Path) -> Result<Self, Error> {
        let path = dir.join("robustness.csv");
        let staged = Staged::new(&path).map_err(Error::failure)?;
        let mut csv = RobustnessCsv { path, staged };
        writeln!(csv.staged.w, "{}", cs::SAMPLE_CSV_HEADER).map_err(|e| csv.cannot(e))?;
        Ok(csv)
    }

    fn cannot(&self, e: std::io::Error) -> Error {
        Error::failure(format!("{}: cannot write: {e}", self.path.display()))
    }

    /// Appends one block of samples.
    pub fn write(&mut self, block: &[Sample]) -> Result<(), Error> {
        let rows = cs::sample_csv_rows(block);
        self.staged
            .w
            .write_all(rows.as_bytes())
            .map_err(|e| self.cannot(e))
    }

    /// Renames the finished file into place.
    pub fn commit(self) -> Result<(), Error> {
        self.staged.commit().map_err(Error::failure)
    }
}
