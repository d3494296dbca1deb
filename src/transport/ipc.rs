//! The thin typed layer over iceoryx2: estimator, controller and world code use [`Bus`],
//! [`Pub`], [`Sub`], [`Notify`] and [`Waiter`] and never touch iceoryx2 directly.
//!
//! Every process of an instance opens the services with the same quality-of-service settings
//! (history 0, 16-sample subscriber buffers), so whoever comes first creates them. Nodes never
//! read iceoryx2 config files: the configuration is built here from the instance.

use std::time::Duration;

use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use iceoryx2::waitset::WaitSetRunResult;
use thiserror::Error;

use super::names::{Instance, Topic, Wake};

/// A failure of the shared-memory transport, with iceoryx2's own error as its source. The
/// message names what failed (node, service, port) so that the one line a user sees says where.
#[derive(Debug, Error)]
pub enum TransportError {
    /// The instance's root directory could not be made.
    #[error("iceoryx2: instance root {path}: {source}")]
    Root {
        /// The directory ([`Instance::root`]).
        path: std::path::PathBuf,
        /// Why it could not be made.
        #[source]
        source: std::io::Error,
    },
    /// A name iceoryx2 does not accept (too long, bad characters).
    #[error("iceoryx2: invalid {what} {value:?} ({reason})")]
    InvalidName {
        /// Which name: `prefix`, `root`, `node name` or `service name`.
        what: &'static str,
        /// The name as given.
        value: String,
        /// iceoryx2's reason, as it prints it (its name errors do not implement `Error`).
        reason: String,
    },
    /// The process could not join the instance as a node.
    #[error("iceoryx2: node {name}: {source}")]
    Node {
        /// The node name ([`Instance::node_name`]).
        name: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::node::NodeCreationFailure,
    },
    /// A publish-subscribe service could not be opened or created (for example its settings
    /// differ from those of the process that created it, or it has no room for another node).
    #[error("iceoryx2: service {service}: {source}")]
    Service {
        /// The full service name (`rotorsim/<instance>/<vehicle>/<topic>`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError,
    },
    /// An event (wake-up) service could not be opened or created.
    #[error("iceoryx2: event {service}: {source}")]
    Event {
        /// The full event service name (`rotorsim/<instance>/<vehicle>/wake_…`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::service::builder::event::EventOpenOrCreateError,
    },
    /// No publisher could be added to the service (all its publisher ports are taken).
    #[error("iceoryx2: publisher of {service}: {source}")]
    Publisher {
        /// The full service name (`rotorsim/<instance>/<vehicle>/<topic>`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::port::publisher::PublisherCreateError,
    },
    /// No subscriber could be added to the service (all its subscriber ports are taken).
    #[error("iceoryx2: subscriber of {service}: {source}")]
    Subscriber {
        /// The full service name (`rotorsim/<instance>/<vehicle>/<topic>`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::port::subscriber::SubscriberCreateError,
    },
    /// No notifier could be added to the event service.
    #[error("iceoryx2: notifier of {service}: {source}")]
    Notifier {
        /// The full event service name (`rotorsim/<instance>/<vehicle>/wake_…`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::port::notifier::NotifierCreateError,
    },
    /// No listener could be added to the event service.
    #[error("iceoryx2: listener of {service}: {source}")]
    Listener {
        /// The full event service name (`rotorsim/<instance>/<vehicle>/wake_…`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::port::listener::ListenerCreateError,
    },
    /// The wait set behind a [`Waiter`] could not be created (iceoryx2's error).
    #[error("iceoryx2: wait set: {0}")]
    WaitSet(#[source] iceoryx2::waitset::WaitSetCreateError),
    /// A listener could not be attached to its wait set (iceoryx2's error).
    #[error("iceoryx2: wait set attachment: {0}")]
    Attach(#[source] iceoryx2::waitset::WaitSetAttachmentError),
    /// Waiting on the wait set failed (iceoryx2's error).
    #[error("iceoryx2: wait: {0}")]
    Wait(#[source] iceoryx2::waitset::WaitSetRunError),
    /// Taking the pending notifications of a listener failed (iceoryx2's error).
    #[error("iceoryx2: listener wait: {0}")]
    ListenerWait(#[source] iceoryx2::port::listener::ListenerWaitError),
    /// No sample could be loaned from the publisher's shared memory to write the message into.
    #[error("iceoryx2: loan on {service}: {source}")]
    Loan {
        /// The full service name (`rotorsim/<instance>/<vehicle>/<topic>`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::port::LoanError,
    },
    /// A loaned sample could not be delivered.
    #[error("iceoryx2: send on {service}: {source}")]
    Send {
        /// The full service name (`rotorsim/<instance>/<vehicle>/<topic>`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::port::SendError,
    },
    /// Receiving a sample failed.
    #[error("iceoryx2: receive on {service}: {source}")]
    Receive {
        /// The full service name (`rotorsim/<instance>/<vehicle>/<topic>`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::port::ReceiveError,
    },
    /// A wake-up notification could not be sent.
    #[error("iceoryx2: notify {service}: {source}")]
    Notify {
        /// The full event service name (`rotorsim/<instance>/<vehicle>/wake_…`).
        service: String,
        /// iceoryx2's error.
        #[source]
        source: iceoryx2::port::notifier::NotifierNotifyError,
    },
}

fn invalid_name(what: &'static str, value: &str, reason: impl std::fmt::Debug) -> TransportError {
    TransportError::InvalidName {
        what,
        value: value.to_string(),
        reason: format!("{reason:?}"),
    }
}

/// A message type that may cross the bus.
pub trait Message: Copy + core::fmt::Debug + ZeroCopySend + 'static {}
impl<T: Copy + core::fmt::Debug + ZeroCopySend + 'static> Message for T {}

/// Samples a subscriber holds before the oldest is overwritten (iceoryx2's safe overflow).
pub const BUFFER: usize = 16;
/// Publishers, subscribers, notifiers and listeners of one vehicle's service.
pub const MAX_PORTS: usize = 8;
/// Nodes (processes) that may open one vehicle's service.
pub const MAX_NODES: usize = 16;
/// Most vehicles a SITL run may have: the world's own services (`_world/...`) are sized for
/// them (one `wake_world` notifier per controller), and `sitl` refuses more before it starts.
pub const MAX_SITL_VEHICLES: usize = 64;
/// Most observers (`sitl --observers`) an instance is sized for: each takes a subscriber on the
/// topics it reads (of the [`MAX_PORTS`] per service: the estimator and controller take 2) and,
/// as a lossless observer, a `wake_world` notifier and an `observer_ack` publisher.
pub const MAX_OBSERVERS: usize = 4;
/// Ports of a world-scope service (`_world/...`): a notifier or publisher per controller and
/// per observer.
pub const WORLD_PORTS: usize = MAX_SITL_VEHICLES + MAX_OBSERVERS;
/// Nodes that may open a world-scope service: the world, every controller, every observer, and
/// room for one more of each kind joining while another leaves.
pub const WORLD_NODES: usize = 2 * (1 + MAX_SITL_VEHICLES + MAX_OBSERVERS);

/// Port and node limits of a service of `vehicle`'s scope: every process derives the same ones,
/// so whichever creates a service, the others can open it.
fn limits(vehicle: &str) -> (usize, usize) {
    if vehicle == super::names::WORLD_SCOPE {
        (WORLD_PORTS, WORLD_NODES)
    } else {
        (MAX_PORTS, MAX_NODES)
    }
}

/// The iceoryx2 configuration of an instance.
pub fn config(instance: &Instance) -> Result<Config, TransportError> {
    let mut cfg = Config::default();
    // iceoryx2 cleans up after dead nodes when a node is created or dropped and when a service
    // is opened, and that cleanup waits for good on a segment whose maker was killed before it
    // had sized it (a process SIGKILLed while joining: a test hung there for 18 minutes). The
    // bus does the same cleanup itself, only when no segment of the instance is half made
    // ([`Bus::cleanup_dead_nodes`]).
    cfg.global.node.cleanup_dead_nodes_on_creation = false;
    cfg.global.node.cleanup_dead_nodes_on_destruction = false;
    cfg.global.service.cleanup_dead_nodes_on_open = false;
    let prefix = instance.prefix();
    cfg.global.prefix = FileName::new(prefix.as_bytes()).map_err(|e| invalid_name("prefix", &prefix, e))?;
    let root = instance.root();
    std::fs::create_dir_all(&root).map_err(|source| TransportError::Root {
        path: root.clone(),
        source,
    })?;
    let root = format!("{}/", root.display());
    cfg.global
        .set_root_path(&Path::new(root.as_bytes()).map_err(|e| invalid_name("root", &root, e))?);
    Ok(cfg)
}

/// A process's connection to an instance's bus.
pub struct Bus {
    node: Node<ipc::Service>,
    cfg: Config,
    instance: Instance,
}

/// A node of the instance that died without cleaning up.
#[derive(Debug, Clone, PartialEq)]
pub struct DeadNode {
    /// Its node name ([`Instance::node_name`]).
    pub name: String,
    /// The process id it had.
    pub pid: u32,
}

impl Bus {
    /// Joins `instance` as node `name`, cleaning up what the instance's dead nodes left
    /// ([`Bus::cleanup_dead_nodes`]). `handle_signals`: let SIGINT/SIGTERM/SIGHUP end waits
    /// instead of the process ([`super::signals`]).
    pub fn open(instance: &Instance, name: &str, handle_signals: bool) -> Result<Bus, TransportError> {
        if handle_signals {
            super::signals::install();
        }
        let cfg = config(instance)?;
        let mode = if handle_signals {
            SignalHandlingMode::HandleTerminationRequests
        } else {
            SignalHandlingMode::Disabled
        };
        let node = NodeBuilder::new()
            .name(&NodeName::new(name).map_err(|e| invalid_name("node name", name, e))?)
            .config(&cfg)
            .signal_handling_mode(mode)
            .create::<ipc::Service>()
            .map_err(|source| TransportError::Node {
                name: name.to_string(),
                source,
            })?;
        let bus = Bus {
            node,
            cfg,
            instance: instance.clone(),
        };
        // What a dead predecessor (a killed peer restarted by hand) left in the services.
        bus.cleanup_dead_nodes();
        Ok(bus)
    }

    /// The instance this bus belongs to.
    pub fn instance(&self) -> &Instance {
        &self.instance
    }

    fn service_name(&self, vehicle: &str, leaf: &str) -> Result<ServiceName, TransportError> {
        let n = self.instance.service(vehicle, leaf);
        ServiceName::new(&n).map_err(|e| invalid_name("service name", &n, e))
    }

    fn pubsub<T: Message>(
        &self,
        vehicle: &str,
        topic: Topic,
    ) -> Result<publish_subscribe::PortFactory<ipc::Service, T, ()>, TransportError> {
        let name = self.service_name(vehicle, topic.name())?;
        let (ports, nodes) = limits(vehicle);
        self.node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .history_size(0)
            .subscriber_max_buffer_size(BUFFER)
            .subscriber_max_borrowed_samples(2)
            .max_publishers(ports)
            .max_subscribers(MAX_PORTS)
            .max_nodes(nodes)
            .open_or_create()
            .map_err(|source| TransportError::Service {
                service: self.instance.service(vehicle, topic.name()),
                source,
            })
    }

    fn event(&self, vehicle: &str, wake: Wake) -> Result<event::PortFactory<ipc::Service>, TransportError> {
        let name = self.service_name(vehicle, wake.name())?;
        let (ports, nodes) = limits(vehicle);
        self.node
            .service_builder(&name)
            .event()
            .max_notifiers(ports)
            .max_listeners(MAX_PORTS)
            .max_nodes(nodes)
            .open_or_create()
            .map_err(|source| TransportError::Event {
                service: self.instance.service(vehicle, wake.name()),
                source,
            })
    }

    /// A publisher of `T` on `vehicle`'s `topic` (`vehicle` may be
    /// [`WORLD_SCOPE`](super::names::WORLD_SCOPE)), opening or creating the service with the
    /// instance-wide settings. Every process must use the same `T` for a topic.
    pub fn publisher<T: Message>(&self, vehicle: &str, topic: Topic) -> Result<Pub<T>, TransportError> {
        let service = self.pubsub::<T>(vehicle, topic)?;
        let port = service
            .publisher_builder()
            .create()
            .map_err(|source| TransportError::Publisher {
                service: self.instance.service(vehicle, topic.name()),
                source,
            })?;
        Ok(Pub { port, service })
    }

    /// A subscriber of `T` on `vehicle`'s `topic`, holding up to [`BUFFER`] unread samples (the
    /// oldest is overwritten when a reader falls behind). It sees only samples sent after it
    /// connected (history 0).
    pub fn subscriber<T: Message>(&self, vehicle: &str, topic: Topic) -> Result<Sub<T>, TransportError> {
        let service = self.pubsub::<T>(vehicle, topic)?;
        let port = service
            .subscriber_builder()
            .buffer_size(BUFFER)
            .create()
            .map_err(|source| TransportError::Subscriber {
                service: self.instance.service(vehicle, topic.name()),
                source,
            })?;
        Ok(Sub { port, service })
    }

    /// A notifier on `vehicle`'s wake-up event `wake`: how a process tells the next one in the
    /// lockstep chain that its message is out.
    pub fn notifier(&self, vehicle: &str, wake: Wake) -> Result<Notify, TransportError> {
        let service = self.event(vehicle, wake)?;
        let port = service
            .notifier_builder()
            .create()
            .map_err(|source| TransportError::Notifier {
                service: self.instance.service(vehicle, wake.name()),
                source,
            })?;
        Ok(Notify { port, service })
    }

    /// A listener on `vehicle`'s wake-up event `wake` with its own wait set, so that
    /// [`Waiter::wait`] blocks without spinning and follows this bus's signal handling.
    pub fn waiter(&self, vehicle: &str, wake: Wake) -> Result<Waiter, TransportError> {
        let service = self.event(vehicle, wake)?;
        let listener = service
            .listener_builder()
            .create()
            .map_err(|source| TransportError::Listener {
                service: self.instance.service(vehicle, wake.name()),
                source,
            })?;
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(self.node.signal_handling_mode())
            .create::<ipc::Service>()
            .map_err(TransportError::WaitSet)?;
        Ok(Waiter {
            listener,
            waitset,
            service,
        })
    }

    /// Nodes of this instance that died (a killed process), by name.
    pub fn dead_nodes(&self) -> Vec<DeadNode> {
        let mut dead = Vec::new();
        let _ = Node::<ipc::Service>::list(&self.cfg, |state| {
            if let NodeState::Dead(v) = &state {
                if let Some(d) = v.details().as_ref() {
                    dead.push(DeadNode {
                        name: d.name().as_str().to_string(),
                        pid: d.process_id().value() as u32,
                    });
                }
            }
            CallbackProgression::Continue
        });
        dead
    }

    /// Names of the living nodes of this instance.
    pub fn alive_nodes(&self) -> Vec<String> {
        alive_nodes_in(&self.cfg).into_iter().map(|n| n.name).collect()
    }

    /// The process id of the living node `name` of this instance, if there is one.
    pub fn alive_pid(&self, name: &str) -> Option<u32> {
        alive_nodes_in(&self.cfg)
            .into_iter()
            .find(|n| n.name == name)
            .map(|n| n.pid)
    }

    /// Frees what dead nodes of this instance left behind, unless a segment of the instance is
    /// half made (then it waits for a later call): iceoryx2's cleanup opens the dead nodes'
    /// segments and would wait for good on one whose maker died before finishing it. Returns
    /// whether it cleaned up.
    pub fn cleanup_dead_nodes(&self) -> bool {
        if has_half_made_segment(&self.instance) {
            return false;
        }
        let _ = self.node.try_cleanup_dead_nodes();
        true
    }
}

impl Drop for Bus {
    fn drop(&mut self) {
        self.cleanup_dead_nodes();
    }
}

/// Whether a shared-memory segment of `instance` is not made yet: empty (not sized) or not yet
/// readable (iceoryx2 makes a segment readable once it is initialised). Such a segment is either
/// being made by a live process, which finishes it in moments, or was left by a killed one.
fn has_half_made_segment(instance: &Instance) -> bool {
    use std::os::unix::fs::PermissionsExt;
    let prefix = instance.prefix();
    let Ok(entries) = std::fs::read_dir("/dev/shm") else {
        return false;
    };
    entries.flatten().any(|e| {
        e.file_name().to_string_lossy().starts_with(&prefix)
            && e.metadata()
                .map(|m| m.len() == 0 || m.permissions().mode() & 0o400 == 0)
                .unwrap_or(false)
    })
}

/// A typed publisher of one service ([`Bus::publisher`]). Every send copies the value into shared
/// memory once; subscribers read it there.
pub struct Pub<T: Message> {
    port: Publisher<ipc::Service, T, ()>,
    service: publish_subscribe::PortFactory<ipc::Service, T, ()>,
}

impl<T: Message> Pub<T> {
    /// Publishes a copy of `value` to every connected subscriber. Nobody connected is not an
    /// error: the sample is dropped.
    pub fn send(&self, value: &T) -> Result<(), TransportError> {
        let sample = self.port.loan_uninit().map_err(|source| TransportError::Loan {
            service: self.service.name().to_string(),
            source,
        })?;
        sample
            .write_payload(*value)
            .send()
            .map_err(|source| TransportError::Send {
                service: self.service.name().to_string(),
                source,
            })?;
        Ok(())
    }

    /// Subscribers now connected to the service (of any process).
    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }
}

/// A typed subscriber of one service ([`Bus::subscriber`]).
pub struct Sub<T: Message> {
    port: Subscriber<ipc::Service, T, ()>,
    service: publish_subscribe::PortFactory<ipc::Service, T, ()>,
}

impl<T: Message> Sub<T> {
    /// The oldest unread message, if any.
    pub fn receive(&self) -> Result<Option<T>, TransportError> {
        Ok(self
            .port
            .receive()
            .map_err(|source| TransportError::Receive {
                service: self.service.name().to_string(),
                source,
            })?
            .map(|s| *s.payload()))
    }

    /// Publishers now connected to the service (of any process).
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }
}

/// The sending side of a wake-up event ([`Bus::notifier`]).
pub struct Notify {
    port: Notifier<ipc::Service>,
    service: event::PortFactory<ipc::Service>,
}

impl Notify {
    /// Wakes every listener of the event (a listener not waiting finds it pending at its next
    /// wait).
    pub fn notify(&self) -> Result<(), TransportError> {
        self.port.notify().map(|_| ()).map_err(|source| TransportError::Notify {
            service: self.service.name().to_string(),
            source,
        })
    }

    /// Listeners now connected to the event (of any process).
    pub fn listeners(&self) -> usize {
        self.service.dynamic_config().number_of_listeners()
    }
}

/// How a wait ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Woke {
    /// A notification arrived (possibly before the wait began).
    Notified,
    /// The timeout passed with no notification.
    TimedOut,
    /// SIGINT/SIGTERM/SIGHUP arrived (with signal handling on: [`super::signals::requested`]).
    Interrupted,
}

/// The receiving side of a wake-up event ([`Bus::waiter`]): blocks until notified.
pub struct Waiter {
    listener: Listener<ipc::Service>,
    waitset: WaitSet<ipc::Service>,
    service: event::PortFactory<ipc::Service>,
}

impl Waiter {
    /// Blocks until notified, `timeout` passes, or a termination signal arrives. Any other
    /// signal (SIGCONT after the process was stopped) only interrupts the wait, which resumes.
    pub fn wait(&self, timeout: Duration) -> Result<Woke, TransportError> {
        // A termination signal that arrived before the wait blocks would not interrupt it.
        if super::signals::requested().is_some() {
            return Ok(Woke::Interrupted);
        }
        // A notification that arrived before we wait is still pending in the listener.
        let mut woke = false;
        self.listener
            .try_wait(|_| woke = true)
            .map_err(TransportError::ListenerWait)?;
        if woke {
            return Ok(Woke::Notified);
        }
        // The wait set can also return early with nothing pending (a wake-up whose notification
        // was already taken above, or a spurious one): that is neither a notification nor the
        // timeout, so wait out the rest (reporting it as a timeout once made the world give up
        // on a controller 60 s too early).
        let deadline = std::time::Instant::now() + timeout;
        loop {
            if super::signals::requested().is_some() {
                return Ok(Woke::Interrupted);
            }
            let guard = self
                .waitset
                .attach_notification(&self.listener)
                .map_err(TransportError::Attach)?;
            let remaining = deadline.saturating_duration_since(std::time::Instant::now());
            let result = self
                .waitset
                .wait_and_process_once_with_timeout(
                    |id| {
                        if id.has_event_from(&guard) {
                            let _ = self.listener.try_wait(|_| woke = true);
                        }
                        CallbackProgression::Continue
                    },
                    remaining,
                )
                .map_err(TransportError::Wait)?;
            drop(guard);
            match result {
                WaitSetRunResult::TerminationRequest => return Ok(Woke::Interrupted),
                WaitSetRunResult::Interrupt if super::signals::requested().is_some() => return Ok(Woke::Interrupted),
                _ if woke => return Ok(Woke::Notified),
                _ if std::time::Instant::now() >= deadline => return Ok(Woke::TimedOut),
                _ => {}
            }
        }
    }

    /// Notifiers now connected to the event (of any process): 0 means nobody can wake this
    /// waiter any more.
    pub fn notifiers(&self) -> usize {
        self.service.dynamic_config().number_of_notifiers()
    }
}

/// Removes what an instance leaves in /dev/shm and its root directory. Call once none of the
/// instance's processes is alive any more.
pub fn remove_instance(instance: &Instance) {
    // Plain unlinking, no iceoryx2 node: creating one cleans up dead nodes first, and that
    // blocks for good on the half-made segment of a process killed while it was joining.
    // Every file of the instance carries its prefix (/dev/shm) or lies under its root.
    let prefix = instance.prefix();
    if let Ok(entries) = std::fs::read_dir("/dev/shm") {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&prefix) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let _ = std::fs::remove_dir_all(instance.root());
}

/// [`remove_instance`] once no process of the instance is alive, waiting up to `wait` for the
/// others to leave: how processes started by hand (no supervisor to clean up after them) leave
/// nothing behind. The world waits for its peers, so it is normally the last one out and
/// cleans up; a peer that outlives the world cleans up itself.
pub fn remove_instance_when_unused(instance: &Instance, wait: Duration) {
    let Ok(cfg) = config(instance) else { return };
    let deadline = std::time::Instant::now() + wait;
    loop {
        // A node being created or one of another user's may show as undefined or inaccessible:
        // only dead ones are gone.
        let mut in_use = false;
        let _ = Node::<ipc::Service>::list(&cfg, |state| {
            in_use |= !matches!(state, NodeState::Dead(_));
            CallbackProgression::Continue
        });
        if !in_use {
            remove_instance(instance);
            return;
        }
        if std::time::Instant::now() >= deadline {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// A living node of an instance: its name and process.
#[derive(Debug, Clone, PartialEq)]
pub struct AliveNode {
    /// Its node name ([`Instance::node_name`]).
    pub name: String,
    /// Its process id.
    pub pid: u32,
}

fn alive_nodes_in(cfg: &Config) -> Vec<AliveNode> {
    let mut alive = Vec::new();
    let _ = Node::<ipc::Service>::list(cfg, |state| {
        if let NodeState::Alive(v) = &state {
            if let Some(d) = v.details().as_ref() {
                alive.push(AliveNode {
                    name: d.name().as_str().to_string(),
                    pid: d.process_id().value() as u32,
                });
            }
        }
        CallbackProgression::Continue
    });
    alive
}

/// Names of the living nodes of an instance, without joining it (for tests and diagnostics).
pub fn alive_nodes_of(instance: &Instance) -> Vec<String> {
    alive_node_pids_of(instance).into_iter().map(|n| n.name).collect()
}

/// The living nodes of an instance with their process ids, without joining it.
pub fn alive_node_pids_of(instance: &Instance) -> Vec<AliveNode> {
    config(instance).map(|cfg| alive_nodes_in(&cfg)).unwrap_or_default()
}

/// Files an instance has in /dev/shm (for tests and diagnostics).
pub fn instance_shm_files(instance: &Instance) -> Vec<String> {
    let prefix = instance.prefix();
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(&prefix))
                .collect()
        })
        .unwrap_or_default()
}
