//! A bounded load test of `dicycle serve` on loopback (docs/serve.md, "Load"): N clients
//! (default 50) each posting the same simulate request back to back for S seconds
//! (default 30); prints the latency percentiles, the error count, and beside them the
//! in-process solve time of the same scenario. Run by tools/serve-load.sh:
//! `cargo run --release --features serve --example serve_load -- ADDR [CLIENTS] [SECONDS]`.

#[path = "../tests/serve_support/client.rs"]
mod serve_support;

use dicycle::app::{self, ScenarioSpec};
use serde_json::json;
use std::time::{Duration, Instant};

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted.get(i).copied().unwrap_or(f64::NAN)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let addr = args
        .first()
        .cloned()
        .unwrap_or_else(|| "127.0.0.1:8787".into());
    let clients: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(50);
    let secs: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(30.0);
    let set = [("input.force", "82"), ("input.beta", "5deg")];
    let req = json!({"scenario": {"set": {"input.force": "82", "input.beta": "5deg"}}});
    let until = Instant::now() + Duration::from_secs_f64(secs);
    let threads: Vec<_> = (0..clients)
        .map(|_| {
            let (addr, req) = (addr.clone(), req.clone());
            std::thread::spawn(move || {
                let (mut lat, mut errors) = (vec![], 0u64);
                while Instant::now() < until {
                    let t = Instant::now();
                    let r = serve_support::post(&addr, "/api/simulate", &req);
                    lat.push(t.elapsed().as_secs_f64());
                    errors += u64::from(r.status != 200);
                }
                (lat, errors)
            })
        })
        .collect();
    let (mut lat, mut errors) = (vec![], 0);
    for t in threads {
        let (l, e) = t.join().expect("client");
        lat.extend(l);
        errors += e;
    }
    lat.sort_by(f64::total_cmp);
    let mut spec = ScenarioSpec::new();
    for (k, v) in set {
        spec = spec.set(k, v);
    }
    let mut solve = vec![];
    for _ in 0..200 {
        let t = Instant::now();
        let s = app::simulate(app::Simulate::new(spec.resolve().expect("valid")).sampled(true))
            .expect("runs");
        let _ = dicycle::output::trajectory_csv(&s.run, s.samples.as_deref().unwrap_or(&[]));
        solve.push(t.elapsed().as_secs_f64());
    }
    solve.sort_by(f64::total_cmp);
    let ms = |v: f64| v * 1e3;
    println!(
        "{clients} clients, {secs} s: {} requests, {errors} errors, {:.0} req/s",
        lat.len(),
        lat.len() as f64 / secs
    );
    println!(
        "simulate latency: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        ms(percentile(&lat, 0.5)),
        ms(percentile(&lat, 0.99)),
        ms(lat.last().copied().unwrap_or(f64::NAN))
    );
    println!(
        "in-process resolve + solve + trajectory: p50 {:.3} ms, p99 {:.3} ms",
        ms(percentile(&solve, 0.5)),
        ms(percentile(&solve, 0.99))
    );
    if errors > 0 {
        std::process::exit(1);
    }
}
