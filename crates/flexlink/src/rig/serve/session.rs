//! The peer a served rig talks to: who it is (the first sender, or the one named),
//! what it was last sent, its sequence (gaps counted as lost), its silence (the
//! watchdog), and the log's clock origin.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use super::super::protocol::{COMMAND_BYTES, encode_command, encode_end_answer};
use super::ServeConfig;
use super::stop::StopReason;
use crate::control::Command;
use crate::sim::interrupt;

/// One serving's peer and what it has seen of it.
pub(super) struct Session {
    peer: Option<SocketAddr>,
    /// Datagrams from anyone else.
    pub(super) foreign: u64,
    /// Samples missing from the peer's sequence.
    pub(super) lost: u64,
    last_seq: Option<u64>,
    last_valid: Option<Instant>,
    /// The log's time origin: the first valid sample's arrival.
    origin: Option<Instant>,
    last_answer: Option<[u8; COMMAND_BYTES]>,
    /// The end packet's seq, when the rig ended the experiment.
    pub(super) end_seq: Option<f64>,
    start: Instant,
    watchdog: Duration,
    first_packet: Option<Duration>,
}

impl Session {
    /// A session waiting for its first sample, from `cfg.peer` only when it is named.
    pub(super) fn new(cfg: &ServeConfig, watchdog: Duration) -> Session {
        Session {
            peer: cfg.peer,
            foreign: 0,
            lost: 0,
            last_seq: None,
            last_valid: None,
            origin: None,
            last_answer: None,
            end_seq: None,
            start: Instant::now(),
            watchdog,
            first_packet: cfg.first_packet,
        }
    }

    /// Why the loop must stop before it waits again, if it must: an interrupt, a rig
    /// gone silent (the watchdog), or one that never came.
    pub(super) fn expired(&self) -> Option<StopReason> {
        if interrupt::requested() {
            return Some(StopReason::Interrupted);
        }
        if self.last_valid.is_some_and(|t| t.elapsed() > self.watchdog) {
            return Some(StopReason::Watchdog);
        }
        if self.last_valid.is_none() && self.first_packet.is_some_and(|d| self.start.elapsed() > d)
        {
            return Some(StopReason::NoRig);
        }
        None
    }

    /// Whether a datagram from `from` is the peer's (the first sender becomes it).
    pub(super) fn accept(&mut self, from: SocketAddr) -> bool {
        match self.peer {
            Some(p) if p != from => {
                self.foreign += 1;
                false
            }
            None => {
                self.peer = Some(from);
                true
            }
            _ => true,
        }
    }

    /// A valid sample `seq` arrived at `arrived`: the watchdog fed, gaps counted; its
    /// arrival in ns from the first sample's.
    pub(super) fn arrived(&mut self, seq: u64, arrived: Instant) -> u64 {
        self.last_valid = Some(arrived);
        let origin = *self.origin.get_or_insert(arrived);
        if let Some(last) = self.last_seq {
            self.lost += seq.saturating_sub(last + 1);
        }
        self.last_seq = Some(seq);
        ns(origin, arrived)
    }

    /// Now, in ns from the first sample's arrival.
    pub(super) fn now_ns(&self) -> u64 {
        self.origin.map_or(0, |o| ns(o, Instant::now()))
    }

    /// Send `packet` as the answer to the current sample, kept for a repeat.
    pub(super) fn answer(
        &mut self,
        socket: &UdpSocket,
        to: SocketAddr,
        packet: [u8; COMMAND_BYTES],
    ) -> std::io::Result<usize> {
        self.last_answer = Some(packet);
        socket.send_to(&packet, to)
    }

    /// The rig asks again for the sample just answered (its copy of the answer was
    /// lost): the same answer, not a second step.
    pub(super) fn resend(&self, socket: &UdpSocket, to: SocketAddr) {
        if let Some(p) = &self.last_answer {
            let _ = socket.send_to(p, to);
        }
    }

    /// Say "stopped" to the peer, with the safe (zero) command: the end packet's answer
    /// echoes its own seq, any other stop the last sample's.
    pub(super) fn say_stopped(&self, socket: &UdpSocket) {
        if let Some(p) = self.peer {
            let packet = match self.end_seq {
                Some(seq) => encode_end_answer(seq),
                None => encode_command(
                    self.last_seq.unwrap_or(0),
                    &Command::default(),
                    super::super::protocol::Status::Stopped,
                ),
            };
            let _ = socket.send_to(&packet, p);
        }
    }
}

fn ns(origin: Instant, at: Instant) -> u64 {
    at.saturating_duration_since(origin).as_nanos() as u64
}
