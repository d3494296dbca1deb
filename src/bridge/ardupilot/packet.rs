//! ArduPilot's servo packet (SITL JSON backend, `libraries/SITL/SIM_JSON.h`), little-endian and
//! packed:
//!
//! | offset | type | field |
//! |---|---|---|
//! | 0 | u16 | magic: 18458 (16 channels) or 29569 (32 channels, `SERVO_32_ENABLE 1`) |
//! | 2 | u16 | frame_rate: physics steps per second ArduPilot wants (`SIM_RATE_HZ`) |
//! | 4 | u32 | frame_count: +1 per reply ArduPilot accepted; 0 again after a restart |
//! | 8 | u16 × 16 or × 32 | pwm: servo outputs 1…n, µs |

use std::fmt;

/// Magic of the 16-channel packet.
pub const MAGIC_16: u16 = 18458;
/// Magic of the 32-channel packet (ArduPilot built with `SERVO_32_ENABLE 1`).
pub const MAGIC_32: u16 = 29569;
/// Bytes before the PWM values: magic, frame rate, frame count.
pub const HEADER_LEN: usize = 8;
/// Bytes of the 16-channel packet.
pub const LEN_16: usize = HEADER_LEN + 2 * 16;
/// Bytes of the 32-channel packet.
pub const LEN_32: usize = HEADER_LEN + 2 * 32;

/// One decoded servo packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServoPacket {
    /// Physics steps per second ArduPilot wants (`SIM_RATE_HZ`), Hz; never 0.
    pub frame_rate_hz: u16,
    /// +1 per reply ArduPilot accepted; 0 again after a restart.
    pub frame_count: u32,
    /// Servo outputs 1…16 or 1…32 (index 0 is servo 1), µs.
    pub pwm: Vec<u16>,
}

/// Why a datagram is not a servo packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PacketError {
    /// Shorter than the header, so not even the magic can be read.
    TooShort {
        /// Bytes received.
        len: usize,
    },
    /// The magic is neither [`MAGIC_16`] nor [`MAGIC_32`]: not ArduPilot's servo packet.
    WrongMagic {
        /// The magic received.
        magic: u16,
        /// Bytes received.
        len: usize,
    },
    /// The magic names a packet of `expected` bytes.
    WrongLength {
        /// The magic received.
        magic: u16,
        /// Bytes of the packet that magic names ([`LEN_16`] or [`LEN_32`]).
        expected: usize,
        /// Bytes received.
        len: usize,
    },
    /// A frame rate of 0 Hz gives no time step.
    ZeroFrameRate {
        /// The packet's frame count.
        frame_count: u32,
    },
}

impl fmt::Display for PacketError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PacketError::TooShort { len } => {
                write!(
                    f,
                    "{len}-byte datagram is shorter than a servo packet ({LEN_16} or {LEN_32} bytes)"
                )
            }
            PacketError::WrongMagic { magic, len } => write!(
                f,
                "{len}-byte datagram with magic {magic}, not {MAGIC_16} (16 channels) or {MAGIC_32} (32 channels): \
                 not ArduPilot's JSON servo packet"
            ),
            PacketError::WrongLength { magic, expected, len } => {
                write!(
                    f,
                    "{len}-byte datagram with magic {magic}: that packet has {expected} bytes"
                )
            }
            PacketError::ZeroFrameRate { frame_count } => {
                write!(
                    f,
                    "servo packet (frame_count {frame_count}) with frame_rate 0 Hz: no time step to take"
                )
            }
        }
    }
}

impl std::error::Error for PacketError {}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

/// Decodes a datagram; never panics, whatever the bytes.
pub fn parse(bytes: &[u8]) -> Result<ServoPacket, PacketError> {
    if bytes.len() < HEADER_LEN {
        return Err(PacketError::TooShort { len: bytes.len() });
    }
    let magic = u16_at(bytes, 0);
    let channels = match magic {
        MAGIC_16 => 16,
        MAGIC_32 => 32,
        _ => {
            return Err(PacketError::WrongMagic {
                magic,
                len: bytes.len(),
            })
        }
    };
    let expected = HEADER_LEN + 2 * channels;
    if bytes.len() != expected {
        return Err(PacketError::WrongLength {
            magic,
            expected,
            len: bytes.len(),
        });
    }
    let frame_rate_hz = u16_at(bytes, 2);
    let frame_count = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
    if frame_rate_hz == 0 {
        return Err(PacketError::ZeroFrameRate { frame_count });
    }
    let pwm = (0..channels).map(|i| u16_at(bytes, HEADER_LEN + 2 * i)).collect();
    Ok(ServoPacket {
        frame_rate_hz,
        frame_count,
        pwm,
    })
}

impl ServoPacket {
    /// The packet's bytes (16 channels if `pwm` has at most 16, else 32; missing outputs 0), as
    /// ArduPilot sends them; for clients and tools.
    pub fn encode(&self) -> Vec<u8> {
        let (magic, channels) = if self.pwm.len() <= 16 {
            (MAGIC_16, 16)
        } else {
            (MAGIC_32, 32)
        };
        let mut out = Vec::with_capacity(HEADER_LEN + 2 * channels);
        out.extend_from_slice(&magic.to_le_bytes());
        out.extend_from_slice(&self.frame_rate_hz.to_le_bytes());
        out.extend_from_slice(&self.frame_count.to_le_bytes());
        for i in 0..channels {
            out.extend_from_slice(&self.pwm.get(i).copied().unwrap_or(0).to_le_bytes());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_rejections() {
        let p = ServoPacket {
            frame_rate_hz: 1000,
            frame_count: 7,
            pwm: vec![1100, 1200, 1300, 1400],
        };
        let b = p.encode();
        assert_eq!(b.len(), LEN_16);
        assert_eq!(&b[..8], &[0x1a, 0x48, 0xe8, 0x03, 7, 0, 0, 0]);
        let q = parse(&b).unwrap();
        assert_eq!(q.pwm.len(), 16);
        assert_eq!(&q.pwm[..4], &p.pwm[..]);
        assert_eq!(q.frame_count, 7);
        let wide = ServoPacket {
            pwm: vec![1500; 20],
            ..p.clone()
        }
        .encode();
        assert_eq!(wide.len(), LEN_32);
        assert_eq!(parse(&wide).unwrap().pwm.len(), 32);
        assert_eq!(parse(&b[..5]), Err(PacketError::TooShort { len: 5 }));
        assert!(matches!(
            parse(&b[..39]),
            Err(PacketError::WrongLength {
                expected: 40,
                len: 39,
                ..
            })
        ));
        let mut bad = b.clone();
        bad[0] = 0;
        assert!(matches!(parse(&bad), Err(PacketError::WrongMagic { .. })));
        let mut zero = b;
        zero[2] = 0;
        zero[3] = 0;
        assert_eq!(parse(&zero), Err(PacketError::ZeroFrameRate { frame_count: 7 }));
        for len in 0..100 {
            let _ = parse(&vec![0x1a; len]);
        }
    }
}
