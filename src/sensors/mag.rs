//! Magnetometer: the world field (ENU, Gauss) rotated into the body, plus noise and bias.

use rand_chacha::ChaCha8Rng;

use super::config::MagConfig;
use super::noise::NoisyChannel;
use crate::math::{Quat, Vec3};
use crate::messages::{SensorMag, Stamp};

/// Three-axis magnetometer with its noise and bias.
#[derive(Debug, Clone)]
pub struct Mag {
    field_w: Vec3,
    channel: NoisyChannel,
    rng: ChaCha8Rng,
}

impl Mag {
    /// A magnetometer sampled every `period_s` s; draws the turn-on bias from `rng`.
    pub fn new(cfg: &MagConfig, period_s: f64, mut rng: ChaCha8Rng) -> Self {
        Mag {
            field_w: Vec3::from(cfg.field_enu_gauss),
            channel: NoisyChannel::new(&cfg.noise, period_s, &mut rng),
            rng,
        }
    }

    /// A reading of the field in the body frame at attitude `q_wb` (body → world), Gauss.
    pub fn sample(&mut self, stamp: Stamp, timestamp_sample_ns: u64, q_wb: &Quat) -> SensorMag {
        let truth = q_wb.inverse_transform_vector(&self.field_w);
        SensorMag {
            stamp,
            timestamp_sample_ns,
            field_gauss: self.channel.sample(&truth, &mut self.rng).into(),
        }
    }
}
