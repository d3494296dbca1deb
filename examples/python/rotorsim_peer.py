"""A third-party peer's view of rotorsim's shared memory, written from docs/messages.md alone:
the message layouts as ctypes structures (their `type_name()` is the Rust type name iceoryx2
checks), the instance's iceoryx2 configuration, and the services with their documented
quality of service. Used by observer.py and hover_controller.py; needs PyPI `iceoryx2==0.10.0`.
"""

import ctypes
import os
import tempfile

import iceoryx2 as iox2

# docs/messages.md, "Services": quality of service every process uses.
BUFFER = 16
BORROWED = 2
MAX_PORTS = 8
MAX_NODES = 16
# The world's own services (`_world/...`): sized for 64 vehicles and 4 observers.
WORLD_SCOPE = "_world"
WORLD_PORTS = 64 + 4
WORLD_NODES = 2 * (1 + 64 + 4)

# Clock.flags, ActuatorMotors.flags
CLOCK_END = 1
MOTORS_ARMED = 1
# VehicleStateEstimate.health
HEALTH_VALID = 1


class Stamp(ctypes.Structure):
    _fields_ = [("tick", ctypes.c_uint64), ("time_ns", ctypes.c_uint64)]


def _message(name, fields):
    """A ctypes structure for rotorsim message `name` (stamp first), iceoryx2 type name
    `rotorsim::<name>`."""
    cls = type(name, (ctypes.Structure,), {"_fields_": [("stamp", Stamp)] + fields})
    cls.type_name = staticmethod(lambda: "rotorsim::" + name)
    return cls


F64 = ctypes.c_double
U32 = ctypes.c_uint32
U64 = ctypes.c_uint64

Clock = _message(
    "Clock",
    [("physics_dt_ns", U64), ("control_period_ns", U64), ("sensors", U32), ("flags", U32)],
)
VehicleOdometry = _message(
    "VehicleOdometry",
    [
        ("position_m", F64 * 3),
        ("velocity_m_s", F64 * 3),
        ("q_wxyz", F64 * 4),
        ("angular_velocity_rad_s", F64 * 3),
        ("acceleration_m_s2", F64 * 3),
    ],
)
VehicleStateEstimate = _message(
    "VehicleStateEstimate",
    [
        ("position_m", F64 * 3),
        ("velocity_m_s", F64 * 3),
        ("q_wxyz", F64 * 4),
        ("angular_velocity_rad_s", F64 * 3),
        ("gyro_bias_rad_s", F64 * 3),
        ("accel_bias_m_s2", F64 * 3),
        ("variance", F64 * 15),
        ("health", U32),
        ("source", U32),
    ],
)
ActuatorMotors = _message(
    "ActuatorMotors",
    [("control_rad_s", F64 * 8), ("count", U32), ("flags", U32)],
)
ObserverAck = _message("ObserverAck", [("pid", U32), ("_reserved", U32)])

# The sizes docs/messages.md gives.
assert ctypes.sizeof(Clock) == 40
assert ctypes.sizeof(VehicleOdometry) == 144
assert ctypes.sizeof(VehicleStateEstimate) == 296
assert ctypes.sizeof(ActuatorMotors) == 88
assert ctypes.sizeof(ObserverAck) == 24


class Bus:
    """This process's node in a rotorsim instance, with the instance's prefix and root."""

    def __init__(self, instance, node_name):
        self.instance = instance
        cfg = iox2.config.default()
        cfg.global_cfg.prefix = iox2.FileName.new("rs_%s_" % instance)
        root = os.path.join(tempfile.gettempdir(), "rotorsim-iox2", instance)
        os.makedirs(root, exist_ok=True)
        cfg.global_cfg.root_path = iox2.Path.new(root + "/")
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(node_name))
            .config(cfg)
            .signal_handling_mode(iox2.SignalHandlingMode.HandleTerminationRequests)
            .create(iox2.ServiceType.Ipc)
        )

    def _name(self, scope, leaf):
        return iox2.ServiceName.new("rotorsim/%s/%s/%s" % (self.instance, scope, leaf))

    def pubsub(self, scope, topic, message):
        ports, nodes = (WORLD_PORTS, WORLD_NODES) if scope == WORLD_SCOPE else (MAX_PORTS, MAX_NODES)
        return (
            self.node.service_builder(self._name(scope, topic))
            .publish_subscribe(message)
            .history_size(0)
            .subscriber_max_buffer_size(BUFFER)
            .subscriber_max_borrowed_samples(BORROWED)
            .max_publishers(ports)
            .max_subscribers(MAX_PORTS)
            .max_nodes(nodes)
            .open_or_create()
        )

    def event(self, scope, name):
        ports, nodes = (WORLD_PORTS, WORLD_NODES) if scope == WORLD_SCOPE else (MAX_PORTS, MAX_NODES)
        return (
            self.node.service_builder(self._name(scope, name))
            .event()
            .max_notifiers(ports)
            .max_listeners(MAX_PORTS)
            .max_nodes(nodes)
            .open_or_create()
        )

    def subscriber(self, scope, topic, message):
        return self.pubsub(scope, topic, message).subscriber_builder().create()

    def publisher(self, scope, topic, message):
        return self.pubsub(scope, topic, message).publisher_builder().create()

    def listener(self, scope, name):
        return self.event(scope, name).listener_builder().create()

    def notifier(self, scope, name):
        return self.event(scope, name).notifier_builder().create()


def receive_all(sub, message):
    """Every sample waiting on `sub`, as copies of `message`."""
    out = []
    while True:
        sample = sub.receive()
        if sample is None:
            return out
        out.append(message.from_buffer_copy(sample.payload().contents))
        sample.delete()


def send(pub, value):
    """Publishes a copy of the ctypes structure `value`."""
    pub.send_copy(value)


def wait(listener, seconds):
    """Waits up to `seconds` for notifications on `listener` (and takes them)."""
    return listener.timed_wait(iox2.Duration.from_secs_f64(seconds))
