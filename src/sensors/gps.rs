//! GNSS receiver: position (geodetic about the home point) and ENU velocity with white noise,
//! delivered `delay` after measurement through a delay buffer — the message carries the
//! measurement time in `timestamp_sample_ns`, as PX4's `sensor_gps` does.

use std::collections::VecDeque;

use rand_chacha::ChaCha8Rng;

use super::config::GpsConfig;
use super::geo::Home;
use super::noise::gaussian;
use crate::math::Vec3;
use crate::messages::{SensorGps, Stamp};

/// GNSS receiver with white noise and a delivery delay.
#[derive(Debug, Clone)]
pub struct Gps {
    cfg: GpsConfig,
    home: Home,
    delay_ns: u64,
    rng: ChaCha8Rng,
    /// Measured fixes waiting for their delivery time (ns), oldest first.
    queue: VecDeque<(u64, SensorGps)>,
}

impl Gps {
    /// A receiver reporting about `home`, delivering fixes `delay_ns` ns after measurement.
    pub fn new(cfg: &GpsConfig, home: Home, delay_ns: u64, rng: ChaCha8Rng) -> Self {
        Gps {
            cfg: cfg.clone(),
            home,
            delay_ns,
            rng,
            queue: VecDeque::new(),
        }
    }

    /// Measures the vehicle at `time_ns`; the fix is delivered `delay` later.
    pub fn measure(&mut self, time_ns: u64, position_w: &Vec3, velocity_w: &Vec3) {
        let g = &mut self.rng;
        let c = &self.cfg;
        let noisy_p = position_w
            + Vec3::new(
                gaussian(g) * c.horizontal_noise_m,
                gaussian(g) * c.horizontal_noise_m,
                gaussian(g) * c.vertical_noise_m,
            );
        let noisy_v = velocity_w + Vec3::new(gaussian(g), gaussian(g), gaussian(g)) * c.velocity_noise_m_s;
        let (lat, lon, alt) = self.home.to_geodetic(&noisy_p);
        let fix = SensorGps {
            stamp: Stamp::default(),
            timestamp_sample_ns: time_ns,
            latitude_deg: lat,
            longitude_deg: lon,
            altitude_m: alt,
            velocity_enu_m_s: noisy_v.into(),
            eph_m: c.horizontal_noise_m,
            epv_m: c.vertical_noise_m,
            speed_accuracy_m_s: c.velocity_noise_m_s,
            fix_type: 3,
            satellites_used: 12,
        };
        self.queue.push_back((time_ns + self.delay_ns, fix));
    }

    /// The newest fix due by `now_ns`, stamped `stamp` (older due fixes are superseded).
    pub fn deliver(&mut self, stamp: Stamp, now_ns: u64) -> Option<SensorGps> {
        let mut out = None;
        while let Some((due, _)) = self.queue.front() {
            if *due > now_ns {
                break;
            }
            out = self.queue.pop_front().map(|(_, f)| f);
        }
        out.map(|f| SensorGps { stamp, ..f })
    }
}
