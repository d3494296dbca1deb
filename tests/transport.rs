//! The typed iceoryx2 layer, each test on its own instance (prefix and root): messages arrive
//! in order and intact, waits time out or wake, instances are isolated, dead nodes are
//! detected, and removing an instance leaves nothing in /dev/shm.

mod common;
#[path = "common/procs.rs"]
mod procs;

use std::time::Duration;

use procs::TestInstance;
use rotorsim::messages::{ActuatorMotors, Clock, Stamp};
use rotorsim::transport::{Bus, Topic, Wake, Woke};

#[test]
fn messages_arrive_in_order_and_intact() {
    let inst = TestInstance::new("tpo");
    let a = Bus::open(&inst.0, "a", false).unwrap();
    let b = Bus::open(&inst.0, "b", false).unwrap();
    let sub = b.subscriber::<ActuatorMotors>("quad", Topic::Motors).unwrap();
    let publisher = a.publisher::<ActuatorMotors>("quad", Topic::Motors).unwrap();
    assert_eq!(publisher.subscribers(), 1);
    for k in 0..10u64 {
        let m = ActuatorMotors::new(
            Stamp {
                tick: k,
                time_ns: k * 4_000_000,
            },
            &[k as f64, 2.0, 3.0, 4.0],
            true,
        );
        publisher.send(&m).unwrap();
    }
    for k in 0..10u64 {
        let m = sub.receive().unwrap().expect("queued");
        assert_eq!(m.stamp.tick, k);
        assert_eq!(m.commands(), &[k as f64, 2.0, 3.0, 4.0]);
    }
    assert!(sub.receive().unwrap().is_none());
}

#[test]
fn a_wait_times_out_without_a_notification_and_wakes_with_one() {
    let inst = TestInstance::new("tpw");
    let bus = Bus::open(&inst.0, "w", false).unwrap();
    let waiter = bus.waiter("quad", Wake::World).unwrap();
    assert_eq!(waiter.wait(Duration::from_millis(20)).unwrap(), Woke::TimedOut);
    let other = Bus::open(&inst.0, "n", false).unwrap();
    let n = other.notifier("quad", Wake::World).unwrap();
    n.notify().unwrap();
    assert_eq!(waiter.wait(Duration::from_secs(5)).unwrap(), Woke::Notified);
    // Drained: the next wait times out again.
    assert_eq!(waiter.wait(Duration::from_millis(10)).unwrap(), Woke::TimedOut);
}

#[test]
fn instances_do_not_see_each_other() {
    let one = TestInstance::new("tpi1");
    let two = TestInstance::new("tpi2");
    let a = Bus::open(&one.0, "a", false).unwrap();
    let b = Bus::open(&two.0, "b", false).unwrap();
    let sub = b.subscriber::<Clock>("quad", Topic::Clock).unwrap();
    let publisher = a.publisher::<Clock>("quad", Topic::Clock).unwrap();
    assert_eq!(publisher.subscribers(), 0);
    publisher.send(&Clock::default()).unwrap();
    assert!(sub.receive().unwrap().is_none());
}

/// A world process of `inst` waiting for peers that never come.
fn world_waiting_for_peers(inst: &TestInstance) -> std::process::Child {
    std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args([
            "world",
            common::repo_path("worlds/hover.toml").to_str().unwrap(),
            "--instance",
            inst.id(),
            "--quiet",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn a_killed_node_is_reported_dead_and_removing_the_instance_leaves_nothing() {
    let inst = TestInstance::new("tpd");
    let mut child = world_waiting_for_peers(&inst);
    let bus = Bus::open(&inst.0, "observer", false).unwrap();
    let start = std::time::Instant::now();
    while !bus.alive_nodes().iter().any(|n| n == "world") {
        assert!(start.elapsed() < Duration::from_secs(30), "the world node appears");
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let dead = bus.dead_nodes();
    assert!(
        dead.iter().any(|d| d.name == "world" && d.pid == child.id()),
        "{dead:?}"
    );
    // The world may have been killed while making a segment: then the cleanup declines (it
    // would wait for good on it) and removing the instance still leaves nothing.
    if bus.cleanup_dead_nodes() {
        assert!(bus.dead_nodes().is_empty());
    }
    drop(bus);
    rotorsim::transport::ipc::remove_instance(&inst.0);
    assert!(inst.shm_files().is_empty(), "{:?}", inst.shm_files());
    assert!(!inst.0.root().exists());
}

/// A process killed while it made a segment leaves it empty: iceoryx2's cleanup of dead nodes
/// would wait for it for good. Joining the instance, cleaning up and leaving must not hang.
#[test]
fn a_segment_left_half_made_by_a_killed_process_hangs_nobody() {
    let inst = TestInstance::new("tph");
    let mut child = world_waiting_for_peers(&inst);
    let start = std::time::Instant::now();
    // The world waits for its peers once every segment of its services is made.
    while inst.shm_files().len() < 10 {
        assert!(start.elapsed() < Duration::from_secs(30), "the world sets up");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(500));
    child.kill().unwrap();
    child.wait().unwrap();
    // Its services' dynamic configurations (what the cleanup opens) as a kill between creating
    // and sizing a segment leaves it.
    for f in inst.shm_files().iter().filter(|f| f.ends_with(".dynamic")) {
        let path = std::path::Path::new("/dev/shm").join(f);
        std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .unwrap()
            .set_len(0)
            .unwrap();
    }
    let id = inst.0.clone();
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let bus = Bus::open(&id, "observer", false).unwrap();
        let cleaned = bus.cleanup_dead_nodes();
        let dead = bus.dead_nodes().len();
        drop(bus);
        let _ = done.send((cleaned, dead));
    });
    let (cleaned, dead) = finished
        .recv_timeout(Duration::from_secs(30))
        .expect("joining, cleaning up and leaving returned");
    assert!(!cleaned, "the cleanup declines while a segment is half made");
    assert_eq!(dead, 1, "the killed world is still seen dead");
    rotorsim::transport::ipc::remove_instance(&inst.0);
    assert!(inst.shm_files().is_empty(), "{:?}", inst.shm_files());
}
