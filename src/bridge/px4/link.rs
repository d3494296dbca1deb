//! MAVLink 2 over PX4's TCP connection, framed and parsed by the `mavlink` crate (common
//! dialect). Reads are incremental: a read that times out keeps its partial frame for the next
//! call, so the server can poll its clock and stop flag between bytes.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use mavlink::dialects::common::MavMessage;
use mavlink::error::MessageReadError;
use mavlink::{MavHeader, MavlinkReader};

/// Component id the bridge sends as (MAV_COMP_ID_SIM does not exist; Gazebo's plugin and
/// jMAVSim use a plain id too). PX4's `simulator_mavlink` reads any sender.
pub const BRIDGE_COMPONENT_ID: u8 = 51;

/// More bytes than one MAVLink 2 frame (280 with a signature) without a message: not MAVLink.
pub const NOT_MAVLINK_AFTER_BYTES: u64 = 512;

/// The stream with a count of the bytes read through it.
#[derive(Debug)]
pub struct Counted {
    stream: TcpStream,
    bytes: u64,
    first: Vec<u8>,
}

impl Read for Counted {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.stream.read(buf)?;
        self.bytes += n as u64;
        if self.first.len() < 16 {
            let take = (16 - self.first.len()).min(n);
            self.first.extend_from_slice(&buf[..take]);
        }
        Ok(n)
    }
}

/// What one receive call found.
#[derive(Debug)]
pub enum Received {
    /// A decoded message and the header it came with.
    Message(MavHeader, Box<MavMessage>),
    /// Nothing complete arrived within the poll time.
    Idle,
    /// The peer closed the connection (or it was reset).
    Closed(String),
    /// A CRC-valid frame that the common dialect cannot decode (unknown id, bad enum value).
    Undecodable(String),
}

/// The MAVLink connection to one PX4 instance: incremental reader, writer, sequence numbers.
pub struct Link {
    reader: MavlinkReader<Counted>,
    writer: TcpStream,
    peer: SocketAddr,
    header: MavHeader,
    /// Messages decoded so far.
    pub messages: u64,
    out: Vec<u8>,
    /// The socket's current read mode (None: non-blocking), to skip needless system calls.
    mode: Option<Option<Duration>>,
}

fn is_idle(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut | std::io::ErrorKind::Interrupted
    )
}

impl Link {
    /// Wraps an accepted connection; the bridge sends as `system_id`.
    pub fn new(stream: TcpStream, system_id: u8) -> std::io::Result<Link> {
        stream.set_nodelay(true)?;
        let peer = stream.peer_addr()?;
        let writer = stream.try_clone()?;
        Ok(Link {
            reader: MavlinkReader::new(Counted {
                stream,
                bytes: 0,
                first: Vec::new(),
            }),
            writer,
            peer,
            header: MavHeader {
                system_id: system_id as u32,
                component_id: BRIDGE_COMPONENT_ID,
                sequence: 0,
            },
            messages: 0,
            out: Vec::with_capacity(512),
            mode: None,
        })
    }

    /// PX4's address (the remote end of the connection).
    pub fn peer(&self) -> SocketAddr {
        self.peer
    }

    /// Bytes received so far.
    pub fn bytes_in(&self) -> u64 {
        self.reader.get_ref().bytes
    }

    /// The first bytes received (for messages about a peer that is not MAVLink).
    pub fn first_bytes(&self) -> &[u8] {
        &self.reader.get_ref().first
    }

    /// True when the peer has sent more than a frame's worth of bytes and none was MAVLink.
    pub fn looks_like_not_mavlink(&self) -> bool {
        self.messages == 0 && self.bytes_in() >= NOT_MAVLINK_AFTER_BYTES
    }

    /// Waits at most `poll` for the next message (`None`: only what has already arrived).
    pub fn recv(&mut self, poll: Option<Duration>) -> Received {
        if self.mode != Some(poll) {
            let s = &self.reader.get_ref().stream;
            let set = match poll {
                Some(d) => s.set_nonblocking(false).and_then(|()| s.set_read_timeout(Some(d))),
                None => s.set_nonblocking(true),
            };
            if let Err(e) = set {
                return Received::Closed(e.to_string());
            }
            self.mode = Some(poll);
        }
        match self.reader.read_any_message::<MavMessage>() {
            Ok((h, m)) => {
                self.messages += 1;
                Received::Message(h, Box::new(m))
            }
            Err(MessageReadError::Io(e)) if is_idle(&e) => Received::Idle,
            Err(MessageReadError::Io(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                Received::Closed("closed the connection".into())
            }
            // Closing with unread data resets the connection instead of ending it.
            Err(MessageReadError::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::ConnectionReset
                        | std::io::ErrorKind::ConnectionAborted
                        | std::io::ErrorKind::BrokenPipe
                ) =>
            {
                Received::Closed("closed the connection (reset)".into())
            }
            Err(MessageReadError::Io(e)) => Received::Closed(format!("lost the connection: {e}")),
            Err(MessageReadError::Parse(e)) => Received::Undecodable(e.to_string()),
        }
    }

    /// Queues a message for the next [`Link::flush`].
    pub fn queue(&mut self, msg: &MavMessage) {
        // Writing into a Vec cannot fail.
        let _ = mavlink::write_v2_msg(&mut self.out, self.header, msg);
        self.header.sequence = self.header.sequence.wrapping_add(1);
    }

    /// Sends the queued messages in one write.
    pub fn flush(&mut self) -> std::io::Result<()> {
        let r = self.writer.write_all(&self.out);
        self.out.clear();
        r
    }

    /// Closes both directions (the peer sees end of stream).
    pub fn close(&self) {
        let _ = self.writer.shutdown(std::net::Shutdown::Both);
    }
}
