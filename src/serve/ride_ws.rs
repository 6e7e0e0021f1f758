//! The ride over a WebSocket: the client's commands in, a frame of the live run out at
//! 60 Hz, simulated time paced by the wall clock times the speed factor (docs/serve.md,
//! "The ride").

use super::Shared;
use super::error::ApiError;
use super::request::{self, ScenarioReq};
use crate::app::ride::{Frame, MAX_YAW_RATE, Ride};
use crate::control::SPEED_LIMIT;
use crate::output::animate::Scene;
use crate::scenario::ValidScenario;
use crate::sim::Sample;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::{Value, json};
use std::time::{Duration, Instant};

const FRAME: f64 = 1.0 / 60.0;

/// `?bundled=NAME`: the scenario to ride (else the defaults).
#[derive(Debug, Deserialize)]
pub struct RideQuery {
    pub bundled: Option<String>,
}

/// What a client sends (docs/serve.md, "Client → server").
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum ClientMsg {
    Start {
        scenario: Option<ScenarioReq>,
    },
    Command {
        lean: Option<f64>,
        target_speed: Option<f64>,
    },
    Steer {
        value: f64,
    },
    Push {
        force: Option<f64>,
        duration: Option<f64>,
    },
    Pause {
        paused: bool,
    },
    Step,
    Speed {
        factor: f64,
    },
    Reset,
}

/// Whether `origin` is this server's own page: the same host and port as the request's
/// `Host`, or loopback names for a loopback bind.
fn origin_ok(headers: &HeaderMap) -> bool {
    let Some(origin) = headers.get("origin").and_then(|o| o.to_str().ok()) else {
        return true;
    };
    let host = headers
        .get("host")
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    let rest = origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"));
    rest.is_some_and(|r| !host.is_empty() && r == host)
}

/// The ride's WebSocket upgrade; 403 unless the Origin is this server's.
#[utoipa::path(get, path = "/api/ride", params(("bundled" = Option<String>, Query, description = "a bundled scenario")),
    responses((status = 101, description = "the ride's WebSocket"), (status = 403, body = super::error::ErrorBody)))]
pub async fn upgrade(
    State(s): State<Shared>,
    Query(q): Query<RideQuery>,
    headers: HeaderMap,
    ws: WebSocketUpgrade,
) -> Response {
    if !origin_ok(&headers) {
        return ApiError::new(
            StatusCode::FORBIDDEN,
            "bad_input",
            "origin",
            "origin: the ride is open to this server's own page only",
        )
        .into_response();
    }
    let Ok(slot) = s.ride_slot() else {
        return ApiError::limit(
            StatusCode::TOO_MANY_REQUESTS,
            "max-jobs",
            "too many rides at once (4 per --max-jobs)",
        )
        .into_response();
    };
    let req = ScenarioReq {
        bundled: q.bundled,
        ..Default::default()
    };
    ws.on_upgrade(move |socket| async move {
        let _slot = slot;
        session(socket, s, req).await;
    })
}

/// A ride and the scenario it was built from (for the 3D view's bodies).
struct Built {
    ride: Ride,
    scenario: ValidScenario,
}

fn build(s: &Shared, req: &ScenarioReq) -> Result<Built, ApiError> {
    let scenario = request::scenario(req, &s.limits)?;
    Ok(Built {
        ride: Ride::new(&scenario)?,
        scenario,
    })
}

/// The 3D view's scene at frame `f`, as `simulate --animate` draws it: the multibody
/// tree's bodies, or the sketch sized from the vehicle for the analytic models.
fn scene(b: &Built, f: &Frame) -> Scene {
    let sample = [Sample {
        t: f.t,
        y: f.state,
        force: f.force,
        drive: None,
        wheels: None,
    }];
    let setup = b.ride.setup();
    Scene::of(setup, &b.scenario, &sample, setup.poses(&sample))
}

/// Each body's pose in a frame: `{name, p: [x, y, z], q: [w, x, y, z]}`.
fn poses(scene: &Scene) -> Vec<Value> {
    let row = scene.poses.first().map_or(&[][..], Vec::as_slice);
    scene
        .bodies
        .iter()
        .zip(row)
        .map(|(b, (p, q))| json!({"name": b["name"], "p": [p.x, p.y, p.z], "q": q}))
        .collect()
}

fn hello(b: &Built) -> Value {
    let ride = &b.ride;
    let setup = ride.setup();
    let (fwd, back) = ride.limits();
    let scene = scene(b, &ride.now());
    let channels = ride.channels();
    let mut units = json!({"t": "s", "speed": "m/s", "lean": "rad", "current": "A",
        "force": ride.command_unit(), "target_yaw_rate": "rad/s", "lateral_limit": "m/s^2"});
    for c in channels {
        units[c.name] = json!(c.unit);
    }
    json!({
        "type": "hello", "model": setup.model.name(), "dt": FRAME, "speed_limit": SPEED_LIMIT,
        "governed": [fwd, back], "lateral_limit": ride.lateral_limit(),
        "max_yaw_rate": ride.lateral_limit().map(|_| MAX_YAW_RATE),
        "channels": channels.iter().map(|c| c.name).collect::<Vec<_>>(),
        "units": units,
        "bodies": scene.bodies, "geometry": scene.geometry,
    })
}

fn frame_json(b: &Built, f: &Frame, wall: f64, paused: bool, factor: f64) -> Value {
    let scene = scene(b, f);
    json!({
        "type": "frame", "t": f.t, "wall": wall, "state": &f.state[..], "speed": f.speed, "lean": f.lean,
        "force": f.force, "current": f.current, "target_speed": f.target_speed,
        "governed_speed": f.governed_speed, "target_yaw_rate": f.target_yaw_rate,
        "saturated": f.saturated, "at_speed_limit": f.at_speed_limit,
        "paused": paused, "factor": factor,
        "pose": {"x": f.pose[0], "y": f.pose[1], "psi": f.pose[2], "theta": f.pose[3], "bodies": poses(&scene)},
    })
}

fn error_json(e: &ApiError) -> Value {
    json!({"type": "error", "error": e.info})
}

async fn send(socket: &mut WebSocket, v: &Value) -> bool {
    socket
        .send(Message::Text(v.to_string().into()))
        .await
        .is_ok()
}

struct Live {
    built: Built,
    paused: bool,
    factor: f64,
    /// Frames asked for while paused.
    steps: u32,
    ended_sent: bool,
}

/// Applies one client message; an error goes back to the client, the session stays.
fn apply(s: &Shared, live: &mut Live, text: &str) -> Result<Option<Value>, ApiError> {
    let msg: ClientMsg =
        serde_json::from_str(text).map_err(|e| ApiError::bad("type", format!("message: {e}")))?;
    match msg {
        ClientMsg::Start { scenario } => {
            live.built = build(s, &scenario.unwrap_or_default())?;
            live.ended_sent = false;
            return Ok(Some(hello(&live.built)));
        }
        ClientMsg::Command { lean, target_speed } => {
            let v = match (lean, target_speed) {
                (Some(l), None) if (-1.0..=1.0).contains(&l) => l * SPEED_LIMIT,
                (None, Some(v)) if v.is_finite() => v,
                _ => {
                    return Err(ApiError::bad(
                        "lean",
                        "command: give lean in [-1, 1] or a finite target_speed",
                    ));
                }
            };
            live.built.ride.command(v);
        }
        ClientMsg::Steer { value } if !(-1.0..=1.0).contains(&value) => {
            return Err(ApiError::bad("value", "steer: value must be in [-1, 1]"));
        }
        // The planar models do not turn: the ride ignores it there.
        ClientMsg::Steer { value } => live.built.ride.steer(value),
        ClientMsg::Push { force, duration } => {
            let (f, d) = (force.unwrap_or(150.0), duration.unwrap_or(0.2));
            if !(f.is_finite() && f.abs() <= 5000.0 && d > 0.0 && d <= 5.0) {
                return Err(ApiError::bad(
                    "force",
                    "push: |force| at most 5000 N, duration in (0, 5] s",
                ));
            }
            live.built.ride.push(f, d);
        }
        ClientMsg::Pause { paused } => live.paused = paused,
        ClientMsg::Step => live.steps += 1,
        ClientMsg::Speed { factor } => {
            if !(0.25..=2.0).contains(&factor) {
                return Err(ApiError::bad(
                    "factor",
                    format!("speed: factor = {factor}: must be in [0.25, 2]"),
                ));
            }
            live.factor = factor;
        }
        ClientMsg::Reset => {
            live.built.ride.reset();
            live.ended_sent = false;
        }
    }
    Ok(None)
}

async fn session(mut socket: WebSocket, s: Shared, req: ScenarioReq) {
    let built = match build(&s, &req) {
        Ok(b) => b,
        Err(e) => {
            let _ = send(&mut socket, &error_json(&e)).await;
            return;
        }
    };
    if !send(&mut socket, &hello(&built)).await {
        return;
    }
    let mut live = Live {
        built,
        paused: false,
        factor: 1.0,
        steps: 0,
        ended_sent: false,
    };
    let started = Instant::now();
    let mut last = Instant::now();
    let mut tick = tokio::time::interval(Duration::from_secs_f64(FRAME));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        tokio::select! {
            msg = socket.recv() => match msg {
                Some(Ok(Message::Text(t))) => match apply(&s, &mut live, t.as_str()) {
                    Ok(Some(v)) => if !send(&mut socket, &v).await { return },
                    Ok(None) => {}
                    Err(e) => if !send(&mut socket, &error_json(&e)).await { return },
                },
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => {}
            },
            _ = tick.tick() => {
                let now = Instant::now();
                let wall = now.duration_since(last).as_secs_f64();
                last = now;
                let dt = match (live.paused, live.steps) {
                    (false, _) => wall * live.factor,
                    (true, 0) => 0.0,
                    (true, _) => { live.steps -= 1; FRAME }
                };
                let frame = match live.built.ride.step(dt) {
                    Ok(f) => f,
                    Err(e) => {
                        let _ = send(&mut socket, &error_json(&ApiError::from_app(e, "ride"))).await;
                        return;
                    }
                };
                let v = frame_json(&live.built, &frame, started.elapsed().as_secs_f64(), live.paused, live.factor);
                if !send(&mut socket, &v).await { return }
                if let (Some(reason), false) = (frame.ended, live.ended_sent) {
                    live.ended_sent = true;
                    live.paused = true;
                    let end = json!({"type": "end", "t": frame.t, "reason": reason.name(),
                        "message": format!("the ride ended at t = {:.2} s: {}", frame.t, reason.name().replace('_', " "))});
                    if !send(&mut socket, &end).await { return }
                }
            }
        }
    }
}
