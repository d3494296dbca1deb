//! The PX4 SITL bridge, driven over real TCP by a stand-in for PX4 written from the MAVLink
//! message definitions (the `mavlink` crate's common dialect, generated from MAVLink's XML) and
//! from the behaviour of PX4's `simulator_mavlink`: it connects, sends a HEARTBEAT and the
//! request for HIL_STATE_QUATERNION, reads HIL_SENSOR and answers with HIL_ACTUATOR_CONTROLS
//! carrying the same `time_usec`. The physics is checked against figures computed from the
//! model's parameters, not against the simulator.
//!
//! Every bridge binds 127.0.0.1:0, so the tests run in parallel; they stop their bridge through
//! the stop flag, and only the stall / disconnect tests rely on a (short) link timeout, waited
//! for once.

mod common;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use common::repo_path;
use mavlink::dialects::common::*;
use mavlink::{MavHeader, MavlinkReader};
use rotorsim::bridge::px4::hil::{ACCEL, BARO, GYRO, MAG};
use rotorsim::bridge::px4::{params, Bridge, BridgeError, BridgeFailed, BridgeOptions, BridgeOutcome};
use rotorsim::math::STANDARD_GRAVITY;
use rotorsim::model::{load_vehicle, VehicleModel};
use rotorsim::run::RecordPaths;
use rotorsim::sensors::baro::pressure_at;
use rotorsim::world::WorldModel;

const G: f64 = STANDARD_GRAVITY;
/// Generous: a loaded CI machine must never make a test fail by waiting.
const CLIENT_TIMEOUT: Duration = Duration::from_secs(60);
/// The bridge's link timeout in the tests that do not end by it.
const LONG_TIMEOUT_S: f64 = 120.0;
/// One world tick: the IMU period of 250 Hz, µs.
const TICK_US: u64 = 4000;

// ---------------------------------------------------------------------------------------------
// The stand-in: PX4's side of simulator_mavlink.

/// The bytes a connection received, for checking the framing itself.
struct Tap {
    stream: TcpStream,
    raw: Arc<Mutex<Vec<u8>>>,
}

impl Read for Tap {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.stream.read(buf)?;
        let mut raw = self.raw.lock().unwrap();
        if raw.len() < 8192 {
            raw.extend_from_slice(&buf[..n]);
        }
        Ok(n)
    }
}

struct Px4 {
    out: TcpStream,
    reader: MavlinkReader<Tap>,
    raw: Arc<Mutex<Vec<u8>>>,
    header: MavHeader,
    gps: Vec<HIL_GPS_DATA>,
    states: Vec<HIL_STATE_QUATERNION_DATA>,
    senders: Vec<(u32, u8)>,
}

impl Px4 {
    /// Connects as system `sysid` without saying anything.
    fn connect_silent(addr: SocketAddr, sysid: u8) -> Px4 {
        let stream = TcpStream::connect(addr).expect("the bridge accepts");
        stream.set_nodelay(true).unwrap();
        stream.set_read_timeout(Some(CLIENT_TIMEOUT)).unwrap();
        let raw = Arc::new(Mutex::new(Vec::new()));
        Px4 {
            out: stream.try_clone().unwrap(),
            reader: MavlinkReader::new(Tap {
                stream,
                raw: raw.clone(),
            }),
            raw,
            header: MavHeader {
                system_id: sysid as u32,
                component_id: 1,
                sequence: 0,
            },
            gps: Vec::new(),
            states: Vec::new(),
            senders: Vec::new(),
        }
    }

    /// Connects and greets like PX4: HEARTBEAT, then SET_MESSAGE_INTERVAL(HIL_STATE_QUATERNION,
    /// 5000 µs).
    fn connect(addr: SocketAddr, sysid: u8) -> Px4 {
        let mut p = Px4::connect_silent(addr, sysid);
        p.send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            ..HEARTBEAT_DATA::DEFAULT
        }));
        p.send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            param1: 115.0,
            param2: 5000.0,
            ..COMMAND_LONG_DATA::DEFAULT
        }));
        p
    }

    fn send(&mut self, m: &MavMessage) {
        mavlink::write_v2_msg(&mut self.out, self.header, m).expect("send to the bridge");
        self.header.sequence = self.header.sequence.wrapping_add(1);
    }

    /// The next message; None when the bridge closed the connection.
    fn recv(&mut self) -> Option<MavMessage> {
        match self.reader.read_any_message::<MavMessage>() {
            Ok((h, m)) => {
                self.senders.push((h.system_id, h.component_id));
                Some(m)
            }
            Err(mavlink::error::MessageReadError::Io(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => None,
            Err(mavlink::error::MessageReadError::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::ConnectionReset | std::io::ErrorKind::ConnectionAborted
                ) =>
            {
                None
            }
            Err(e) => panic!("reading from the bridge: {e:?}"),
        }
    }

    /// The next HIL_SENSOR (HIL_GPS and HIL_STATE_QUATERNION before it are kept).
    fn sensor(&mut self) -> HIL_SENSOR_DATA {
        loop {
            match self.recv().expect("the bridge keeps the connection") {
                MavMessage::HIL_SENSOR(s) => return s,
                MavMessage::HIL_GPS(g) => self.gps.push(g),
                MavMessage::HIL_STATE_QUATERNION(s) => self.states.push(s),
                other => panic!("unexpected message from the bridge: {other:?}"),
            }
        }
    }

    /// PX4's answer: HIL_ACTUATOR_CONTROLS for `time_usec`, lockstep flag, armed bit.
    fn answer(&mut self, time_usec: u64, controls: &[f32], armed: bool) {
        let mut c = [0f32; 16];
        c[..controls.len()].copy_from_slice(controls);
        let mut mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if armed {
            mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        self.send(&MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
            time_usec,
            flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
            controls: c,
            mode,
        }));
    }

    /// One lockstep exchange: the next HIL_SENSOR, answered with `controls`.
    fn step(&mut self, controls: &[f32]) -> HIL_SENSOR_DATA {
        let s = self.sensor();
        self.answer(s.time_usec, controls, true);
        s
    }

    /// The next message if one arrives within `wait` (None: the bridge is quiet, waiting).
    fn poll(&mut self, wait: Duration) -> Option<MavMessage> {
        self.reader.get_ref().stream.set_read_timeout(Some(wait)).unwrap();
        let r = match self.reader.read_any_message::<MavMessage>() {
            Ok((_, m)) => Some(m),
            Err(mavlink::error::MessageReadError::Io(e))
                if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) =>
            {
                None
            }
            Err(e) => panic!("reading from the bridge: {e:?}"),
        };
        self.reader
            .get_ref()
            .stream
            .set_read_timeout(Some(CLIENT_TIMEOUT))
            .unwrap();
        r
    }

    /// True when no HIL_SENSOR arrives within `wait` (the rest of a step's messages — its
    /// HIL_GPS and HIL_STATE_QUATERNION follow its HIL_SENSOR — may).
    fn quiet_for(&mut self, wait: Duration) -> bool {
        loop {
            match self.poll(wait) {
                None => return true,
                Some(MavMessage::HIL_SENSOR(_)) => return false,
                Some(_) => {}
            }
        }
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
    WorldModel::from_str(&text, &repo_path("tests/px4_inline.toml")).unwrap()
}

/// x_quad standing on its legs (their bottoms are 0.12 m below the base link).
fn on_ground(yaw_deg: f64) -> WorldModel {
    world("x_quad.urdf", [0.0, 0.0, 0.12], yaw_deg, "")
}

/// x_quad hovering at 10 m (rotors at the hover speed).
fn in_air() -> WorldModel {
    world("x_quad.urdf", [0.0, 0.0, 10.0], 0.0, "hover = true")
}

type Outcome = Result<BridgeOutcome, Box<BridgeFailed>>;

struct Running {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    handle: JoinHandle<Outcome>,
}

fn start_with(w: WorldModel, opts: BridgeOptions, paths: RecordPaths) -> Running {
    let stop = Arc::new(AtomicBool::new(false));
    let opts = BridgeOptions {
        bind: Some("127.0.0.1:0".parse().unwrap()),
        stop: Some(stop.clone()),
        ..opts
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

/// A bridge whose free-running start is slow (0.2 s a step): the stand-in's first answer
/// always arrives within the first step, so lockstep begins at the same step in every run.
fn start(w: WorldModel) -> Running {
    start_with(w, slow_start(LONG_TIMEOUT_S), RecordPaths::default())
}

fn slow_start(timeout_s: f64) -> BridgeOptions {
    BridgeOptions {
        timeout_s,
        free_run_speed: 0.02,
        ..Default::default()
    }
}

impl Running {
    fn finish(self) -> BridgeOutcome {
        self.stop.store(true, Ordering::SeqCst);
        self.join().unwrap_or_else(|e| panic!("the bridge ends cleanly: {e}"))
    }

    fn join(self) -> Outcome {
        self.handle.join().expect("the bridge thread does not panic")
    }
}

/// Reads HIL_SENSOR without answering until the bridge has free-run `n` steps, then answers
/// the last one: lockstep from there. Returns that HIL_SENSOR.
fn enter_lockstep(p: &mut Px4, n: usize, controls: &[f32]) -> HIL_SENSOR_DATA {
    let mut last = p.sensor();
    for _ in 1..n {
        last = p.sensor();
    }
    p.answer(last.time_usec, controls, false);
    last
}

fn euler(q: [f32; 4]) -> [f64; 3] {
    let [w, x, y, z] = q.map(|c| c as f64);
    [
        (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y)),
        (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin(),
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)),
    ]
}

// ---------------------------------------------------------------------------------------------
// Framing.

#[test]
fn the_bridge_speaks_mavlink_2_with_every_sensor_bit_px4_needs() {
    let b = start(on_ground(0.0));
    let mut p = Px4::connect(b.addr, 1);
    let first = p.sensor();
    // The first message is the first step's HIL_SENSOR: PX4's clock starts above 0.
    assert_eq!(first.time_usec, TICK_US);
    assert_eq!(first.id, 0, "IMU instance 0 drives PX4's clock");
    let bits = first.fields_updated.bits();
    assert_eq!(bits & ACCEL, ACCEL);
    assert_eq!(bits & GYRO, GYRO);
    // Over 0.2 s every sensor of the vehicle comes with all its bits (a partial set counts
    // for nothing in PX4), and the GPS with a 3-D fix.
    let mut seen = 0;
    for _ in 0..50 {
        let s = p.sensor();
        let b = s.fields_updated.bits();
        for group in [ACCEL, GYRO, MAG, BARO] {
            assert!(b & group == 0 || b & group == group, "partial bits {b:#x}");
        }
        assert_eq!(b & 0x400, 0, "no differential pressure on a multirotor");
        seen |= b;
    }
    assert_eq!(seen & (ACCEL | GYRO | MAG | BARO), ACCEL | GYRO | MAG | BARO);
    assert!(!p.states.is_empty(), "HIL_STATE_QUATERNION as PX4 asked");
    assert!(!p.gps.is_empty(), "HIL_GPS at the GPS rate");
    assert!(p.gps.iter().all(|g| g.fix_type == 3 && g.satellites_visible > 0));
    // The raw stream: MAVLink 2 frames back to back (STX 0xFD, no incompatibility flags,
    // sequence counting up), from system 1 (PX4's) and one component.
    let raw = p.raw.lock().unwrap().clone();
    let mut at = 0;
    let mut seq = None;
    let mut frames = 0;
    while at + 12 <= raw.len() {
        assert_eq!(raw[at], 0xFD, "frame {frames} starts with MAVLink 2's STX");
        assert_eq!(raw[at + 2], 0, "no incompatibility flags (unsigned)");
        let s = raw[at + 4];
        if let Some(prev) = seq {
            assert_eq!(s, u8::wrapping_add(prev, 1), "sequence numbers count up");
        }
        seq = Some(s);
        let len = raw[at + 1] as usize;
        at += 10 + len + 2;
        frames += 1;
    }
    assert!(frames > 50);
    assert!(p.senders.iter().all(|&(s, c)| s == 1 && c == p.senders[0].1));
    let out = b.finish();
    assert_eq!(out.report.connections, 1);
    assert!(
        out.report.messages.iter().any(|m| m.contains("every 5000 us")),
        "{:?}",
        out.report.messages
    );
}

// ---------------------------------------------------------------------------------------------
// Units and frames.

#[test]
fn at_rest_the_imu_reads_minus_g_north_is_north_and_yaw_is_clockwise() {
    // ENU yaw is counter-clockwise from east, NED yaw clockwise from north: ψ = 90° − ψ_enu.
    let field_enu = [0.0075, 0.2152, -0.4253];
    let field_ned = [field_enu[1], field_enu[0], -field_enu[2]];
    for yaw_enu in [0.0, 90.0, -120.0] {
        let w = on_ground(yaw_enu);
        let home = w.vehicles()[0].sensors.home;
        let b = start(w);
        let mut p = Px4::connect(b.addr, 1);
        let mut last = enter_lockstep(&mut p, 1, &[0.0; 4]);
        let mut sensors = Vec::new();
        for _ in 0..250 {
            last = p.step(&[0.0; 4]);
            sensors.push(last.clone());
        }
        let n = sensors.len() as f64;
        let mean = |f: &dyn Fn(&HIL_SENSOR_DATA) -> f32| sensors.iter().map(|s| f(s) as f64).sum::<f64>() / n;
        let accel = [mean(&|s| s.xacc), mean(&|s| s.yacc), mean(&|s| s.zacc)];
        assert!(
            accel[0].abs() < 0.05 && accel[1].abs() < 0.05,
            "yaw {yaw_enu}: {accel:?}"
        );
        assert!(
            (accel[2] + G).abs() < 0.05,
            "specific force up = −g on FRD z: {accel:?}"
        );
        assert!(sensors
            .iter()
            .all(|s| s.xgyro.abs() < 0.02 && s.ygyro.abs() < 0.02 && s.zgyro.abs() < 0.02));
        // The magnetometer sees the world field in the body: north along the nose when the
        // vehicle faces north.
        let psi = (90.0 - yaw_enu).to_radians();
        let expect = [
            field_ned[0] * psi.cos() + field_ned[1] * psi.sin(),
            -field_ned[0] * psi.sin() + field_ned[1] * psi.cos(),
            field_ned[2],
        ];
        let mags: Vec<&HIL_SENSOR_DATA> = sensors
            .iter()
            .filter(|s| s.fields_updated.bits() & MAG == MAG)
            .collect();
        assert!(mags.len() > 20);
        let m =
            [0, 1, 2].map(|k| mags.iter().map(|s| [s.xmag, s.ymag, s.zmag][k] as f64).sum::<f64>() / mags.len() as f64);
        for k in 0..3 {
            assert!(
                (m[k] - expect[k]).abs() < 0.01,
                "yaw {yaw_enu}: mag {m:?}, expected {expect:?}"
            );
        }
        // Barometer: ISA pressure at home altitude + the base link's height, in hPa.
        let baro = sensors.iter().find(|s| s.fields_updated.bits() & BARO == BARO).unwrap();
        let h = home.altitude_m + 0.12;
        assert!(
            (baro.abs_pressure as f64 - pressure_at(h) / 100.0).abs() < 0.01,
            "{}",
            baro.abs_pressure
        );
        assert!((baro.pressure_alt as f64 - h).abs() < 1.0);
        assert!((baro.temperature as f64 - (15.0 - 0.0065 * h)).abs() < 0.01);
        // Ground truth: level, heading ψ, at home.
        let s = p.states.last().unwrap();
        let [roll, pitch, yaw] = euler(s.attitude_quaternion);
        assert!(roll.abs() < 0.01 && pitch.abs() < 0.01);
        let diff = (yaw.to_degrees() - (90.0 - yaw_enu) + 180.0).rem_euclid(360.0) - 180.0;
        assert!(diff.abs() < 0.05, "ENU yaw {yaw_enu}: NED yaw {}", yaw.to_degrees());
        assert!((s.lat as f64 * 1e-7 - home.latitude_deg).abs() < 2e-7);
        assert!((s.lon as f64 * 1e-7 - home.longitude_deg).abs() < 2e-7);
        assert!(((s.alt as f64) * 1e-3 - h).abs() < 0.002);
        let g = p.gps.last().unwrap();
        assert!((g.lat as f64 * 1e-7 - home.latitude_deg).abs() < 1e-5);
        assert!(g.eph > 0 && g.epv > 0);
        assert!(
            g.time_usec > 1_700_000_000_000_000,
            "HIL_GPS time is UTC (µs since 1970)"
        );
        assert!(last.time_usec > 0);
        b.finish();
    }
}

/// Vertical flight of a level quad with every rotor commanded `wc` from t = `t_on` (0 before):
/// m dv/dt = Σ kf ω² − m g − c v, dω/dt = (ω_cmd − ω)/τ (τ up or down), RK4 at 10 µs from
/// ω(0) = ω_0. Returns (height gained, climb rate) at `t_end`.
fn vertical_prediction(m: &VehicleModel, w0: f64, wc: f64, t_on: f64, t_end: f64) -> (f64, f64) {
    let kf: f64 = m.rotors.iter().map(|r| r.motor_constant).sum();
    let (up, down) = (m.rotors[0].time_constant_up_s, m.rotors[0].time_constant_down_s);
    let c = m.aero.linear_drag_b.z;
    let f = |t: f64, s: [f64; 3]| {
        let [_, v, w] = s;
        let cmd = if t < t_on { 0.0 } else { wc };
        let tau = if cmd >= w { up } else { down };
        [v, (kf * w * w - c * v) / m.mass_kg - G, (cmd - w) / tau]
    };
    let h = 1e-5;
    let mut s = [0.0, 0.0, w0];
    let mut t = 0.0;
    for _ in 0..(t_end / h).round() as u64 {
        // The command switches on a step boundary: never straddle it within one RK4 step.
        let add = |a: [f64; 3], b: [f64; 3], k: f64| [a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]];
        let k1 = f(t, s);
        let k2 = f(t + h / 2.0 - 1e-12, add(s, k1, h / 2.0));
        let k3 = f(t + h / 2.0 - 1e-12, add(s, k2, h / 2.0));
        let k4 = f(t + h - 1e-12, add(s, k3, h));
        for i in 0..3 {
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h;
    }
    (s[0], s[1])
}

#[test]
fn equal_controls_above_hover_climb_at_the_rate_the_thrust_curve_predicts() {
    let m = model("x_quad.urdf");
    let w_max = m.rotors[0].max_speed_rad_s;
    let w_hover = m.hover_speed(G);
    // The default curve: ω = u ω_max (thrust ∝ u², PX4's THR_MDL_FAC = 1).
    let u = (1.15 * w_hover / w_max) as f32;
    let wc = u as f64 * w_max;
    let w = in_air();
    let z0 = w.vehicles()[0].sensors.home.altitude_m + 10.0;
    let b = start(w);
    let mut p = Px4::connect(b.addr, 1);
    // Answer the very first HIL_SENSOR: its step (0..4 ms) ran with the rotors commanded to
    // stop (PX4 has commanded nothing yet), every later one with u.
    let first = enter_lockstep(&mut p, 1, &[u; 4]);
    assert_eq!(first.time_usec, TICK_US);
    let mut times = Vec::new();
    for _ in 0..250 {
        times.push(p.step(&[u; 4]).time_usec);
    }
    let out = b.finish();
    assert!(
        times.windows(2).all(|w| w[1] == w[0] + TICK_US),
        "one tick per exchange"
    );
    assert_eq!(out.report.free_run_steps, 1);
    assert_eq!(out.report.missed_steps, 0);
    assert_eq!(out.report.duplicate_replies, 0);
    let t_on = TICK_US as f64 * 1e-6;
    let mut checked = 0;
    for s in p
        .states
        .iter()
        .filter(|s| s.time_usec % 100_000 == 0 && s.time_usec > 0)
    {
        let t = s.time_usec as f64 * 1e-6;
        let (dz, vz) = vertical_prediction(&m, w_hover, wc, t_on, t);
        let climbed = s.alt as f64 * 1e-3 - z0;
        assert!(
            (climbed - dz).abs() < 2e-3,
            "t {t}: climbed {climbed} m, predicted {dz}"
        );
        assert!(
            (-(s.vz as f64) * 0.01 - vz).abs() < 0.006,
            "t {t}: vz {} cm/s, predicted {vz}",
            s.vz
        );
        checked += 1;
    }
    assert!(checked >= 9, "{checked} checks");
    // The rise is real: about ½ (0.32 g) t² over the last second.
    let (dz, _) = vertical_prediction(&m, w_hover, wc, t_on, 1.0);
    assert!(dz > 0.5, "{dz}");
}

#[test]
fn output_1_is_front_right_ccw_px4s_quad_x_order() {
    // Output 1 faster than the rest: the front-right rotor lifts its corner (roll left, FRD
    // roll rate < 0; nose up, pitch rate > 0) and, turning counter-clockwise, its larger drag
    // torque turns the body clockwise seen from above (FRD yaw rate > 0).
    let m = model("x_quad.urdf");
    let uh = (m.hover_speed(G) / m.rotors[0].max_speed_rad_s) as f32;
    let b = start(in_air());
    let mut p = Px4::connect(b.addr, 1);
    let c = [uh * 1.1, uh, uh, uh];
    enter_lockstep(&mut p, 1, &c);
    let mut s = p.step(&c);
    for _ in 0..50 {
        s = p.step(&c);
    }
    b.finish();
    assert!(s.xgyro < -0.01, "roll rate {}", s.xgyro);
    assert!(s.ygyro > 0.01, "pitch rate {}", s.ygyro);
    assert!(s.zgyro > 0.001, "yaw rate {}", s.zgyro);
}

// ---------------------------------------------------------------------------------------------
// The start: free-running, then lockstep.

#[test]
fn the_world_free_runs_until_the_first_answer_then_waits_for_every_answer() {
    // Free-running at real time, PX4's default pace.
    let opts = BridgeOptions {
        timeout_s: LONG_TIMEOUT_S,
        ..Default::default()
    };
    let b = start_with(on_ground(0.0), opts, RecordPaths::default());
    let mut p = Px4::connect(b.addr, 1);
    // PX4 answers nothing for its first 60-80 ms: the bridge keeps sending.
    let mut times = Vec::new();
    for _ in 0..20 {
        times.push(p.sensor().time_usec);
    }
    assert!(times.windows(2).all(|w| w[1] == w[0] + TICK_US), "{times:?}");
    let switch = *times.last().unwrap();
    p.answer(switch, &[0.0; 4], false);
    // Free-running steps sent before the answer arrived may still be in flight, and the step
    // after the answer is sent at once; then the bridge waits. From there: one HIL_SENSOR per
    // answer and none without.
    let mut t = switch;
    while let Some(m) = p.poll(Duration::from_millis(300)) {
        if let MavMessage::HIL_SENSOR(s) = m {
            assert_eq!(s.time_usec, t + TICK_US);
            t = s.time_usec;
        }
    }
    assert!(t > switch);
    for _ in 0..30 {
        p.answer(t, &[0.0; 4], false);
        let next = p.sensor().time_usec;
        assert_eq!(next, t + TICK_US, "exactly the next step");
        t = next;
    }
    assert!(p.quiet_for(Duration::from_millis(300)), "no step without an answer");
    let out = b.finish();
    let r = &out.report;
    assert!(r.free_run_steps >= 20, "{}", r.free_run_steps);
    assert_eq!(r.steps, r.free_run_steps + r.lockstep_steps);
    assert_eq!(r.missed_steps, 0);
    assert_eq!(r.duplicate_replies, 0);
    assert_eq!(r.replies, 31);
    assert!(
        r.messages
            .iter()
            .any(|m| m.contains("first HIL_ACTUATOR_CONTROLS after")),
        "{:?}",
        r.messages
    );
}

// ---------------------------------------------------------------------------------------------
// Faults: each gives one clear line; the run and its records survive.

#[test]
fn a_peer_that_is_not_mavlink_is_refused_and_px4_is_served_after_it() {
    let b = start(on_ground(0.0));
    let mut junk = TcpStream::connect(b.addr).unwrap();
    junk.set_read_timeout(Some(CLIENT_TIMEOUT)).unwrap();
    let text = "GET / HTTP/1.1\r\nHost: localhost\r\n\r\n".repeat(20);
    junk.write_all(text.as_bytes()).unwrap();
    let mut buf = [0u8; 64];
    // The bridge closes it (end of stream) without sending a byte.
    let n = junk.read(&mut buf).unwrap_or(0);
    assert_eq!(n, 0, "nothing sent to a peer that is not MAVLink");
    let mut p = Px4::connect(b.addr, 1);
    enter_lockstep(&mut p, 1, &[0.0; 4]);
    for _ in 0..10 {
        p.step(&[0.0; 4]);
    }
    let out = b.finish();
    assert_eq!(out.report.refused, 1);
    assert_eq!(out.report.connections, 1);
    let line = out.report.messages.iter().find(|m| m.contains("refused")).unwrap();
    assert!(
        line.contains("no MAVLink message") && line.contains("47 45 54 20"),
        "{line}"
    );
}

#[test]
fn a_wrong_system_id_is_refused_with_the_instance_rule() {
    let b = start(on_ground(0.0));
    let mut p = Px4::connect(b.addr, 7);
    assert!(p.recv().is_none(), "the bridge closes the connection");
    let out = b.finish();
    assert_eq!(out.report.refused, 1);
    assert_eq!(out.report.steps, 0, "the world did not step for a stranger");
    let line = out.report.messages.iter().find(|m| m.contains("refused")).unwrap();
    assert!(
        line.contains("system 7") && line.contains("system 1") && line.contains("instance"),
        "{line}"
    );
}

#[test]
fn a_stalled_px4_fails_the_run_with_its_log_intact() {
    let dir = std::env::temp_dir().join(format!("rotorsim-px4-stall-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let paths = RecordPaths {
        log: Some(dir.join("log.csv")),
        mcap: Some(dir.join("recording.mcap")),
        live: None,
        ..Default::default()
    };
    let b = start_with(on_ground(0.0), slow_start(1.0), paths);
    let mut p = Px4::connect(b.addr, 1);
    enter_lockstep(&mut p, 1, &[0.0; 4]);
    let mut last = 0;
    for _ in 0..100 {
        last = p.step(&[0.0; 4]).time_usec;
    }
    // Stop answering; keep the connection open.
    let failed = b.join().err().expect("a stall fails the run");
    assert!(matches!(failed.error, BridgeError::Stalled { .. }), "{}", failed.error);
    let text = failed.error.to_string();
    assert!(text.starts_with("PX4 stalled") && !text.contains('\n'), "{text}");
    assert!(failed.report.lockstep_steps >= 100);
    // Every step up to the stall is in the log.
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let last_t: f64 = log.lines().last().unwrap().split(',').nth(1).unwrap().parse().unwrap();
    assert!(
        last_t * 1e6 >= last as f64 - 1.0,
        "log ends at {last_t} s, last answered step {last} us"
    );
    assert!(failed.summary.is_some());
    drop(p);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_dropped_connection_ends_the_run_cleanly_when_px4_does_not_come_back() {
    let b = start_with(on_ground(0.0), slow_start(1.0), RecordPaths::default());
    let mut p = Px4::connect(b.addr, 1);
    enter_lockstep(&mut p, 1, &[0.0; 4]);
    for _ in 0..20 {
        p.step(&[0.0; 4]);
    }
    drop(p);
    let out = b.join().unwrap_or_else(|e| panic!("a disconnect is a clean end: {e}"));
    assert!(out.report.stop.contains("did not reconnect"), "{}", out.report.stop);
    assert!(
        out.report.messages.iter().any(|m| m.contains("closed the connection")),
        "{:?}",
        out.report.messages
    );
    assert_eq!(out.report.connections, 1);
}

#[test]
fn nan_and_out_of_range_controls_are_reported_and_made_safe() {
    let b = start(in_air());
    let mut p = Px4::connect(b.addr, 1);
    enter_lockstep(&mut p, 1, &[0.5; 4]);
    let nan = [f32::NAN, 1.5, -0.2, 0.5];
    for _ in 0..3 {
        p.step(&nan);
    }
    for _ in 0..5 {
        p.step(&[0.5; 4]);
    }
    let out = b.finish();
    assert_eq!(out.report.control_faults, 9, "three bad outputs in three answers");
    let m = &out.report.messages;
    assert!(
        m.iter().any(|l| l.contains("output 1 = NaN") && l.contains("stop")),
        "{m:?}"
    );
    assert!(
        m.iter()
            .any(|l| l.contains("output 2 = 1.5") && l.contains("clamped to 1")),
        "{m:?}"
    );
    assert!(
        m.iter()
            .any(|l| l.contains("output 3 = -0.2") && l.contains("clamped to 0")),
        "{m:?}"
    );
}

#[test]
fn a_restarted_px4_is_served_again_and_the_world_goes_on() {
    let b = start(on_ground(0.0));
    let mut p = Px4::connect(b.addr, 1);
    enter_lockstep(&mut p, 1, &[0.0; 4]);
    let mut last = 0;
    for _ in 0..20 {
        last = p.step(&[0.0; 4]).time_usec;
    }
    drop(p);
    // A new PX4: its clock starts over at whatever the first HIL_SENSOR says — the world's time,
    // which did not go back.
    let mut q = Px4::connect(b.addr, 1);
    let first = q.sensor();
    assert!(first.time_usec > last, "{} after {last}", first.time_usec);
    q.answer(first.time_usec, &[0.0; 4], false);
    for _ in 0..10 {
        q.step(&[0.0; 4]);
    }
    let out = b.finish();
    assert_eq!(out.report.connections, 2);
    assert_eq!(out.report.restarts, 1);
    assert!(
        out.report.messages.iter().any(|m| m.contains("restarted PX4")),
        "{:?}",
        out.report.messages
    );
}

#[test]
fn a_bad_option_or_world_is_one_line() {
    let e = Bridge::new(
        on_ground(0.0),
        BridgeOptions {
            instance: 3,
            bind: Some("127.0.0.1:0".parse().unwrap()),
            ..Default::default()
        },
        &RecordPaths::default(),
    )
    .err()
    .unwrap();
    assert!(matches!(e, BridgeError::Config(_)));
    let text = e.to_string();
    assert!(
        text.contains("instance 3") && text.contains("--vehicle") && !text.contains('\n'),
        "{text}"
    );
    let mut fast = world("x_quad.urdf", [0.0, 0.0, 0.12], 0.0, "").to_builder();
    fast.vehicles_mut()[0].sensors.imu.rate_hz = 1000.0;
    let e = Bridge::new(fast.build().unwrap(), BridgeOptions::default(), &RecordPaths::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("IMU_GYRO_RATEMAX"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Parameter files.

#[test]
fn bundled_parameter_files_are_what_the_bridge_estimates() {
    for (world_file, dir) in [("worlds/x500_px4.toml", "x500"), ("worlds/x_quad_px4.toml", "x_quad")] {
        let w = WorldModel::load(&repo_path(world_file)).unwrap();
        let text = params::rc_params_for_vehicle(&w, 0).unwrap();
        let bundled = std::fs::read_to_string(repo_path(&format!("px4/{dir}/px4-rc.params"))).unwrap();
        assert_eq!(
            text, bundled,
            "px4/{dir}/px4-rc.params is stale: rotorsim px4 {world_file} --print-params > px4/{dir}/px4-rc.params"
        );
        // Every line is a comment, blank, or a `param set-default NAME value` PX4's shell runs.
        for line in text.lines() {
            let ok = line.is_empty()
                || line.starts_with('#')
                || (line.starts_with("param set-default ") && line.split_whitespace().count() == 4);
            assert!(ok, "{line}");
        }
        let value = |name: &str| -> f64 {
            let l = text
                .lines()
                .find(|l| l.starts_with(&format!("param set-default {name} ")))
                .unwrap_or_else(|| panic!("{name} in {dir}"));
            l.split_whitespace().nth(3).unwrap().parse().unwrap()
        };
        let m = &w.vehicles()[0].nominal;
        let full: f64 = m
            .rotors
            .iter()
            .map(|r| r.motor_constant * r.max_speed_rad_s.powi(2))
            .sum();
        assert!((value("MPC_THR_HOVER") - m.mass_kg * G / full).abs() < 1e-3);
        assert_eq!(value("THR_MDL_FAC"), 1.0, "thrust ∝ u² under the default curve");
        assert_eq!(value("CA_ROTOR_COUNT"), 4.0);
        for k in 1..=4 {
            assert_eq!(value(&format!("PWM_MAIN_FUNC{k}")), 100.0 + k as f64);
        }
        // Motor 1 front right (FRD: x > 0, y > 0), counter-clockwise (KM > 0).
        assert!(value("CA_ROTOR0_PX") > 0.0 && value("CA_ROTOR0_PY") > 0.0 && value("CA_ROTOR0_KM") > 0.0);
        assert!(value("CA_ROTOR1_PX") < 0.0 && value("CA_ROTOR1_PY") < 0.0 && value("CA_ROTOR1_KM") > 0.0);
        assert!(value("CA_ROTOR2_PX") > 0.0 && value("CA_ROTOR2_PY") < 0.0 && value("CA_ROTOR2_KM") < 0.0);
        assert!(
            (value("CA_ROTOR0_CT") - m.rotors[0].motor_constant * m.rotors[0].max_speed_rad_s.powi(2)).abs() < 1e-2
        );
    }
}
