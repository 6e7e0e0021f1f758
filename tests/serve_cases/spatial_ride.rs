//! The spatial ride over the WebSocket (docs/serve.md, "The ride"): steer turns it.

use crate::serve_support::*;
use serde_json::Value;
use std::net::TcpStream;

/// Frames until simulated time `t`, the ride not ending; the last one.
fn frame_at(ws: &mut TcpStream, t: f64) -> Value {
    loop {
        let m = ws_recv(ws);
        assert_ne!(m["type"], "end", "{m}");
        if m["type"] == "frame" && num(&m["t"]) >= t {
            return m;
        }
    }
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("a number: {v}"))
}

/// `scenarios/slalom.toml` ridden at 2 m/s: steer right and the heading ψ goes negative,
/// then left and it goes positive; the pose is the state's (px, py, yaw, θ) and carries
/// every body of `hello`.
#[test]
fn spatial_ride_turns_with_steer() {
    let s = start(&data_dir("ride-spatial"), &[]);
    let (_, ws) = websocket(&s.addr, "/api/ride?bundled=scenarios/slalom.toml", None);
    let mut ws = ws.expect("upgraded");
    let hello = ws_next(&mut ws, "hello");
    assert_eq!(hello["model"], "spatial", "{hello}");
    assert_eq!(hello["channels"][6], "yaw", "{hello}");
    assert_eq!(hello["units"]["yaw"], "rad");
    assert_eq!(num(&hello["max_yaw_rate"]), 1.0);
    let bodies = hello["bodies"].as_array().expect("bodies").len();
    ws_send(&mut ws, r#"{"type": "speed", "factor": 2}"#);
    ws_send(&mut ws, r#"{"type": "command", "target_speed": 2.0}"#);
    let f = frame_at(&mut ws, 1.0);
    let t0 = num(&f["t"]);
    ws_send(&mut ws, r#"{"type": "steer", "value": 1}"#);
    let right = frame_at(&mut ws, t0 + 2.0);
    let psi = num(&right["pose"]["psi"]);
    assert!(psi < -0.5, "steered right: psi = {psi}");
    assert_eq!(num(&right["target_yaw_rate"]), -1.0);
    ws_send(&mut ws, r#"{"type": "steer", "value": -1}"#);
    let left = frame_at(&mut ws, num(&right["t"]) + 4.0);
    let psi = num(&left["pose"]["psi"]);
    assert!(psi > 0.5, "steered left: psi = {psi}");
    let (state, pose) = (&left["state"], &left["pose"]);
    for (k, i) in [("x", 4), ("y", 5), ("psi", 6), ("theta", 2)] {
        assert_eq!(pose[k], state[i], "{k}");
    }
    assert_eq!(pose["bodies"].as_array().expect("bodies").len(), bodies);
    let speed = num(&left["speed"]);
    assert!((speed - 2.0).abs() < 0.2, "speed {speed}");
    ws_send(&mut ws, r#"{"type": "steer", "value": 2}"#);
    let err = ws_next(&mut ws, "error");
    assert_eq!(err["error"]["key"], "value");
}
