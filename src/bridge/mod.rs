//! Bridges to external autopilots that fly a rotorsim vehicle through their own simulator
//! interfaces. Frame conventions of the autopilot (NED/FRD) exist only inside these modules.

pub mod ardupilot;
#[cfg(feature = "px4")]
pub mod px4;
