//! Bridges to external autopilots that fly a rotorsim vehicle through their own simulator
//! interfaces. Frame conventions of the autopilot (NED/FRD) exist only inside these modules.

pub mod ardupilot;
#[cfg(feature = "px4")]
pub mod px4;

use std::net::SocketAddr;

/// A setting a bridge refuses before it starts: which one (a world file's field, after the
/// file's name, or a command-line option with its value) and why. Shown as `setting: problem`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{setting}: {problem}")]
pub struct RefusedSetting {
    /// The field or option, e.g. `worlds/x.toml: vehicles[0].sensors.imu.rate` or `timeout 0 s`.
    pub setting: String,
    /// Why it is refused.
    pub problem: String,
}

impl RefusedSetting {
    /// `setting` refused because of `problem`.
    pub fn new(setting: impl Into<String>, problem: impl Into<String>) -> RefusedSetting {
        RefusedSetting {
            setting: setting.into(),
            problem: problem.into(),
        }
    }
}

/// A bridge's socket could not be set up, or failed while serving.
#[derive(Debug, thiserror::Error)]
#[error("{action} {address}: {source}")]
pub struct SocketError {
    /// What the bridge was doing: "cannot listen on", "setting up", "accepting on", "receiving on".
    pub action: &'static str,
    /// The address of the socket.
    pub address: SocketAddr,
    /// The operating system's error.
    #[source]
    pub source: std::io::Error,
}

impl SocketError {
    /// The error of `action` on the socket at `address`, for `map_err`.
    pub fn on(action: &'static str, address: SocketAddr) -> impl Fn(std::io::Error) -> SocketError + Copy {
        move |source| SocketError {
            action,
            address,
            source,
        }
    }
}
