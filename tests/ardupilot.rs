//! The ArduPilot SITL JSON bridge, driven over real UDP by a test client written from the packet
//! layout in ArduPilot's `libraries/SITL/SIM_JSON.h` (ArduPilot itself is not built here). Replies
//! are read the way ArduPilot's `SIM_JSON.cpp` reads them (`strstr` for keys, `sscanf("[%f, %f,
//! %f]")` for vectors), and the physics is checked against analytic expectations computed from
//! the model's parameters, not against the simulator.
//!
//! Every bridge binds 127.0.0.1:0, so the tests run in parallel; they stop their bridge through
//! the stop flag, and only the "ArduPilot goes away" tests rely on the (generous) link timeout.

mod common;

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use common::repo_path;
use rotorsim::bridge::ardupilot::{params, Bridge, BridgeError, BridgeOptions, BridgeOutcome, MotorMap};
use rotorsim::math::STANDARD_GRAVITY;
use rotorsim::model::{load_vehicle, Spin, VehicleModel};
use rotorsim::run::RecordPaths;
use rotorsim::world::AutopilotConfig;
use rotorsim::world::WorldModel;

const G: f64 = STANDARD_GRAVITY;
/// Generous: a loaded CI machine must never make a test fail by waiting.
const CLIENT_TIMEOUT: Duration = Duration::from_secs(60);
/// Link timeout of the "ArduPilot goes away" tests, s: it ends them (waited for once, at the
/// end), so it is long enough that a descheduled client on a loaded machine never trips it.
const GONE_TIMEOUT_S: u64 = 15;

// ---------------------------------------------------------------------------------------------
// The test client: the servo packet from its documented layout, and ArduPilot's reader.

/// `uint16 magic, uint16 frame_rate, uint32 frame_count, uint16 pwm[n]`, little-endian, packed.
fn servo_packet(magic: u16, frame_rate: u16, frame_count: u32, pwm: &[u16], channels: usize) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(&magic.to_le_bytes());
    b.extend_from_slice(&frame_rate.to_le_bytes());
    b.extend_from_slice(&frame_count.to_le_bytes());
    for i in 0..channels {
        b.extend_from_slice(&pwm.get(i).copied().unwrap_or(1000).to_le_bytes());
    }
    b
}

/// C's `strtod`/`atof`: the longest prefix that is a number (0 if none).
fn strtod(s: &str) -> (f64, usize) {
    let mut best = (0.0, 0);
    for end in 1..=s.len().min(40) {
        if !s.is_char_boundary(end) {
            continue;
        }
        if let Ok(v) = s[..end].parse::<f64>() {
            best = (v, end);
        }
    }
    best
}

/// `sscanf(p, "[%f, %f, %f]")` (or four): the number of values converted. A literal must match
/// exactly, a space in the format matches any whitespace including none, `%f` skips leading
/// whitespace.
fn sscanf_vector(p: &str, n: usize) -> (usize, Vec<f64>) {
    let mut rest = p;
    let mut out = Vec::new();
    if !rest.starts_with('[') {
        return (0, out);
    }
    rest = &rest[1..];
    for i in 0..n {
        if i > 0 {
            // ", " in the format.
            if !rest.starts_with(',') {
                return (out.len(), out);
            }
            rest = rest[1..].trim_start();
        }
        let t = rest.trim_start();
        let (v, used) = strtod(t);
        if used == 0 {
            return (out.len(), out);
        }
        out.push(v);
        rest = &t[used..];
    }
    (out.len(), out)
}

/// The sensor state ArduPilot's JSON backend reads from what it received.
#[derive(Debug, Clone, PartialEq)]
struct ApState {
    timestamp: f64,
    gyro: [f64; 3],
    accel_body: [f64; 3],
    position: [f64; 3],
    velocity: [f64; 3],
    quaternion: [f64; 4],
}

/// SIM_JSON.cpp `recv_fdm` + `parse_sensors`: newlines become NULs, the text between the last
/// two NULs is the message; each key is found with `strstr(strstr(json, section) +
/// strlen(section) + 1, key)` and its value starts `strlen(key) + 2` bytes later.
fn ardupilot_read(received: &[u8]) -> Option<ApState> {
    let buf: Vec<u8> = received.iter().map(|&b| if b == b'\n' { 0 } else { b }).collect();
    let p2 = buf.iter().rposition(|&b| b == 0)?;
    if p2 == 0 {
        return None;
    }
    let p1 = buf[..p2].iter().rposition(|&b| b == 0)?;
    let json = std::str::from_utf8(&buf[p1 + 1..p2]).ok()?;
    let value = |section: &str, key: &str| -> Option<&str> {
        let s = json.find(section)?;
        let after = json.get(s + section.len() + 1..)?;
        let k = after.find(key)?;
        after.get(k + key.len() + 2..)
    };
    let vec3 = |section: &str, key: &str| -> Option<[f64; 3]> {
        let (n, v) = sscanf_vector(value(section, key)?, 3);
        (n == 3).then(|| [v[0], v[1], v[2]])
    };
    let (nq, q) = sscanf_vector(value("", "quaternion")?, 4);
    Some(ApState {
        timestamp: strtod(value("", "timestamp")?).0,
        gyro: vec3("imu", "gyro")?,
        accel_body: vec3("imu", "accel_body")?,
        position: vec3("", "position")?,
        velocity: vec3("", "velocity")?,
        quaternion: (nq == 4).then(|| [q[0], q[1], q[2], q[3]])?,
    })
}

fn euler(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    [
        (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y)),
        (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin(),
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)),
    ]
}

struct Client {
    sock: UdpSocket,
    bridge: SocketAddr,
    rate: u16,
}

impl Client {
    fn new(bridge: SocketAddr) -> Client {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(CLIENT_TIMEOUT)).unwrap();
        Client {
            sock,
            bridge,
            rate: 1000,
        }
    }

    fn send_raw(&self, bytes: &[u8]) {
        self.sock.send_to(bytes, self.bridge).unwrap();
    }

    fn recv(&self) -> Vec<u8> {
        let mut buf = [0u8; 4096];
        let (n, from) = self.sock.recv_from(&mut buf).expect("a reply from the bridge");
        assert_eq!(from, self.bridge);
        buf[..n].to_vec()
    }

    /// One lockstep exchange; the raw reply.
    fn exchange(&self, frame_count: u32, pwm: &[u16]) -> Vec<u8> {
        self.send_raw(&servo_packet(18458, self.rate, frame_count, pwm, 16));
        self.recv()
    }

    fn step(&self, frame_count: u32, pwm: &[u16]) -> ApState {
        let r = self.exchange(frame_count, pwm);
        ardupilot_read(&r).unwrap_or_else(|| panic!("ArduPilot could not read {:?}", String::from_utf8_lossy(&r)))
    }
}

// ---------------------------------------------------------------------------------------------
// Worlds and bridges.

fn model(file: &str) -> VehicleModel {
    load_vehicle(&repo_path(&format!("models/{file}"))).unwrap()
}

/// A world with one vehicle; `extra` goes into its `[[vehicles]]` table.
fn world(model_file: &str, position: [f64; 3], yaw_deg: f64, extra: &str) -> WorldModel {
    let text = format!(
        "[physics]\ndt = 0.001\nseed = 3\n\n[[vehicles]]\nname = \"quad\"\nmodel = \"../models/{model_file}\"\n\
         position = {position:?}\nrpy = [0.0, 0.0, {}]\n{extra}\n[vehicles.sensors]\npreset = \"thesis\"\n",
        yaw_deg.to_radians()
    );
    WorldModel::from_str(&text, &repo_path("tests/ardupilot_inline.toml")).unwrap()
}

/// x_quad standing on its legs (their bottoms are 0.12 m below the base link).
fn on_ground(yaw_deg: f64) -> WorldModel {
    world("x_quad.urdf", [0.0, 0.0, 0.12], yaw_deg, "")
}

/// x_quad hovering at 10 m (rotors at the hover speed).
fn in_air(model_file: &str) -> WorldModel {
    world(model_file, [0.0, 0.0, 10.0], 0.0, "hover = true")
}

struct Running {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    handle: JoinHandle<Result<BridgeOutcome, BridgeError>>,
}

fn start_with(w: WorldModel, timeout_s: f64, paths: RecordPaths) -> Running {
    let stop = Arc::new(AtomicBool::new(false));
    let opts = BridgeOptions {
        bind: Some("127.0.0.1:0".parse().unwrap()),
        timeout_s,
        stop: Some(stop.clone()),
        ..Default::default()
    };
    let bridge = Bridge::new(w, opts, &paths).unwrap();
    let addr = bridge.local_addr();
    assert_ne!(addr.port(), 0);
    Running {
        addr,
        stop,
        handle: std::thread::spawn(move || bridge.run()),
    }
}

fn start(w: WorldModel) -> Running {
    start_with(w, 600.0, RecordPaths::default())
}

impl Running {
    fn finish(self) -> BridgeOutcome {
        self.stop.store(true, Ordering::SeqCst);
        self.handle
            .join()
            .expect("the bridge thread does not panic")
            .expect("the bridge ends cleanly")
    }
}

/// PWM (µs, rounded) for a rotor speed under the default map: linear in speed over 1000–2000.
fn pwm_for(w: f64, w_max: f64) -> u16 {
    (1000.0 + 1000.0 * w / w_max).round() as u16
}

fn speed_of(pwm: u16, w_max: f64) -> f64 {
    (pwm as f64 - 1000.0) / 1000.0 * w_max
}

// ---------------------------------------------------------------------------------------------
// Framing.

#[test]
fn a_reply_has_ardupilots_exact_framing_and_parses_with_its_reader() {
    let b = start(on_ground(0.0));
    let c = Client::new(b.addr);
    let r1 = c.exchange(0, &[1000; 4]);
    let text = String::from_utf8(r1.clone()).unwrap();
    assert!(text.starts_with("\n{\"timestamp\":"), "{text:?}");
    assert!(text.ends_with("}\n"), "{text:?}");
    assert_eq!(
        text.matches('\n').count(),
        2,
        "a newline before and after the object only: {text:?}"
    );
    assert!(!text.contains([' ', '\t', '\r']), "no whitespace anywhere: {text:?}");
    for key in [
        "\"imu\":{\"gyro\":[",
        ",\"accel_body\":[",
        "]},\"position\":[",
        ",\"velocity\":[",
        ",\"quaternion\":[",
    ] {
        assert!(text.contains(key), "{key} in {text:?}");
    }
    // ArduPilot's reader finds every mandatory field with all components.
    let s = ardupilot_read(&r1).unwrap();
    assert!(
        (s.timestamp - 0.001).abs() < 1e-12,
        "one physics step of 1/1000 s: {}",
        s.timestamp
    );
    // It is also plain JSON with the same numbers (the text is not merely strstr-compatible).
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    assert_eq!(v["timestamp"].as_f64().unwrap(), s.timestamp);
    assert_eq!(
        v["imu"]["accel_body"][2].as_f64().unwrap() as f32,
        s.accel_body[2] as f32
    );
    assert_eq!(v["quaternion"].as_array().unwrap().len(), 4);
    // ArduPilot buffers what it receives and parses the last complete line: two replies in one
    // buffer read as the second.
    let r2 = c.exchange(1, &[1000; 4]);
    let both: Vec<u8> = r1.iter().chain(&r2).copied().collect();
    assert!((ardupilot_read(&both).unwrap().timestamp - 0.002).abs() < 1e-12);
    // The 32-channel packet is served the same way.
    let r3 = {
        c.send_raw(&servo_packet(29569, 1000, 2, &[1000; 4], 32));
        c.recv()
    };
    assert!((ardupilot_read(&r3).unwrap().timestamp - 0.003).abs() < 1e-12);
    let out = b.finish();
    assert_eq!(out.report.frames, 3);
    assert_eq!(out.report.physics_steps, 3);
}

// ---------------------------------------------------------------------------------------------
// Frames and physics.

#[test]
fn at_rest_on_the_ground_the_imu_reads_minus_g_and_the_attitude_is_the_heading() {
    // ENU yaw is counter-clockwise from east, NED yaw clockwise from north: ψ_ned = 90° − ψ_enu.
    for yaw_enu in [0.0, 30.0, -120.0] {
        let b = start(on_ground(yaw_enu));
        let c = Client::new(b.addr);
        let states: Vec<ApState> = (0..300).map(|k| c.step(k, &[1000; 4])).collect();
        let last = &states[200..];
        let mean = |f: &dyn Fn(&ApState) -> f64| last.iter().map(f).sum::<f64>() / last.len() as f64;
        let accel = [
            mean(&|s| s.accel_body[0]),
            mean(&|s| s.accel_body[1]),
            mean(&|s| s.accel_body[2]),
        ];
        assert!(
            accel[0].abs() < 0.05 && accel[1].abs() < 0.05,
            "yaw {yaw_enu}: accel {accel:?}"
        );
        assert!(
            (accel[2] + G).abs() < 0.05,
            "specific force up = −g along FRD z: {accel:?}"
        );
        for s in last {
            assert!(s.gyro.iter().all(|g| g.abs() < 0.02), "at rest: gyro {:?}", s.gyro);
            assert!(
                s.velocity.iter().all(|v| v.abs() < 0.01),
                "at rest: velocity {:?}",
                s.velocity
            );
            assert!(
                s.position.iter().all(|p| p.abs() < 0.01),
                "at home: position {:?}",
                s.position
            );
            let [roll, pitch, yaw] = euler(s.quaternion);
            assert!(roll.abs() < 0.01 && pitch.abs() < 0.01, "level: {roll} {pitch}");
            let expected = (90.0 - yaw_enu).rem_euclid(360.0);
            let got = yaw.to_degrees().rem_euclid(360.0);
            let diff = (got - expected + 180.0).rem_euclid(360.0) - 180.0;
            assert!(
                diff.abs() < 0.05,
                "ENU yaw {yaw_enu} deg: NED yaw {got} deg, expected {expected}"
            );
        }
        b.finish();
    }
}

/// Vertical flight of a level quad with every rotor at one commanded speed: m dv/dt = Σ kf ω(t)²
/// − m g − c v, ω(t) = ω_c + (ω_0 − ω_c) e^(−t/τ) (the first-order motor lag solved exactly),
/// c = the body's linear drag along z. RK4 at 10 µs; returns (height gained, climb rate).
fn vertical_prediction(m: &VehicleModel, w0: f64, wc: f64, t_end: f64) -> (f64, f64) {
    let kf: f64 = m.rotors.iter().map(|r| r.motor_constant).sum();
    let tau = if wc >= w0 {
        m.rotors[0].time_constant_up_s
    } else {
        m.rotors[0].time_constant_down_s
    };
    let c = m.aero.linear_drag_b.z;
    let accel = |t: f64, v: f64| {
        let w = wc + (w0 - wc) * (-t / tau).exp();
        (kf * w * w - c * v) / m.mass_kg - G
    };
    let (mut t, mut z, mut v) = (0.0, 0.0, 0.0);
    let h = 1e-5;
    for _ in 0..(t_end / h).round() as u64 {
        let k1v = accel(t, v);
        let k1z = v;
        let k2v = accel(t + h / 2.0, v + h / 2.0 * k1v);
        let k2z = v + h / 2.0 * k1v;
        let k3v = accel(t + h / 2.0, v + h / 2.0 * k2v);
        let k3z = v + h / 2.0 * k2v;
        let k4v = accel(t + h, v + h * k3v);
        let k4z = v + h * k3v;
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        z += h / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z);
        t += h;
    }
    (z, v)
}

#[test]
fn equal_pwm_above_hover_climbs_at_the_rate_the_model_predicts() {
    let m = model("x_quad.urdf");
    let w_max = m.rotors[0].max_speed_rad_s;
    let w_hover = m.hover_speed(G);
    let pwm = pwm_for(1.15 * w_hover, w_max);
    let wc = speed_of(pwm, w_max);
    let b = start(in_air("x_quad.urdf"));
    let c = Client::new(b.addr);
    let states: Vec<ApState> = (0..1000).map(|k| c.step(k, &[pwm; 4])).collect();
    b.finish();
    // NED: climbing is D decreasing, monotonically once the rotors have spun up.
    assert!(states.windows(2).skip(50).all(|w| w[1].position[2] < w[0].position[2]));
    for &n in &[250usize, 500, 1000] {
        let s = &states[n - 1];
        let t = n as f64 * 0.001;
        assert!((s.timestamp - t).abs() < 1e-9);
        let (dz, vz) = vertical_prediction(&m, w_hover, wc, t);
        assert!(
            (-s.position[2] - dz).abs() < 1e-5,
            "t {t}: climbed {} m, predicted {dz}",
            -s.position[2]
        );
        assert!(
            (-s.velocity[2] - vz).abs() < 1e-5,
            "t {t}: climb rate {}, predicted {vz}",
            -s.velocity[2]
        );
        assert!(
            s.position[0].abs() < 1e-6 && s.position[1].abs() < 1e-6,
            "straight up: {:?}",
            s.position
        );
        // The accelerometer reads thrust and drag over mass (specific force), along −FRD z.
        let kf: f64 = m.rotors.iter().map(|r| r.motor_constant).sum();
        let w = wc + (w_hover - wc) * (-t / m.rotors[0].time_constant_up_s).exp();
        let specific = (kf * w * w - m.aero.linear_drag_b.z * vz) / m.mass_kg;
        assert!(
            (s.accel_body[2] + specific).abs() < 0.05,
            "t {t}: accel_body {:?}, expected −{specific}",
            s.accel_body
        );
    }
}

/// Body rate about one axis under a constant torque that follows the motor lag:
/// I dΩ/dt = τ(t) − c |Ω| Ω, τ(t) = Σ_i a_i ω_i(t)² + b_i dω_i/dt. RK4 at 10 µs.
fn rate_prediction(inertia: f64, c: f64, rotors: &[(f64, f64, f64, f64, f64)], t_end: f64) -> f64 {
    // (ω0, ωc, τ_lag, a, b) per rotor.
    let torque = |t: f64| -> f64 {
        rotors
            .iter()
            .map(|&(w0, wc, lag, a, b)| {
                let e = (-t / lag).exp();
                let w = wc + (w0 - wc) * e;
                let wdot = -(w0 - wc) / lag * e;
                a * w * w + b * wdot
            })
            .sum()
    };
    let f = |t: f64, r: f64| (torque(t) - c * r.abs() * r) / inertia;
    let (mut t, mut r) = (0.0, 0.0);
    let h = 1e-5;
    for _ in 0..(t_end / h).round() as u64 {
        let k1 = f(t, r);
        let k2 = f(t + h / 2.0, r + h / 2.0 * k1);
        let k3 = f(t + h / 2.0, r + h / 2.0 * k2);
        let k4 = f(t + h, r + h * k3);
        r += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += h;
    }
    r
}

/// Flies `frames` frames at hover ± `delta` µs on the given ArduCopter servos (1-based) and
/// returns the last state and the rotor speeds commanded, in motor order.
fn differential(model_file: &str, up: [usize; 2], delta: i32, frames: u32) -> (ApState, Vec<f64>, VehicleModel) {
    let m = model(model_file);
    let w_max = m.rotors[0].max_speed_rad_s;
    let hover = pwm_for(m.hover_speed(G), w_max) as i32;
    let mut pwm = [0u16; 4];
    for (servo, slot) in pwm.iter_mut().enumerate() {
        let sign = if up.contains(&(servo + 1)) { 1 } else { -1 };
        *slot = (hover + sign * delta) as u16;
    }
    let b = start(in_air(model_file));
    let c = Client::new(b.addr);
    let mut last = None;
    for k in 0..frames {
        last = Some(c.step(k, &pwm));
    }
    b.finish();
    // Which rotor each servo drives, from the rotor table (ArduCopter quad X by position/spin).
    let map = MotorMap::new(&m, &AutopilotConfig::default()).unwrap();
    let commanded = map
        .servo_of_rotor
        .iter()
        .map(|&s| speed_of(pwm[s - 1], w_max))
        .collect();
    (last.unwrap(), commanded, m)
}

#[test]
fn more_thrust_on_the_left_motors_rolls_right_as_arducopter_expects() {
    // ArduCopter quad X: servo 2 rear-left, servo 3 front-left. Roll right is positive FRD roll.
    for model_file in ["x_quad.urdf", "x500.urdf"] {
        let (s, commanded, m) = differential(model_file, [2, 3], 40, 200);
        let [roll, _, _] = euler(s.quaternion);
        assert!(s.gyro[0] > 0.3, "{model_file}: rolls right: p = {}", s.gyro[0]);
        assert!(roll > 0.0, "{model_file}: right wing down: roll {roll}");
        // Roll torque about x (FLU and FRD agree on x): Σ y_i kf ω_i², y measured from the CoM.
        let w0 = m.hover_speed(G);
        let rotors: Vec<_> = m
            .rotors
            .iter()
            .zip(&commanded)
            .map(|(r, &wc)| {
                let lag = if wc >= w0 {
                    r.time_constant_up_s
                } else {
                    r.time_constant_down_s
                };
                (w0, wc, lag, (r.position_b.y - m.com_b.y) * r.motor_constant, 0.0)
            })
            .collect();
        // Not in the prediction: the x500's rotor drag on the hubs' velocity from the roll
        // itself (hubs 6 cm above the centre of mass), under 1 % here; IMU noise and bias.
        let p = rate_prediction(m.inertia_b[(0, 0)], m.aero.angular_drag_b.x, &rotors, 0.2);
        assert!(
            (s.gyro[0] - p).abs() < 0.03 * p + 0.02,
            "{model_file}: p = {} rad/s, predicted {p}",
            s.gyro[0]
        );
        assert!(
            s.gyro[1].abs() < 0.05 * p && s.gyro[2].abs() < 0.05 * p,
            "{model_file}: pure roll: {:?}",
            s.gyro
        );
    }
}

#[test]
fn more_thrust_on_the_front_motors_pitches_nose_up() {
    // Servo 1 front-right, servo 3 front-left; nose up is positive FRD pitch.
    let (s, commanded, m) = differential("x_quad.urdf", [1, 3], 40, 200);
    let [_, pitch, _] = euler(s.quaternion);
    assert!(
        s.gyro[1] > 0.3 && pitch > 0.0,
        "nose up: q = {}, pitch {pitch}",
        s.gyro[1]
    );
    // FLU torque about y is −x T; FRD y is −FLU y, so the FRD pitch torque is +x T.
    let w0 = m.hover_speed(G);
    let rotors: Vec<_> = m
        .rotors
        .iter()
        .zip(&commanded)
        .map(|(r, &wc)| {
            (
                w0,
                wc,
                r.time_constant_up_s,
                (r.position_b.x - m.com_b.x) * r.motor_constant,
                0.0,
            )
        })
        .collect();
    let q = rate_prediction(m.inertia_b[(1, 1)], m.aero.angular_drag_b.y, &rotors, 0.2);
    assert!(
        (s.gyro[1] - q).abs() < 0.03 * q + 0.02,
        "q = {} rad/s, predicted {q}",
        s.gyro[1]
    );
}

#[test]
fn more_speed_on_the_counter_clockwise_motors_yaws_right() {
    // Servos 1 and 2 turn CCW: their reaction torque turns the frame clockwise seen from above,
    // which is positive NED/FRD yaw.
    let (s, commanded, m) = differential("x_quad.urdf", [1, 2], 60, 200);
    assert!(s.gyro[2] > 0.1, "yaws right: r = {}", s.gyro[2]);
    // FLU z torque of rotor i: −d_i km_i ω² (drag) − d_i J_r dω/dt (spin-up reaction); FRD z = −FLU z.
    let w0 = m.hover_speed(G);
    let rotors: Vec<_> = m
        .rotors
        .iter()
        .zip(&commanded)
        .map(|(r, &wc)| {
            let d = r.spin.sign();
            (
                w0,
                wc,
                r.time_constant_up_s,
                d * r.moment_constant * r.motor_constant,
                d * r.inertia_kg_m2,
            )
        })
        .collect();
    let r = rate_prediction(m.inertia_b[(2, 2)], m.aero.angular_drag_b.z, &rotors, 0.2);
    assert!(
        (s.gyro[2] - r).abs() < 0.05 * r + 0.01,
        "r = {} rad/s, predicted {r}",
        s.gyro[2]
    );
}

// ---------------------------------------------------------------------------------------------
// Lost, repeated and malformed packets.

#[test]
fn a_repeated_frame_count_gets_the_identical_reply_and_does_not_step() {
    let m = model("x_quad.urdf");
    let pwm = pwm_for(1.1 * m.hover_speed(G), m.rotors[0].max_speed_rad_s);
    let b = start(in_air("x_quad.urdf"));
    let c = Client::new(b.addr);
    for k in 0..10 {
        c.step(k, &[pwm; 4]);
    }
    let first = c.exchange(10, &[pwm; 4]);
    // ArduPilot lost that reply and resends the frame (it would carry the same PWM; different
    // PWM here shows the repeat is not applied either).
    let again = c.exchange(10, &[2000; 4]);
    let third = c.exchange(10, &[1000; 4]);
    assert_eq!(first, again, "byte-identical resend");
    assert_eq!(first, third);
    let next = ardupilot_read(&c.exchange(11, &[pwm; 4])).unwrap();
    let before = ardupilot_read(&first).unwrap();
    assert!(
        (next.timestamp - before.timestamp - 0.001).abs() < 1e-12,
        "one step after the repeats"
    );
    let out = b.finish();
    assert_eq!(out.report.resent, 2);
    assert_eq!(out.report.frames, 12);
    assert_eq!(out.report.physics_steps, 12);
    assert!((out.summary.sim_time_s - 0.012).abs() < 1e-12);
}

#[test]
fn a_frame_count_jump_or_restart_is_logged_and_served_as_the_next_frame() {
    let b = start(on_ground(0.0));
    let c = Client::new(b.addr);
    for k in 0..5 {
        c.step(k, &[1000; 4]);
    }
    let t_jump = c.step(100, &[1000; 4]).timestamp;
    assert!((t_jump - 0.006).abs() < 1e-12, "a jump is one frame, not 96: {t_jump}");
    let t_back = c.step(0, &[1000; 4]).timestamp;
    assert!(
        (t_back - 0.007).abs() < 1e-12,
        "after a restart the world goes on: {t_back}"
    );
    let t_next = c.step(1, &[1000; 4]).timestamp;
    assert!((t_next - 0.008).abs() < 1e-12);
    let out = b.finish();
    assert_eq!((out.report.jumps, out.report.restarts, out.report.frames), (1, 1, 8));
    let log = out.report.messages.join("\n");
    assert!(
        log.contains("frame_count jumped from 4 to 100 (95 frames never arrived)"),
        "{log}"
    );
    assert!(
        log.contains("frame_count went back from 100 to 0: ArduPilot restarted"),
        "{log}"
    );
}

#[test]
fn garbage_short_and_wrong_magic_packets_get_no_reply_and_the_bridge_keeps_serving() {
    let b = start(on_ground(0.0));
    let c = Client::new(b.addr);
    let good = servo_packet(18458, 1000, 0, &[1000; 4], 16);
    let mut wrong_magic = good.clone();
    wrong_magic[..2].copy_from_slice(&12345u16.to_le_bytes());
    let garbage: Vec<Vec<u8>> = vec![
        vec![],
        vec![0x1a, 0x48, 0xe8],
        wrong_magic,
        good[..39].to_vec(),
        [good.clone(), vec![0; 8]].concat(),
        servo_packet(29569, 1000, 0, &[1000; 4], 16),
        servo_packet(18458, 0, 0, &[1000; 4], 16),
        (0..200u32).map(|i| (i * 37 % 251) as u8).collect(),
        b"{\"timestamp\":1}\n".to_vec(),
    ];
    for g in &garbage {
        c.send_raw(g);
    }
    // UDP over loopback keeps one sender's order: had any garbage been answered, that answer
    // would arrive before the reply to this valid frame.
    c.send_raw(&good);
    let s = ardupilot_read(&c.recv()).unwrap();
    assert!(
        (s.timestamp - 0.001).abs() < 1e-12,
        "the first reply is the valid frame's: {}",
        s.timestamp
    );
    // And the bridge still serves in lockstep after them.
    assert!((c.step(1, &[1000; 4]).timestamp - 0.002).abs() < 1e-12);
    let out = b.finish();
    assert_eq!(out.report.rejected, garbage.len() as u64);
    assert_eq!(out.report.frames, 2);
    let log = out.report.messages.join("\n");
    for needle in [
        "0-byte datagram is shorter than a servo packet",
        "magic 12345, not 18458 (16 channels) or 29569 (32 channels)",
        "39-byte datagram with magic 18458: that packet has 40 bytes",
        "48-byte datagram with magic 18458",
        "40-byte datagram with magic 29569: that packet has 72 bytes",
        "frame_rate 0 Hz",
    ] {
        assert!(log.contains(needle), "{needle:?} in {log}");
    }
}

#[test]
fn the_bridge_stops_cleanly_when_ardupilot_goes_away_and_the_logs_are_readable() {
    let dir = std::env::temp_dir().join(format!("rotorsim-ardupilot-gone-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let paths = RecordPaths {
        log: Some(dir.join("log.csv")),
        mcap: Some(dir.join("recording.mcap")),
        live: None,
        ..Default::default()
    };
    // The timeout ends this test; that much silence cannot happen between lockstep exchanges.
    let b = start_with(on_ground(0.0), GONE_TIMEOUT_S as f64, paths);
    let c = Client::new(b.addr);
    for k in 0..400 {
        c.step(k, &[1000; 4]);
    }
    drop(c);
    // No stop request: the bridge must end by itself.
    let out = b.handle.join().unwrap().unwrap();
    let gone = format!("ArduPilot went away: no servo packet for {GONE_TIMEOUT_S} s");
    assert!(out.report.stop.contains(&gone), "{}", out.report.stop);
    assert!((out.summary.sim_time_s - 0.4).abs() < 1e-12);
    assert_eq!(out.summary.mode, "ardupilot");
    let mut rdr = csv::Reader::from_path(dir.join("log.csv")).unwrap();
    let headers = rdr.headers().unwrap().clone();
    let t_col = headers.iter().position(|h| h == "t").unwrap();
    let pz_col = headers.iter().position(|h| h == "pz").unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    // Recorded at the world's control rate (250 Hz): t = 0, 0.004, …, 0.4.
    assert_eq!(rows.len(), 101);
    let t_last: f64 = rows.last().unwrap()[t_col].parse().unwrap();
    assert!((t_last - 0.4).abs() < 1e-12);
    let pz: f64 = rows.last().unwrap()[pz_col].parse().unwrap();
    assert!((pz - 0.12).abs() < 0.01, "still standing: z = {pz}");
    assert!(std::fs::metadata(dir.join("recording.mcap")).unwrap().len() > 1000);
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// Mapping, world file and parameter files.

#[test]
fn the_default_servo_mapping_follows_arducopter_quad_x_by_position_and_spin() {
    for file in ["x_quad.urdf", "x500.urdf"] {
        let mut m = model(file);
        // Shuffling the rotor table must not change which rotor a servo drives: the mapping
        // follows positions, not rotorsim's motor numbers.
        for shuffle in [false, true] {
            if shuffle {
                m.rotors.reverse();
            }
            let map = MotorMap::new(&m, &AutopilotConfig::default()).unwrap();
            for (rotor, &servo) in map.servo_of_rotor.iter().enumerate() {
                let r = &m.rotors[rotor];
                let (front, left) = (r.position_b.x > m.com_b.x, r.position_b.y > m.com_b.y);
                let expected = match (front, left, r.spin) {
                    (true, false, Spin::Ccw) => 1,
                    (false, true, Spin::Ccw) => 2,
                    (true, true, Spin::Cw) => 3,
                    (false, false, Spin::Cw) => 4,
                    other => panic!("{file}: rotor {rotor} is not a quad X rotor: {other:?}"),
                };
                assert_eq!(servo, expected, "{file} (shuffled {shuffle}): rotor {rotor}");
            }
        }
    }
    // A rotor turning the wrong way for its place is refused with a message, not guessed.
    let mut m = model("x_quad.urdf");
    m.rotors[0].spin = Spin::Cw;
    let e = MotorMap::new(&m, &AutopilotConfig::default()).unwrap_err().to_string();
    assert!(
        e.contains("turns cw") && e.contains("[vehicles.autopilot] channels"),
        "{e}"
    );
    let mut hexa = model("x_quad.urdf");
    hexa.rotors.truncate(3);
    assert!(MotorMap::new(&hexa, &AutopilotConfig::default())
        .unwrap_err()
        .to_string()
        .contains("3 rotors"));
}

#[test]
fn a_custom_channel_map_from_the_world_file_drives_the_named_servos() {
    // Rotors on servos 5..8 (rotor i on servo 5 + i) and a throttle linear in thrust.
    let extra = "hover = true\n[vehicles.autopilot]\nchannels = [5, 6, 7, 8]\ncurve = \"linear_thrust\"\n";
    let m = model("x_quad.urdf");
    let w_max = m.rotors[0].max_speed_rad_s;
    // Linear in thrust: ω = √t ω_max, so hover at t = (ω_h/ω_max)².
    let t_hover = (m.hover_speed(G) / w_max).powi(2);
    let hover = (1000.0 + 1000.0 * t_hover).round() as u16;
    let b = start(world("x_quad.urdf", [0.0, 0.0, 10.0], 0.0, extra));
    let c = Client::new(b.addr);
    let mut pwm = [1000u16; 8];
    pwm[4..].fill(hover);
    let mut s = None;
    for k in 0..500 {
        s = Some(c.step(k, &pwm));
    }
    let s = s.unwrap();
    // Hover within the PWM quantisation (1 µs ≈ 0.6 % of hover thrust): after 0.5 s the height
    // has changed by less than ½ · 0.01 g · t².
    assert!(
        s.position[2].abs() < 0.5 * 0.01 * G * 0.25,
        "hovers on servos 5–8: D = {}",
        s.position[2]
    );
    // Servos 1..4 (what ArduCopter's default outputs would drive) do nothing.
    let mut wrong = [1000u16; 8];
    wrong[..4].fill(2000);
    let mut fall = None;
    for k in 500..800 {
        fall = Some(c.step(k, &wrong));
    }
    assert!(fall.unwrap().velocity[2] > 2.0, "free fall with servos 5–8 at PWM min");
    b.finish();
}

#[test]
fn bad_autopilot_sections_name_the_line_and_field() {
    let cases: &[(&str, &[&str])] = &[
        (
            "channels = [1, 2, 3]",
            &[":9: vehicles[0].autopilot.channels", "has 3 values", "4 rotors"],
        ),
        (
            "channels = [1, 2, 3, 40]",
            &[":9: vehicles[0].autopilot.channels = 40", "1 to 32"],
        ),
        (
            "channels = [1, 2, 2, 4]",
            &[":9: vehicles[0].autopilot.channels = 2", "both rotor 1 and rotor 2"],
        ),
        (
            "pwm_min = 1500\npwm_max = 1200",
            &[":10: vehicles[0].autopilot.pwm_max = 1200", "greater than pwm_min"],
        ),
        (
            "pwm_max = 70000",
            &[":9: vehicles[0].autopilot.pwm_max = 70000", "0 to 65535"],
        ),
        ("curve = \"cubic\"", &[":9:", "unknown variant `cubic`", "linear_speed"]),
        ("bind = \"localhost\"", &[":9: vehicles[0].autopilot.bind", "ip:port"]),
        ("port = 9002", &[":9:", "unknown field `port`"]),
    ];
    for (body, needles) in cases {
        let text = format!(
            "[physics]\ndt = 0.001\n\n[[vehicles]]\nname = \"quad\"\nmodel = \"../models/x_quad.urdf\"\n\n[vehicles.autopilot]\n{body}\n"
        );
        let e = WorldModel::from_str(&text, &repo_path("tests/inline.toml"))
            .unwrap_err()
            .to_string();
        for n in *needles {
            assert!(e.contains(n), "{body}: {n:?} in {e:?}");
        }
        assert!(e.contains("tests/inline.toml"), "{e}");
    }
}

#[test]
fn the_bundled_parameter_files_are_the_estimates_for_the_bundled_models() {
    for (world_file, parm, model_file) in [
        ("worlds/default.toml", "ardupilot/x_quad.parm", "x_quad.urdf"),
        ("worlds/x500.toml", "ardupilot/x500.parm", "x500.urdf"),
    ] {
        let w = WorldModel::load(&repo_path(world_file)).unwrap();
        let text = std::fs::read_to_string(repo_path(parm)).unwrap();
        assert_eq!(
            text,
            params::parm_for_vehicle(&w, 0).unwrap(),
            "{parm} is stale: regenerate with `rotorsim ardupilot {world_file} --print-params > {parm}`"
        );
        let value = |name: &str| -> f64 {
            let line = text
                .lines()
                .find(|l| l.split_whitespace().next() == Some(name))
                .unwrap_or_else(|| panic!("{parm}: {name}"));
            line.split_whitespace().nth(1).unwrap().parse().unwrap()
        };
        assert_eq!((value("FRAME_CLASS"), value("FRAME_TYPE")), (1.0, 1.0), "quad X");
        assert_eq!((value("MOT_PWM_MIN"), value("MOT_PWM_MAX")), (1000.0, 2000.0));
        // Independent check of the hover estimate from the model's parameters: four rotors at
        // ω_h = √(m g / 4 kf), actuator a = ω_h/ω_max (linear in speed), r = (a − spin_min) /
        // (spin_max − spin_min), thrust demand (1 − e) r + e r².
        let m = model(model_file);
        let a = (m.mass_kg * G / (4.0 * m.rotors[0].motor_constant)).sqrt() / m.rotors[0].max_speed_rad_s;
        let (smin, smax, e) = (value("MOT_SPIN_MIN"), value("MOT_SPIN_MAX"), value("MOT_THST_EXPO"));
        let r = (a - smin) / (smax - smin);
        assert!(
            (value("MOT_THST_HOVER") - ((1.0 - e) * r + e * r * r)).abs() < 1e-3,
            "{parm}"
        );
        // The least-squares expo of φ(r) = (s + (1 − s) r)² is (1 − s)² − 2.5 s².
        assert!((e - ((1.0 - smin).powi(2) - 2.5 * smin * smin)).abs() < 1e-3);
        assert!(
            (0.125..0.6875).contains(&value("MOT_THST_HOVER")),
            "within ArduCopter's accepted range"
        );
        assert_eq!(value("SIM_RATE_HZ"), 1000.0, "one frame per 1 ms physics step");
    }
}

#[test]
fn the_cli_serves_arducopter_and_writes_a_run_directory_like_run() {
    let dir = std::env::temp_dir().join(format!("rotorsim-ardupilot-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let world_path = dir.join("world.toml");
    let model = repo_path("models/x500.urdf");
    std::fs::write(
        &world_path,
        format!(
            "[scenario]\nname = \"ap\"\n\n[[vehicles]]\nname = \"x500\"\nmodel = {:?}\nposition = [0.0, 0.0, 0.227]\n",
            model
        ),
    )
    .unwrap();
    let run_dir = dir.join("run");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args([
            "ardupilot",
            world_path.to_str().unwrap(),
            "--bind",
            "127.0.0.1:0",
            "--timeout",
        ])
        .arg(GONE_TIMEOUT_S.to_string())
        .arg("--run-dir")
        .arg(&run_dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::BufRead;
    let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    let addr: SocketAddr = loop {
        let mut line = String::new();
        assert!(
            stdout.read_line(&mut line).unwrap() > 0,
            "the bridge printed its address"
        );
        if let Some(rest) = line.strip_prefix("listening on ") {
            break rest.split_whitespace().next().unwrap().parse().unwrap();
        }
    };
    let c = Client::new(addr);
    for k in 0..500 {
        c.step(k, &[1000; 4]);
    }
    drop(c);
    // Read stdout to its end (the process exits) before collecting stderr.
    let mut text = String::new();
    std::io::Read::read_to_string(&mut stdout, &mut text).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("ArduPilot link: 500 frames (500 physics steps)"),
        "{text}"
    );
    for f in ["summary.json", "log.csv", "recording.mcap", "ardupilot.json", "plots"] {
        assert!(run_dir.join(f).exists(), "{f} in the run directory");
    }
    let summary: rotorsim::record::RunSummary =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary.mode, "ardupilot");
    assert!((summary.sim_time_s - 0.5).abs() < 1e-12);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("ardupilot.json")).unwrap()).unwrap();
    assert_eq!(report["frames"], 500);
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// What ArduPilot is sent: the true motion.

/// Rotates body FRD `v` into NED by ArduPilot's attitude quaternion (w x y z, body → NED).
fn frd_to_ned(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    let r = q * nalgebra::Vector3::new(v[0], v[1], v[2]);
    [r.x, r.y, r.z]
}

/// A vehicle dropped from 2 m with its rotors off lands hard (a spike far past the 16 g an IMU
/// reads): the specific force sent to ArduPilot, integrated as ArduPilot integrates it, gives
/// the velocity change of the touchdown in full (rotorsim's sensor IMU, forwarded before, clipped
/// the spike and lost ~0.33 m/s of it).
#[test]
fn a_hard_touchdowns_velocity_change_reaches_the_json_stream_in_full() {
    let b = start(world("x_quad.urdf", [0.0, 0.0, 2.0], 0.0, ""));
    let c = Client::new(b.addr);
    let states: Vec<ApState> = (0..1500).map(|i| c.step(i, &[1000; 4])).collect();
    b.finish();
    let dt = 0.001;
    // The touchdown: the frame of the largest specific force.
    let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let (peak_at, peak) = states
        .iter()
        .enumerate()
        .map(|(i, s)| (i, norm(&s.accel_body)))
        .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
    assert!(
        peak > 16.0 * G,
        "a hard touchdown: peak specific force {:.1} g",
        peak / G
    );
    let falling = states[peak_at - 20].velocity[2];
    assert!(falling > 5.0, "falls at {falling} m/s (NED down) just before");
    // From 20 frames before to 100 after: Σ (R f + g) dt against the change of the velocity.
    let (from, to) = (peak_at - 20, peak_at + 100);
    let mut integrated = [0.0; 3];
    let gravity_ned = [0.0, 0.0, G];
    for s in &states[from + 1..=to] {
        let a = frd_to_ned(s.quaternion, s.accel_body);
        for ((i, a), g) in integrated.iter_mut().zip(a).zip(gravity_ned) {
            *i += (a + g) * dt;
        }
    }
    for (k, i) in integrated.iter().enumerate() {
        let change = states[to].velocity[k] - states[from].velocity[k];
        assert!(
            (i - change).abs() < 0.02,
            "axis {k}: integrated {i:.4} m/s, the velocity changed {change:.4} m/s"
        );
    }
    eprintln!(
        "touchdown at {falling:.2} m/s, peak {:.1} g: velocity change {:.4} m/s, integrated {:.4} m/s",
        peak / G,
        states[to].velocity[2] - states[from].velocity[2],
        integrated[2]
    );
}

/// ArduPilot sends its compiled-in frame rate (1200 Hz) until it has loaded SIM_RATE_HZ: the
/// rate is reported once it has held for a second of frames, so those first packets give no
/// warning; a rate that stays is reported.
#[test]
fn the_frame_rate_is_reported_only_once_it_has_settled() {
    let session = |rates: &[(u16, u32)]| -> String {
        let b = start(in_air("x_quad.urdf"));
        let mut c = Client::new(b.addr);
        let mut count = 0;
        for &(rate, frames) in rates {
            c.rate = rate;
            for _ in 0..frames {
                c.step(count, &[1500; 4]);
                count += 1;
            }
        }
        b.finish().report.messages.join("\n")
    };
    let settling = session(&[(1200, 50), (1000, 1100)]);
    assert!(
        !settling.contains("frame rate 1200 Hz:") && !settling.contains("not a whole fraction"),
        "no word on the first packets' rate: {settling}"
    );
    assert!(
        settling.contains("frame rate 1000 Hz: 1 physics step of 1 ms per frame"),
        "{settling}"
    );
    let staying = session(&[(1200, 1300)]);
    assert!(
        staying.contains("frame rate 1200 Hz") && staying.contains("not a whole fraction of the physics rate"),
        "{staying}"
    );
}
