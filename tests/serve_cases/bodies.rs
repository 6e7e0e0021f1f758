use crate::serve_support::*;
use serde_json::{Value, json};
use std::process::Command;

/// The player data `dicycle simulate --animate` embeds in its page, for `set`.
fn cli_player(name: &str, set: &[(&str, &str)]) -> Value {
    let html = data_dir(name).with_extension("html");
    let mut c = Command::new(env!("CARGO_BIN_EXE_dicycle"));
    c.args(["simulate", "--animate"]).arg(&html);
    for (k, v) in set {
        c.args(["--set", &format!("{k}={v}")]);
    }
    let out = c.current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let html = std::fs::read_to_string(&html).unwrap();
    let open = "<script type=\"application/json\" id=\"run\">";
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end].replace("<\\/", "</")).unwrap()
}

/// `"player": true` gives the viewer's data, the same as `simulate --animate`'s: the
/// multibody tree's bodies with a pose of each per frame.
#[test]
fn simulate_gives_the_players_bodies_and_poses() {
    let s = start(&data_dir("player"), &[]);
    let set = [
        ("model", "multibody"),
        ("input.force", "60"),
        ("stop.t_end", "1.5"),
    ];
    let obj: serde_json::Map<String, Value> =
        set.iter().map(|(k, v)| (k.to_string(), json!(v))).collect();
    let r = post(
        &s.addr,
        "/api/simulate",
        &json!({"scenario": {"set": obj}, "samples": false, "player": true}),
    );
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    assert!(v.get("trajectory").is_none(), "samples: false");
    let player = &v["player"];
    let bodies = player["bodies"].as_array().expect("bodies").len();
    assert!(bodies >= 3, "{}", player["bodies"]);
    let poses = player["poses"].as_array().unwrap();
    assert_eq!(poses.len(), player["t"].as_array().unwrap().len());
    assert!(
        poses
            .iter()
            .all(|p| p.as_array().unwrap().len() == 7 * bodies)
    );
    assert_eq!(*player, cli_player("player-cli", &set));
    let plain = post(&s.addr, "/api/simulate", &json!({})).json();
    assert!(plain.get("player").is_none(), "off by default");
}

/// The ride's `hello` carries the bodies' shapes and each frame every body's pose, the
/// same bodies `simulate --animate` draws: the multibody tree's, the sketch otherwise.
/// The wheels sit on the axle: at the frame's x, one wheel radius up.
#[test]
fn ride_frames_carry_the_bodies_poses() {
    let s = start(&data_dir("ride-bodies"), &[]);
    let (_, ws) = websocket(&s.addr, "/api/ride", None);
    let mut ws = ws.expect("upgraded");
    assert_eq!(ws_recv(&mut ws)["type"], "hello", "the defaults' session");
    for model in ["multibody", "nonlinear"] {
        let start = json!({"type": "start", "scenario": {"set": {"model": model}}});
        ws_send(&mut ws, &start.to_string());
        let hello = ws_next(&mut ws, "hello");
        let bodies = hello["bodies"].as_array().expect("bodies");
        assert!(bodies.len() >= 3, "{model}: {}", hello["bodies"]);
        assert!(bodies.iter().all(|b| b["shape"].is_object()), "{model}");
        ws_send(&mut ws, r#"{"type": "command", "lean": 0.5}"#);
        let mut frame = ws_next(&mut ws, "frame");
        while frame["t"].as_f64().unwrap() < 0.5 {
            frame = ws_next(&mut ws, "frame");
        }
        let poses = frame["pose"]["bodies"].as_array().expect("pose.bodies");
        assert_eq!(poses.len(), bodies.len(), "{model}");
        let x = frame["state"][0].as_f64().unwrap();
        assert!(x > 0.01, "{model}: moving forward, x = {x}");
        for (b, p) in bodies.iter().zip(poses) {
            assert_eq!(b["name"], p["name"]);
            let q: Vec<f64> = serde_json::from_value(p["q"].clone()).unwrap();
            let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-9, "{model}: {p}");
            if p["name"].as_str().unwrap().starts_with("wheel") {
                let at: Vec<f64> = serde_json::from_value(p["p"].clone()).unwrap();
                assert!((at[0] - x).abs() < 1e-9, "{model}: {p} at x = {x}");
                assert!((at[2] - 0.127).abs() < 1e-9, "{model}: {p}");
            }
        }
    }
}
