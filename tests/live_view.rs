//! The Foxglove live view speaks the Foxglove WebSocket protocol: a client written from the
//! protocol (subprotocol `foxglove.sdk.v1`, JSON control messages, binary message frames) sees
//! the `/tf` and `/scene` channels advertised, subscribes, and receives the vehicle's pose and
//! the world's obstacles. And a SITL run with `--foxglove` still runs to the end.

mod common;
#[path = "common/procs.rs"]
mod procs;

use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};

use common::repo_path;
use rotorsim::record::live::{scene_entity_ids, LiveView, POSE_PERIOD, SCENE_PERIOD};
use rotorsim::world::WorldModel;
use serde_json::{json, Value};
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

type Client = WebSocket<MaybeTlsStream<TcpStream>>;

fn connect(addr: std::net::SocketAddr) -> Client {
    let mut request = format!("ws://{addr}").into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, response) = tungstenite::connect(request).expect("the live view accepts a Foxglove client");
    assert_eq!(
        response.headers().get("sec-websocket-protocol").unwrap(),
        "foxglove.sdk.v1"
    );
    if let MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    }
    ws
}

/// Text messages until one with `op`; returns it.
fn until_op(ws: &mut Client, op: &str) -> Value {
    loop {
        if let Message::Text(t) = ws.read().expect("a message before the timeout") {
            let v: Value = serde_json::from_str(&t).unwrap();
            if v["op"] == op {
                return v;
            }
        }
    }
}

/// The next binary message-data frame: (subscription id, payload).
fn next_data(ws: &mut Client) -> (u32, Vec<u8>) {
    loop {
        if let Message::Binary(b) = ws.read().expect("a message before the timeout") {
            // Opcode 1 (message data), u32 subscription id, u64 log time, payload.
            if b[0] == 1 {
                return (u32::from_le_bytes(b[1..5].try_into().unwrap()), b[13..].to_vec());
            }
        }
    }
}

/// The next message-data frame if one arrives within 30 ms.
fn try_next_data(ws: &mut Client) -> Option<(u32, Vec<u8>)> {
    if let MaybeTlsStream::Plain(tcp) = ws.get_ref() {
        tcp.set_read_timeout(Some(Duration::from_millis(30))).unwrap();
    }
    loop {
        match ws.read() {
            Ok(Message::Binary(b)) if b[0] == 1 => {
                return Some((u32::from_le_bytes(b[1..5].try_into().unwrap()), b[13..].to_vec()))
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) =>
            {
                return None
            }
            Err(e) => panic!("live view connection: {e}"),
        }
    }
}

fn contains_bytes(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

fn contains(haystack: &[u8], needle: &str) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle.as_bytes())
}

/// A client of `view` subscribed to `/tf` (subscription 1) and `/scene` (2).
fn subscribed(view: &LiveView) -> Client {
    let mut ws = connect(view.address());
    let advertised = until_op(&mut ws, "advertise");
    let channel = |topic: &str| {
        let c = advertised["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["topic"] == topic);
        c.unwrap_or_else(|| panic!("{topic} advertised: {advertised}")).clone()
    };
    let (tf, scene) = (channel("/tf"), channel("/scene"));
    assert_eq!(tf["schemaName"], "foxglove.FrameTransforms");
    assert_eq!(scene["schemaName"], "foxglove.SceneUpdate");
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": tf["id"]}, {"id": 2, "channelId": scene["id"]}]});
    ws.send(Message::Text(subscribe.to_string().into())).unwrap();
    let start = Instant::now();
    while view.clients() == 0 {
        assert!(start.elapsed() < Duration::from_secs(10), "the client never registered");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(100)); // let the subscription land
    ws
}

fn rotorsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
}

#[test]
fn a_foxglove_client_sees_the_pose_and_the_obstacles() {
    let world = WorldModel::load(&repo_path("worlds/obstacles.toml")).unwrap();
    let mut view = LiveView::start("127.0.0.1:0".parse().unwrap(), &world).expect("the view starts");
    let mut ws = subscribed(&view);
    let vehicle = &world.vehicles()[0].name;
    let (mut got_pose, mut got_scene) = (false, false);
    for k in 0..20 {
        view.pose(0, k * 4_000_000, &[1.0, 2.0, 3.0], &[1.0, 0.0, 0.0, 0.0]);
        std::thread::sleep(POSE_PERIOD + Duration::from_millis(5));
        let (sub, payload) = next_data(&mut ws);
        match sub {
            1 => got_pose |= contains(&payload, &format!("{vehicle}/base_link")),
            2 => {
                for id in scene_entity_ids(&world) {
                    assert!(contains(&payload, &id), "scene entity {id} missing");
                }
                got_scene = true;
            }
            other => panic!("unknown subscription {other}"),
        }
        if got_pose && got_scene {
            break;
        }
    }
    assert!(got_pose && got_scene, "pose {got_pose}, scene {got_scene}");
    // Ground, every obstacle, every vehicle.
    let ids = scene_entity_ids(&world);
    assert_eq!(
        ids.len(),
        1 + world.obstacles().len() + world.vehicles().len(),
        "{ids:?}"
    );
}

/// A scripted event moves the door: the view redraws it where the physics has it, and sends the
/// scene with the poses (not only every second) while it moves.
///
/// The door starts moving right after a scene went out, so a view that only sent the periodic
/// scene would show no new door pose until [`SCENE_PERIOD`] later; the test wants three scenes
/// with the door at three new places before then.
#[test]
fn a_moved_obstacle_is_redrawn_where_it_is() {
    let world = WorldModel::load(&repo_path("worlds/obstacles.toml")).unwrap();
    let door = world
        .obstacles()
        .iter()
        .position(|o| o.shape.name == "door")
        .expect("the door");
    assert!(world.obstacles()[door].movable);
    let mut view = LiveView::start("127.0.0.1:0".parse().unwrap(), &world).expect("the view starts");
    let mut ws = subscribed(&view);
    let x = 12.345_f64;
    let at = |k: u64| x + k as f64 * 1e-3;
    let drawn_at =
        |payload: &[u8], at: f64| contains_bytes(payload, &at.to_le_bytes()) || contains(payload, &format!("{at}"));
    // The first pose sends the scene with the door where the world has it; no later scene can
    // come from the periodic send before `scene_sent + SCENE_PERIOD`.
    let scene_sent = Instant::now();
    view.pose(0, 0, &[1.0, 2.0, 3.0], &[1.0, 0.0, 0.0, 0.0]);
    let first = loop {
        if let (2, payload) = next_data(&mut ws) {
            break payload;
        }
    };
    assert!(
        !drawn_at(&first, at(1)),
        "the door is drawn where the world has it before it moves"
    );
    // (k, wall time since `scene_sent`) of each new door pose seen in a scene message.
    let mut seen: Vec<(u64, Duration)> = Vec::new();
    let mut scenes = 0;
    for k in 1.. {
        if seen.len() >= 3 || scene_sent.elapsed() > 4 * SCENE_PERIOD {
            break;
        }
        view.update_obstacles(|i| {
            let mut p = world.obstacles()[i].shape.pose;
            if i == door {
                p.translation.x = at(k);
            }
            p
        });
        view.pose(0, k * 4_000_000, &[1.0, 2.0, 3.0], &[1.0, 0.0, 0.0, 0.0]);
        std::thread::sleep(POSE_PERIOD + Duration::from_millis(5));
        while let Some((sub, payload)) = try_next_data(&mut ws) {
            if sub == 2 {
                scenes += 1;
                let new = (1..=k).find(|&j| drawn_at(&payload, at(j)) && !seen.iter().any(|s| s.0 == j));
                if let Some(j) = new {
                    seen.push((j, scene_sent.elapsed()));
                }
            }
        }
    }
    assert!(
        seen.len() >= 3,
        "the door drawn at its new places: {seen:?} ({scenes} scene messages)"
    );
    assert!(
        seen[2].1 < SCENE_PERIOD,
        "scenes go out with the poses while the door moves, not every {SCENE_PERIOD:?}: \
         door poses (step, wall time) seen {seen:?} ({scenes} scene messages)"
    );
}

#[test]
fn a_sitl_run_with_a_live_view_runs_to_the_end() {
    let inst = procs::TestInstance::new("fx");
    let dir = procs::TempDir::new("fx");
    let world = procs::patient_world("worlds/hover.toml", &dir);
    let out = rotorsim()
        .args(["sitl", world.to_str().unwrap(), "--instance", inst.id(), "--no-record"])
        .args([
            "--foxglove",
            "127.0.0.1:0",
            "--speed",
            "100",
            "--estimator",
            "ground-truth",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("Foxglove live view"), "{stdout}");
    assert!(stdout.contains("2501 ticks"), "{stdout}");
    // Port 0 is resolved to the port actually served, which is the one printed.
    assert!(
        !stdout.contains("ws://127.0.0.1:0 "),
        "the printed address names a real port: {stdout}"
    );
}
