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

#[derive(Debug, Error)]
#[error("iceoryx2 ({what}): {detail}")]
pub struct TransportError {
    pub what: String,
    pub detail: String,
}

fn err(what: impl Into<String>, e: impl std::fmt::Display) -> TransportError {
    TransportError {
        what: what.into(),
        detail: e.to_string(),
    }
}

/// A message type that may cross the bus.
pub trait Message: Copy + core::fmt::Debug + ZeroCopySend + 'static {}
impl<T: Copy + core::fmt::Debug + ZeroCopySend + 'static> Message for T {}

const BUFFER: usize = 16;
const MAX_PORTS: usize = 8;
const MAX_NODES: usize = 16;

/// The iceoryx2 configuration of an instance.
pub fn config(instance: &Instance) -> Result<Config, TransportError> {
    let mut cfg = Config::default();
    cfg.global.prefix = FileName::new(instance.prefix().as_bytes()).map_err(|e| err("prefix", format!("{e:?}")))?;
    let root = instance.root();
    std::fs::create_dir_all(&root).map_err(|e| err(format!("root {}", root.display()), e))?;
    let root = format!("{}/", root.display());
    cfg.global
        .set_root_path(&Path::new(root.as_bytes()).map_err(|e| err("root", format!("{e:?}")))?);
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
    pub name: String,
    pub pid: u32,
}

impl Bus {
    /// Joins `instance` as node `name`. iceoryx2 cleans up dead nodes of the instance here.
    /// `handle_signals`: let SIGINT/SIGTERM end waits instead of the process.
    pub fn open(instance: &Instance, name: &str, handle_signals: bool) -> Result<Bus, TransportError> {
        let cfg = config(instance)?;
        let mode = if handle_signals {
            SignalHandlingMode::HandleTerminationRequests
        } else {
            SignalHandlingMode::Disabled
        };
        let node = NodeBuilder::new()
            .name(&NodeName::new(name).map_err(|e| err("node name", format!("{e:?}")))?)
            .config(&cfg)
            .signal_handling_mode(mode)
            .create::<ipc::Service>()
            .map_err(|e| err(format!("node {name}"), e))?;
        Ok(Bus {
            node,
            cfg,
            instance: instance.clone(),
        })
    }

    pub fn instance(&self) -> &Instance {
        &self.instance
    }

    fn service_name(&self, vehicle: &str, leaf: &str) -> Result<ServiceName, TransportError> {
        let n = self.instance.service(vehicle, leaf);
        ServiceName::new(&n).map_err(|e| err(format!("service name {n}"), format!("{e:?}")))
    }

    fn pubsub<T: Message>(
        &self,
        vehicle: &str,
        topic: Topic,
    ) -> Result<publish_subscribe::PortFactory<ipc::Service, T, ()>, TransportError> {
        let name = self.service_name(vehicle, topic.name())?;
        self.node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .history_size(0)
            .subscriber_max_buffer_size(BUFFER)
            .subscriber_max_borrowed_samples(2)
            .max_publishers(MAX_PORTS)
            .max_subscribers(MAX_PORTS)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|e| err(format!("service {}", self.instance.service(vehicle, topic.name())), e))
    }

    fn event(&self, vehicle: &str, wake: Wake) -> Result<event::PortFactory<ipc::Service>, TransportError> {
        let name = self.service_name(vehicle, wake.name())?;
        self.node
            .service_builder(&name)
            .event()
            .max_notifiers(MAX_PORTS)
            .max_listeners(MAX_PORTS)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|e| err(format!("event {}", self.instance.service(vehicle, wake.name())), e))
    }

    pub fn publisher<T: Message>(&self, vehicle: &str, topic: Topic) -> Result<Pub<T>, TransportError> {
        let service = self.pubsub::<T>(vehicle, topic)?;
        let port = service
            .publisher_builder()
            .create()
            .map_err(|e| err(format!("publisher {}", topic.name()), e))?;
        Ok(Pub { port, service })
    }

    pub fn subscriber<T: Message>(&self, vehicle: &str, topic: Topic) -> Result<Sub<T>, TransportError> {
        let service = self.pubsub::<T>(vehicle, topic)?;
        let port = service
            .subscriber_builder()
            .buffer_size(BUFFER)
            .create()
            .map_err(|e| err(format!("subscriber {}", topic.name()), e))?;
        Ok(Sub { port, service })
    }

    pub fn notifier(&self, vehicle: &str, wake: Wake) -> Result<Notify, TransportError> {
        let service = self.event(vehicle, wake)?;
        let port = service
            .notifier_builder()
            .create()
            .map_err(|e| err(format!("notifier {}", wake.name()), e))?;
        Ok(Notify { port, service })
    }

    pub fn waiter(&self, vehicle: &str, wake: Wake) -> Result<Waiter, TransportError> {
        let service = self.event(vehicle, wake)?;
        let listener = service
            .listener_builder()
            .create()
            .map_err(|e| err(format!("listener {}", wake.name()), e))?;
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(self.node.signal_handling_mode())
            .create::<ipc::Service>()
            .map_err(|e| err("waitset", format!("{e:?}")))?;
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
        alive_nodes_in(&self.cfg)
    }

    /// Frees what dead nodes of this instance left behind.
    pub fn cleanup_dead_nodes(&self) {
        let _ = self.node.try_cleanup_dead_nodes();
    }
}

pub struct Pub<T: Message> {
    port: Publisher<ipc::Service, T, ()>,
    service: publish_subscribe::PortFactory<ipc::Service, T, ()>,
}

impl<T: Message> Pub<T> {
    pub fn send(&self, value: &T) -> Result<(), TransportError> {
        let sample = self.port.loan_uninit().map_err(|e| err("loan", e))?;
        sample.write_payload(*value).send().map_err(|e| err("send", e))?;
        Ok(())
    }

    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }
}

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
            .map_err(|e| err("receive", e))?
            .map(|s| *s.payload()))
    }

    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }
}

pub struct Notify {
    port: Notifier<ipc::Service>,
    service: event::PortFactory<ipc::Service>,
}

impl Notify {
    pub fn notify(&self) -> Result<(), TransportError> {
        self.port.notify().map(|_| ()).map_err(|e| err("notify", e))
    }

    pub fn listeners(&self) -> usize {
        self.service.dynamic_config().number_of_listeners()
    }
}

/// How a wait ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Woke {
    Notified,
    TimedOut,
    /// SIGINT/SIGTERM arrived (with signal handling on).
    Interrupted,
}

pub struct Waiter {
    listener: Listener<ipc::Service>,
    waitset: WaitSet<ipc::Service>,
    service: event::PortFactory<ipc::Service>,
}

impl Waiter {
    /// Blocks until notified, `timeout` passes, or a termination signal arrives.
    pub fn wait(&self, timeout: Duration) -> Result<Woke, TransportError> {
        // A notification that arrived before we wait is still pending in the listener.
        let mut woke = false;
        self.listener
            .try_wait(|_| woke = true)
            .map_err(|e| err("listener", e))?;
        if woke {
            return Ok(Woke::Notified);
        }
        // The wait set can also return early with nothing pending (a wake-up whose notification
        // was already taken above, or a spurious one): that is neither a notification nor the
        // timeout, so wait out the rest (reporting it as a timeout once made the world give up
        // on a controller 60 s too early).
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let guard = self
                .waitset
                .attach_notification(&self.listener)
                .map_err(|e| err("waitset attach", format!("{e:?}")))?;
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
                .map_err(|e| err("waitset wait", format!("{e:?}")))?;
            drop(guard);
            match result {
                WaitSetRunResult::Interrupt | WaitSetRunResult::TerminationRequest => return Ok(Woke::Interrupted),
                _ if woke => return Ok(Woke::Notified),
                _ if std::time::Instant::now() >= deadline => return Ok(Woke::TimedOut),
                _ => {}
            }
        }
    }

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

fn alive_nodes_in(cfg: &Config) -> Vec<String> {
    let mut alive = Vec::new();
    let _ = Node::<ipc::Service>::list(cfg, |state| {
        if let NodeState::Alive(v) = &state {
            if let Some(d) = v.details().as_ref() {
                alive.push(d.name().as_str().to_string());
            }
        }
        CallbackProgression::Continue
    });
    alive
}

/// Names of the living nodes of an instance, without joining it (for tests and diagnostics).
pub fn alive_nodes_of(instance: &Instance) -> Vec<String> {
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
