//! Target `cli`: generated argument vectors for the `dicycle` binary, each run as its
//! own process under a time limit. Every exit is 0, 1 or 2 (never a panic's 101 or a
//! signal), with at most one `error:` line and no backtrace.

use super::mutate::{self, Rng};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A process still running after this long is a hang (the slowest valid command in the
/// vocabulary takes a few seconds).
const PROCESS_LIMIT: Duration = Duration::from_secs(60);

const SCENARIOS: &[&str] = &[
    "scenarios/push.toml",
    "scenarios/cruise-limit.toml",
    "scenarios/fig08-simulink-82N.toml",
    "scenarios/fig11-simulationx-initial.toml",
    "scenarios/heavy-rider.toml",
    "models/seed-transporter.toml",
    "/dev/null",
    "missing.toml",
    "",
];
const STUDIES: &[&str] = &[
    "studies/beta-effect.toml",
    "studies/comparison.toml",
    "studies/table4.toml",
    "studies/table5-iteration1.toml",
    "scenarios/push.toml",
    "/dev/null",
    "missing.toml",
];
const COMPONENTS: &[&str] = &[
    "models/seed-transporter.toml",
    "models/analytic-equivalent.toml",
    "scenarios/push.toml",
    "/dev/null",
    "missing.toml",
    "",
];
const FORMATS: &[&str] = &["table", "json", "csv", "yaml"];

fn value(rng: &mut Rng) -> String {
    match rng.below(3) {
        0 => rng
            .pick(&[
                "0", "5", "-5", "82", "15", "5deg", "20km/h", "1e-200", "1e300", "nan", "-1",
            ])
            .to_string(),
        _ => mutate::set_value(rng),
    }
}

/// Flags every scenario-taking subcommand has.
fn common(rng: &mut Rng, args: &mut Vec<String>) {
    for _ in 0..rng.below(4) {
        match rng.below(4) {
            0 => args.extend(["--scenario".into(), rng.pick(SCENARIOS).to_string()]),
            1 => args.extend(["--beta".into(), value(rng)]),
            _ => args.extend([
                "--set".into(),
                format!("{}={}", mutate::set_key(rng), value(rng)),
            ]),
        }
    }
}

fn simulate(rng: &mut Rng, out: &Path, args: &mut Vec<String>) {
    const FLAGS: &[&str] = &[
        "--force",
        "--theta0",
        "--t-end",
        "--rtol",
        "--atol",
        "--target-speed",
        "--model",
        "--stop",
        "--controller",
        "--components",
        "--format",
        "--out",
        "--plot",
        "--animate",
    ];
    common(rng, args);
    for _ in 0..rng.below(5) {
        let flag = *rng.pick(FLAGS);
        args.push(flag.into());
        let v = match flag {
            "--model" => rng
                .pick(&["linear", "nonlinear", "multibody", "x"])
                .to_string(),
            "--stop" => rng.pick(&["theta", "handlebar", "x"]).to_string(),
            "--controller" => rng.pick(&["none", "lqr", "pid"]).to_string(),
            "--components" => rng.pick(COMPONENTS).to_string(),
            "--format" => rng.pick(FORMATS).to_string(),
            "--out" => out.display().to_string(),
            "--animate" => out.join("a.html").display().to_string(),
            "--plot" => continue,
            _ => value(rng),
        };
        args.push(v);
    }
}

fn study_args(rng: &mut Rng, out: &Path, args: &mut Vec<String>, sweep: bool) {
    args.push(rng.pick(STUDIES).to_string());
    for _ in 0..rng.below(4) {
        match rng.below(if sweep { 6 } else { 4 }) {
            0 => args.extend(["--format".into(), rng.pick(FORMATS).to_string()]),
            1 if !sweep => args.extend(["--tol".into(), value(rng)]),
            1 | 2 => {
                let key = match rng.below(3) {
                    0 => rng
                        .pick(&["max_variants", "mode", "name", "vary.input.force"])
                        .to_string(),
                    _ => mutate::set_key(rng),
                };
                args.extend(["--set".into(), format!("{key}={}", value(rng))]);
            }
            3 => args.extend(["--set".into(), "max_variants=20".into()]),
            4 => args.extend(["--out".into(), out.display().to_string()]),
            _ => args.push(rng.pick(&["--resume", "--plot"]).to_string()),
        }
    }
}

/// One argument vector; `out` is this case's own scratch folder.
pub fn argv(rng: &mut Rng, out: &Path) -> Vec<String> {
    let mut args: Vec<String> = vec![];
    match rng.below(11) {
        0 | 1 => {
            args.push("simulate".into());
            simulate(rng, out, &mut args);
        }
        2 => {
            args.push("linearize".into());
            common(rng, &mut args);
        }
        3 => {
            args.push("inspect".into());
            if rng.chance(0.6) {
                args.push(rng.pick(COMPONENTS).to_string());
            }
            for _ in 0..rng.below(3) {
                let key = match rng.below(2) {
                    0 => rng.pick(mutate::KEYS).to_string(),
                    _ => format!("parts.{}", mutate::set_key(rng)),
                };
                args.extend(["--set".into(), format!("{key}={}", value(rng))]);
            }
        }
        4 => {
            args.push("sweep".into());
            study_args(rng, out, &mut args, true);
        }
        5 => {
            args.push("optimize".into());
            study_args(rng, out, &mut args, false);
        }
        6 => {
            args.extend(["control".into(), "design".into()]);
            common(rng, &mut args);
            if rng.chance(0.5) {
                args.extend([
                    "--q".into(),
                    rng.pick(&["1,1,10,1", "0,0,0,0", "1e300,1,1,1", "1,2", "x"])
                        .to_string(),
                ]);
            }
            if rng.chance(0.5) {
                args.extend(["--r".into(), value(rng)]);
            }
        }
        7 => {
            args.extend(["control".into(), "push-limit".into()]);
            common(rng, &mut args);
        }
        8 => {
            args.extend(["control".into(), "robustness".into(), "--samples".into()]);
            args.push(
                rng.pick(&[
                    "0",
                    "1",
                    "3",
                    "20",
                    "18446744073709551615",
                    "100000000",
                    "-1",
                    "x",
                ])
                .to_string(),
            );
            common(rng, &mut args);
            if rng.chance(0.3) {
                args.extend(["--out".into(), out.display().to_string()]);
            }
        }
        9 => args.extend(["report".into(), rng.pick(&["--bogus", "--out"]).to_string()]),
        _ => args.push(mutate::garbage(rng)),
    }
    // An argument cannot hold a NUL byte (execve).
    for a in &mut args {
        *a = a.replace('\0', "");
    }
    if rng.chance(0.1) {
        let i = rng.below(args.len() + 1);
        args.insert(
            i,
            rng.pick(&["--help", "--version", "--", "-x", ""])
                .to_string(),
        );
    }
    args
}

/// Runs one argument vector and checks how it ended.
pub fn check(args: &[String], out: &Path) -> Result<(), String> {
    let root = super::harness::root();
    let mut child = Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args(args)
        .current_dir(&root)
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn: {e}"))?;
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let o = std::thread::spawn(move || std::io::read_to_string(&mut so).unwrap_or_default());
    let e = std::thread::spawn(move || std::io::read_to_string(&mut se).unwrap_or_default());
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().map_err(|e| e.to_string())? {
            break s;
        }
        if started.elapsed() > PROCESS_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("still running after {PROCESS_LIMIT:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let (stdout, stderr) = (o.join().unwrap(), e.join().unwrap());
    let _ = std::fs::remove_dir_all(out);
    let code = status
        .code()
        .ok_or(format!("killed by a signal: {status:?}\n{stderr}"))?;
    if !(0..=2).contains(&code) {
        return Err(format!("exit status {code}\n{stderr}"));
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        return Err(format!("a panic, exit {code}\n{stderr}"));
    }
    let errors = stderr.lines().filter(|l| l.starts_with("error:")).count();
    match code {
        0 if errors > 0 => return Err(format!("exit 0 with an error\n{stderr}")),
        1 | 2 if errors != 1 => {
            return Err(format!("exit {code} without one error line\n{stderr}"));
        }
        _ => {}
    }
    if code == 0 && (stdout.contains("NaN") || stdout.contains("inf ") || stdout.contains("null")) {
        return Err(format!("exit 0 with a non-number in the output\n{stdout}"));
    }
    Ok(())
}

fn scratch(i: u64) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-cli/{i}"))
}

/// Kept argument vectors (fuzz/regressions/cli/*, one argument a line), then `n`
/// generated ones.
pub fn campaign(n: u64) {
    let mut rng = Rng::new(super::seed("cli"));
    let mut cases: Vec<(String, Vec<String>, PathBuf)> = vec![];
    for (j, (name, b)) in super::corpus("fuzz/regressions/cli")
        .into_iter()
        .enumerate()
    {
        let text = String::from_utf8_lossy(&b).into_owned();
        let out = scratch(n + j as u64);
        // `{out}` in a kept vector stands for the case's scratch folder.
        let args = text
            .lines()
            .map(|a| a.replace("{out}", &out.display().to_string()));
        cases.push((name, args.collect(), out));
    }
    for i in 0..n {
        let out = scratch(i);
        cases.push((format!("case {i}"), argv(&mut rng, &out), out));
    }
    let started = Instant::now();
    for (name, args, out) in &cases {
        if let Err(why) = check(args, out) {
            let path = super::save_failure("cli", args.join("\n").as_bytes());
            panic!(
                "fuzz cli: {name} {args:?}: {why}\n(saved to {})",
                path.display()
            );
        }
    }
    eprintln!(
        "fuzz cli: {} processes in {:.1} s",
        cases.len(),
        started.elapsed().as_secs_f64()
    );
}
