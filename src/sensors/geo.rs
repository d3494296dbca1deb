//! Geodetic coordinates about a home point: the local tangent plane with WGS84 radii of
//! curvature at home (accurate to centimetres over the few kilometres a multirotor flies). The
//! GPS uses [`Home::to_geodetic`]; an estimator inverts it exactly with [`Home::to_enu`].

use crate::math::Vec3;

const WGS84_A: f64 = 6_378_137.0;
const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// Home point: latitude and longitude (deg) and altitude above mean sea level (m) of the world
/// origin.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Home {
    /// Geodetic latitude of the world origin, degrees north (WGS84).
    pub latitude_deg: f64,
    /// Longitude of the world origin, degrees east (WGS84).
    pub longitude_deg: f64,
    /// Altitude of the world origin above mean sea level, m.
    pub altitude_m: f64,
}

impl Home {
    /// PX4's default SITL home (Zürich), 488 m AMSL.
    pub const PX4_DEFAULT: Home = Home {
        latitude_deg: 47.397742,
        longitude_deg: 8.545594,
        altitude_m: 488.0,
    };

    fn radii(&self) -> (f64, f64) {
        let s = self.latitude_deg.to_radians().sin();
        let w = 1.0 - WGS84_E2 * s * s;
        let meridian = WGS84_A * (1.0 - WGS84_E2) / w.powf(1.5);
        let prime_vertical = WGS84_A / w.sqrt();
        (
            meridian + self.altitude_m,
            (prime_vertical + self.altitude_m) * self.latitude_deg.to_radians().cos(),
        )
    }

    /// (latitude deg, longitude deg, altitude m AMSL) of a world ENU position.
    pub fn to_geodetic(&self, enu: &Vec3) -> (f64, f64, f64) {
        let (rn, re) = self.radii();
        (
            self.latitude_deg + (enu.y / rn).to_degrees(),
            self.longitude_deg + (enu.x / re).to_degrees(),
            self.altitude_m + enu.z,
        )
    }

    /// World ENU position of geodetic coordinates (the exact inverse of [`Home::to_geodetic`]).
    pub fn to_enu(&self, latitude_deg: f64, longitude_deg: f64, altitude_m: f64) -> Vec3 {
        let (rn, re) = self.radii();
        Vec3::new(
            (longitude_deg - self.longitude_deg).to_radians() * re,
            (latitude_deg - self.latitude_deg).to_radians() * rn,
            altitude_m - self.altitude_m,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodetic_round_trip_and_scale() {
        let h = Home::PX4_DEFAULT;
        let p = Vec3::new(120.0, -45.5, 12.25);
        let (lat, lon, alt) = h.to_geodetic(&p);
        assert!((h.to_enu(lat, lon, alt) - p).norm() < 1e-9);
        // One degree of latitude is about 111.2 km at 47° N.
        let (lat1, _, _) = h.to_geodetic(&Vec3::new(0.0, 111_200.0, 0.0));
        assert!((lat1 - h.latitude_deg - 1.0).abs() < 0.002);
    }
}
