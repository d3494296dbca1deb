//! The process contract as Markdown — quality of service, overflow, the world's start
//! condition, timeouts, signals, the `armed` bit and observers — generated from the constants
//! the processes use, so `docs/messages.md` states the numbers the code has (a test compares).

use crate::sitl::processes::{CONNECT_TIMEOUT, PEERS_LEAVING_WAIT, PEER_SILENCE_LIMIT, WORLD_START_GRACE};
use crate::transport::ipc::{BUFFER, MAX_NODES, MAX_OBSERVERS, MAX_PORTS, MAX_SITL_VEHICLES, WORLD_NODES, WORLD_PORTS};

/// The contract section of `docs/messages.md`.
pub fn contract_markdown() -> String {
    let connect = CONNECT_TIMEOUT.as_secs();
    let grace = WORLD_START_GRACE.as_secs();
    let first = PEER_SILENCE_LIMIT.as_secs();
    let leaving = PEERS_LEAVING_WAIT.as_secs();
    format!(
        "## The contract

Generated from the code (`rotorsim messages`), like the layouts below.

### Quality of service

Every process opens every service with open-or-create and the same settings, so whichever
comes first creates it and the others can open it:

- publish-subscribe: history 0, subscriber buffer {BUFFER} samples, at most 2 samples borrowed
  per subscriber, {MAX_PORTS} subscribers, {MAX_PORTS} publishers and {MAX_NODES} nodes per
  vehicle service; the world's `_world/observer_ack` takes {WORLD_PORTS} publishers and
  {WORLD_NODES} nodes;
- events: {MAX_PORTS} listeners, {MAX_PORTS} notifiers and {MAX_NODES} nodes per vehicle service;
  `_world/wake_world` takes {WORLD_PORTS} notifiers (one per controller and per lossless
  observer) and {WORLD_NODES} nodes.

A peer may open a service asking for less than these; asking for more fails to open it. So
`sitl` runs at most {MAX_SITL_VEHICLES} vehicles (it refuses more, naming the limit, before
any process starts; `run` flies any number) and at most {MAX_OBSERVERS} observers.

### Overflow

iceoryx2's safe overflow: a subscriber keeps the newest {BUFFER} samples, and one that arrives
while {BUFFER} are unread overwrites the oldest, silently. The lockstep peers never fall behind
(one sample per topic per tick, read before they answer); an observer that reads slower than the
run loses samples this way, unless it is lossless (below).

### Start condition

The world creates its subscribers, then its publishers and notifiers, and waits — at most
{connect} s; SIGINT, SIGTERM or SIGHUP end the wait at once, and the world leaves the instance
clean — until, for every vehicle, `actuator_motors` and `vehicle_state_estimate` each have at
least one publisher, `wake_estimator` has a listener and `clock` has at least 2 subscribers, and
`_world/wake_world` has one notifier per vehicle. With `--observers N` it also waits until the
vehicles' `clock` services have N subscribers beyond those 2 each, summed over the vehicles;
with `--lossless`, until `_world/observer_ack` has N publishers and `_world/wake_world` N
notifiers more. Then tick 0 goes out. Each peer therefore creates its subscribers and listener
before its publishers and notifier: when the world sees a peer's publisher, the peer is ready.

### Timeouts and stalls

- The world waits for each tick's motor commands (and a lossless observer's acks) for
  `[sitl] command_timeout` seconds of its own waiting (time a process spends stopped, Ctrl-Z,
  does not count), then names the process that stopped answering: one that died, by its node;
  else the estimator of a vehicle whose estimate of the tick is missing too; else its
  controller — with its pid and whether it is stopped. `command_timeout` lies in [0.05, 3600] s.
- An estimator or controller waits up to {first} s for its first message, and gives up after
  {grace} s if no world is in the instance. Once the run is under way it waits
  2 × `command_timeout` for each next message (so that the world, which knows whom it waits for,
  reports a stalled controller first), then names the process upstream: the world if the tick's
  `clock` is missing, else the estimator. A peer whose world is gone says so and exits.
- `sitl` refuses a `--speed` under which one control tick takes longer than `command_timeout`.
- After the last tick the world waits up to {leaving} s for its peers to leave; the last process
  out removes the instance's files from /dev/shm and its root directory.

### Signals

SIGINT, SIGTERM and SIGHUP end a process's run: it stops waiting, completes its records (the log
flushed, the MCAP file finished), leaves the instance clean and exits with status 1 and one line
naming the signal. Any other signal (SIGCONT after a stop above all) only interrupts a wait,
which resumes. The processes `sitl` starts die with it (the kernel sends them SIGTERM when it
dies, even by SIGKILL).

### Motor commands: `armed`

`ActuatorMotors.count` rotors are read from `control_rad_s` (the slots past it are ignored);
each command is clamped to [0, the rotor's top speed]. Without the `ARMED` bit (bit 0 of
`flags`) the world commands every rotor to zero, whatever `control_rad_s` says: a disarmed
vehicle's rotors spin down with their motor lag.

### Observers

A process of your own may watch a run: it opens the services it reads and subscribes to the
`clock` of at least one vehicle (that subscription is what the world counts). Its node must not
be named like the run's own processes (`world`, `estimator-*`, `controller-*`).

- `sitl --observers N` (also `world --observers N`) holds tick 0 until N observers have joined,
  so an observer sees the run from its first tick. An observer may join before `sitl` starts
  (with `--instance` given: `sitl` then keeps the observers' files instead of cleaning the
  instance) or after.
- `--lossless` makes the observers part of the lockstep: after reading what it wants of tick k
  (typically waiting for the tick's `actuator_motors`, which comes last), each observer
  publishes an `ObserverAck` stamped k with its pid on `_world/observer_ack` and notifies
  `_world/wake_world`. The world publishes tick k + 1 only when N distinct observers have
  acknowledged tick k, so an observer's buffer never overflows; a silent one is reported after
  `command_timeout` like a controller.
- After the run `sitl` waits up to {leaving} s for the observers to leave before it removes the
  instance (an observer that stays removes its own files when it leaves).

"
    )
}
