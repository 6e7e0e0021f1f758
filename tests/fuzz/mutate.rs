//! Structure-aware mutation for the deterministic fuzz runs of `cargo test`: TOML
//! values swapped for extremes, keys deleted, duplicated or invented, then sometimes
//! byte-level damage. A fixed seed gives the same inputs on every machine.

#![allow(dead_code)]

/// splitmix64: small, seedable, the same everywhere.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    pub fn chance(&mut self, p: f64) -> bool {
        ((self.next() >> 11) as f64 / (1u64 << 53) as f64) < p
    }
    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

/// Values as TOML literals: the edges of f64 and i64, non-numbers, units, wrong types.
pub const EXTREMES: &[&str] = &[
    "0",
    "-0.0",
    "1",
    "-1",
    "0.5",
    "1e-300",
    "-1e-300",
    "5e-324",
    "1e-320",
    "1e300",
    "-1e300",
    "1.7976931348623157e308",
    "9223372036854775807",
    "-9223372036854775808",
    "nan",
    "inf",
    "-inf",
    "\"nan\"",
    "\"inf\"",
    "\"1e400\"",
    "\"5deg\"",
    "\"-89.9999deg\"",
    "\"90deg\"",
    "\"20km/h\"",
    "\"1e300 kg\"",
    "\"0.3kN\"",
    "\"1e-300 s\"",
    "\"\"",
    "\"x\"",
    "\"ground\"",
    "\"base\"",
    "\"wheel1\"",
    "\"handlebar1\"",
    "\"multibody\"",
    "\"linear\"",
    "\"lqr\"",
    "\"handlebar\"",
    "\"grid\"",
    "\"zip\"",
    "\"end.x <= 1\"",
    "\"max max_speed.v\"",
    "true",
    "[]",
    "{}",
    "[1, 2]",
    "[0, 0, 0]",
    "[1e308, 0, 1e308]",
    "[[0, 0], [0, 1]]",
    "{ from = 0, to = 1e300, step = 1e-300 }",
    "{ from = 1, to = 0, step = 1 }",
    "{ values = [] }",
    "{ kind = \"ramp\", slope = 1e300 }",
    "{ kind = \"table\", points = [[0, 1], [0, 2]] }",
    "{ force = 1e300, t0 = 0, duration = 1e-300 }",
];

/// Every scenario key (docs/scenarios.md), for `--set` and invented keys.
pub const KEYS: &[&str] = &[
    "model",
    "components",
    "parts.wheel1.mass",
    "parts.base.lx",
    "parts.user.mass",
    "parts.handlebar1.izz",
    "parts.nobody.mass",
    "vehicle.base_mass",
    "vehicle.user_mass",
    "vehicle.wheel_radius",
    "vehicle.wheel_inertia",
    "vehicle.user_inertia",
    "vehicle.com_distance",
    "vehicle.gravity",
    "input.force",
    "input.force.kind",
    "input.force.value",
    "input.force.t0",
    "input.force.slope",
    "input.force.duration",
    "input.force.points",
    "input.beta",
    "input.push",
    "input.push.force",
    "input.push.t0",
    "input.push.duration",
    "initial.x",
    "initial.xdot",
    "initial.theta",
    "initial.thetadot",
    "stop.rule",
    "stop.t_end",
    "stop.x_max",
    "solver.rtol",
    "solver.atol",
    "solver.method",
    "output.dt",
    "control.kind",
    "control.q",
    "control.r",
    "control.target_speed",
    "control.rate_limit",
    "control.force_limit",
    "control.design_vehicle.user_mass",
    "control.design_vehicle.wheel_radius",
];

/// A value for `--set`: an extreme, a number with a unit, or garbage.
pub fn set_value(rng: &mut Rng) -> String {
    const UNITS: &[&str] = &[
        "", "deg", "rad", "km/h", "m/s", "N", "kN", "kg", "g", "s", "ms", "mm", "m", "x",
    ];
    const SANE: &[&str] = &[
        "0.5",
        "5",
        "82",
        "1",
        "0.1",
        "2",
        "-3",
        "1e-6",
        "\"5deg\"",
        "\"15km/h\"",
        "\"lqr\"",
        "\"multibody\"",
        "\"linear\"",
        "\"handlebar\"",
        "\"dop853\"",
        "\"dp5\"",
        "[1, 1, 10, 1]",
    ];
    const NUMBERS: &[&str] = &[
        "0", "-0", "1e-300", "1e300", "5", "-5", "82", "1e7", "0.01", "1e-200", "nan", "1..2", "+",
        "",
    ];
    match rng.below(10) {
        0..=3 => rng.pick(SANE).to_string(),
        4 | 5 => rng.pick(EXTREMES).to_string(),
        6 => format!("{}{}", rng.pick(NUMBERS), rng.pick(UNITS)),
        7 => format!("{} {}", rng.pick(NUMBERS), rng.pick(UNITS)),
        8 if rng.chance(0.3) => garbage(rng),
        _ => rng.pick(EXTREMES).to_string(),
    }
}

/// Strings that have broken parsers: long runs, deep dots, control characters.
pub fn garbage(rng: &mut Rng) -> String {
    let n = 1 + rng.below(3000);
    match rng.below(7) {
        0 => format!("{}{}", "1".repeat(n), "x".repeat(n)),
        1 => vec!["a"; n].join("."),
        2 => "[".repeat(n),
        3 => "{ a = ".repeat(n.min(200)),
        4 => "\r\u{0}\u{7f}é🚲".into(),
        5 => "=".into(),
        _ => (0..rng.below(40))
            .map(|_| (b' ' + rng.below(95) as u8) as char)
            .collect(),
    }
}

/// A `--set` key: a real one, a real one bent, or garbage.
pub fn set_key(rng: &mut Rng) -> String {
    match rng.below(12) {
        0..=8 => rng.pick(KEYS).to_string(),
        9 => format!("{}.{}", rng.pick(KEYS), rng.pick(KEYS)),
        10 => rng.pick(KEYS).replace('.', ".."),
        _ => garbage(rng),
    }
}

fn value(rng: &mut Rng) -> toml::Value {
    dicycle::scenario::parse_value(EXTREMES[rng.below(EXTREMES.len())])
}

/// One TOML-level change somewhere in `t`.
fn mutate_table(t: &mut toml::Table, rng: &mut Rng, depth: usize) {
    let keys: Vec<String> = t.keys().cloned().collect();
    if keys.is_empty() || rng.chance(0.04) {
        let k = rng.pick(KEYS).rsplit('.').next().unwrap().to_string();
        t.insert(k, value(rng));
        return;
    }
    let k = rng.pick(&keys).clone();
    let go_down = depth < 8 && rng.chance(0.8);
    match t.get_mut(&k) {
        Some(toml::Value::Table(inner)) if go_down => return mutate_table(inner, rng, depth + 1),
        Some(toml::Value::Array(a)) if go_down && !a.is_empty() => {
            let i = rng.below(a.len());
            match rng.below(4) {
                0 => {
                    let copy = a[i].clone();
                    a.push(copy);
                }
                1 => {
                    a.remove(i);
                }
                _ => match &mut a[i] {
                    toml::Value::Table(inner) => mutate_table(inner, rng, depth + 1),
                    v => *v = value(rng),
                },
            }
            return;
        }
        _ => {}
    }
    match rng.below(5) {
        0 => {
            t.remove(&k);
        }
        1 => {
            // Duplicated under another key: a wrong type there, or an unknown key.
            let v = t[&k].clone();
            let other = rng.pick(&keys).clone();
            t.insert(
                format!("{other}{}", if rng.chance(0.5) { "" } else { "_x" }),
                v,
            );
        }
        _ => {
            t.insert(k, value(rng));
        }
    }
}

/// Byte-level damage: flips, deletions, insertions, truncation.
pub fn mutate_bytes(b: &mut Vec<u8>, rng: &mut Rng) {
    if b.is_empty() {
        b.extend_from_slice(rng.pick(EXTREMES).as_bytes());
        return;
    }
    let i = rng.below(b.len());
    match rng.below(6) {
        0 => b[i] ^= 1 << rng.below(8),
        1 => {
            let n = rng.below(16).min(b.len() - i);
            b.drain(i..i + n);
        }
        2 => {
            let tok = rng.pick(EXTREMES).as_bytes().to_vec();
            b.splice(i..i, tok);
        }
        3 => b.truncate(i),
        4 => b[i] = *rng.pick(b"=[]{}\"'.,#\n\\ 0e-"),
        _ => {
            let end = (i + 1 + rng.below(200)).min(b.len());
            let chunk = b[i..end].to_vec();
            b.splice(i..i, chunk);
        }
    }
}

/// A mutant of `seed` (TOML text): 1-3 value-level changes, then byte damage at times.
pub fn mutate_toml(seed: &str, rng: &mut Rng) -> Vec<u8> {
    let mut out = match seed.parse::<toml::Table>() {
        Ok(mut t) => {
            let n = *rng.pick(&[1, 1, 1, 1, 2, 2, 3]);
            for _ in 0..n {
                mutate_table(&mut t, rng, 0);
            }
            toml::to_string(&t)
                .unwrap_or_else(|_| seed.to_string())
                .into_bytes()
        }
        Err(_) => seed.as_bytes().to_vec(),
    };
    if rng.chance(0.3) {
        for _ in 0..1 + rng.below(4) {
            mutate_bytes(&mut out, rng);
        }
    }
    out
}

/// An input of the `set` target: a base pick, then 1-4 `KEY=VALUE` lines.
pub fn set_input(rng: &mut Rng) -> Vec<u8> {
    let mut s = String::new();
    s.push((b'0' + rng.below(10) as u8) as char);
    for _ in 0..1 + rng.below(3) {
        s.push('\n');
        s.push_str(&set_key(rng).replace('\n', " "));
        if !rng.chance(0.02) {
            s.push('=');
        }
        s.push_str(&set_value(rng).replace('\n', " "));
    }
    s.into_bytes()
}
