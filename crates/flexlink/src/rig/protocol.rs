//! The rig protocol, version 2 (`docs/rig-protocol.md`): UDP datagrams of little-endian
//! IEEE-754 doubles, so that Simulink's UDP blocks, QUARC streams, LabVIEW or a
//! microcontroller speak it without a library.
//!
//! - measurement, rig → controller: `[seq, t_s, y_1, ..., y_m]`; a negative `seq` says the
//!   rig has ended the experiment;
//! - command, controller → rig: `[seq, u, u_nom, u_ism, s, status]`, `seq` echoed,
//!   `status` 0 running, 1 stopping, 2 stopped.
//!
//! A datagram of the wrong length, with a non-finite value, a `seq` that is not a whole
//! number, or one older than the last accepted, is rejected and counted: it never
//! reaches the controller; the last accepted one sent again is a repeat, counted apart. Decoding and encoding allocate nothing (the real-time loop
//! calls them every sample).

use crate::control::Command;

/// The protocol's version (`docs/rig-protocol.md` says what each changed).
pub const PROTOCOL_VERSION: u32 = 2;

/// Doubles in a command packet.
pub const COMMAND_DOUBLES: usize = 6;

/// Bytes of a command packet.
pub const COMMAND_BYTES: usize = 8 * COMMAND_DOUBLES;

/// Most measurement channels a packet may carry (a full state of the largest model has
/// 12 entries; a rig's channels are a handful).
pub const MAX_CHANNELS: usize = 64;

/// Largest sequence number: doubles hold whole numbers exactly up to 2^53.
pub const MAX_SEQ: f64 = 9_007_199_254_740_992.0;

/// What the controller tells the rig with each command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The loop runs.
    Running = 0,
    /// The safe stop is under way (the command ramps down).
    Stopping = 1,
    /// Stopped: the command is the safe one, and stays so.
    Stopped = 2,
}

/// An accepted measurement packet (its channels were written where the caller asked).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measurement {
    /// A sample: its sequence number and the rig's time stamp (s).
    Sample {
        /// The rig's sequence number.
        seq: u64,
        /// The rig's clock (s).
        t_s: f64,
    },
    /// The sample just accepted, sent again (the rig's copy of its answer was lost):
    /// answered with the same command, not a second step, and counted as `repeated`.
    Repeat {
        /// Its sequence number.
        seq: u64,
    },
    /// The rig has ended the experiment with this negative `seq` (echoed in the answer).
    End {
        /// The rig's `seq`.
        seq: f64,
    },
}

/// Why a datagram was not accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// Not `8 (2 + m)` bytes for the `m` channels agreed on.
    WrongLength,
    /// A NaN or infinite value, or a `seq` that is not a whole number below 2^53.
    NonFinite,
    /// A `seq` older than the last accepted one (a replay or a reordering).
    Stale,
}

/// Counts of rejected datagrams, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Rejections {
    /// Wrong length.
    pub wrong_length: u64,
    /// Non-finite values or a malformed `seq`.
    pub non_finite: u64,
    /// Sequence numbers older than the last.
    pub stale: u64,
}

impl Rejections {
    /// All of them.
    pub fn total(&self) -> u64 {
        self.wrong_length + self.non_finite + self.stale
    }
}

/// Decodes measurement packets of `channels` channels, keeping the last sequence number
/// and the counts of rejections.
#[derive(Debug, Clone)]
pub struct MeasurementDecoder {
    channels: usize,
    last_seq: Option<u64>,
    /// What was rejected so far.
    pub rejected: Rejections,
    /// Repeats of the last accepted sample (not rejections: the protocol asks for them).
    pub repeated: u64,
}

impl MeasurementDecoder {
    /// A decoder for `channels` channels (1 to [`MAX_CHANNELS`]), `None` otherwise.
    pub fn new(channels: usize) -> Option<Self> {
        (1..=MAX_CHANNELS)
            .contains(&channels)
            .then_some(MeasurementDecoder {
                channels,
                last_seq: None,
                rejected: Rejections::default(),
                repeated: 0,
            })
    }

    /// The packet's length in bytes.
    pub fn packet_bytes(&self) -> usize {
        8 * (2 + self.channels)
    }

    /// Decode `datagram`, writing its channels into `y` (of `channels` entries) when it
    /// is a sample; a rejection is counted and leaves `y` untouched.
    pub fn decode(&mut self, datagram: &[u8], y: &mut [f64]) -> Result<Measurement, Rejection> {
        let outcome = self.check(datagram, y);
        if let Err(r) = outcome {
            let count = match r {
                Rejection::WrongLength => &mut self.rejected.wrong_length,
                Rejection::NonFinite => &mut self.rejected.non_finite,
                Rejection::Stale => &mut self.rejected.stale,
            };
            *count += 1;
        }
        if let Ok(Measurement::Repeat { .. }) = outcome {
            self.repeated += 1;
        }
        outcome
    }

    fn check(&mut self, datagram: &[u8], y: &mut [f64]) -> Result<Measurement, Rejection> {
        if datagram.len() != self.packet_bytes() || y.len() != self.channels {
            return Err(Rejection::WrongLength);
        }
        let double = |i| double_at(datagram, i);
        let seq = double(0);
        if seq.is_finite() && seq < 0.0 {
            return Ok(Measurement::End { seq });
        }
        let seq = whole_seq(seq).ok_or(Rejection::NonFinite)?;
        let t_s = double(1);
        if !t_s.is_finite() || (0..self.channels).any(|i| !double(2 + i).is_finite()) {
            return Err(Rejection::NonFinite);
        }
        match self.last_seq {
            Some(last) if seq == last => return Ok(Measurement::Repeat { seq }),
            Some(last) if seq < last => return Err(Rejection::Stale),
            _ => {}
        }
        self.last_seq = Some(seq);
        for (i, v) in y.iter_mut().enumerate() {
            *v = double(2 + i);
        }
        Ok(Measurement::Sample { seq, t_s })
    }
}

/// The measurement packet `[seq, t_s, y..]` (what a rig, or the emulator, sends).
pub fn encode_measurement(seq: f64, t_s: f64, y: &[f64], out: &mut [u8]) -> Option<usize> {
    let n = 8 * (2 + y.len());
    let out = out.get_mut(..n)?;
    for (i, v) in [seq, t_s].iter().chain(y).enumerate() {
        out[8 * i..8 * i + 8].copy_from_slice(&v.to_le_bytes());
    }
    Some(n)
}

/// The command packet `[seq, u, u_nom, u_ism, s, status]` answering sample `seq`, with
/// `u = u_nom + u_ism`.
pub fn encode_command(seq: u64, command: &Command, status: Status) -> [u8; COMMAND_BYTES] {
    encode_applied(seq, command.torque(), command, status)
}

/// The command packet with the input `u` to apply (a safety layer's clipped or ramped
/// value) beside the controller's parts.
pub fn encode_applied(seq: u64, u: f64, command: &Command, status: Status) -> [u8; COMMAND_BYTES] {
    let values = [
        seq as f64,
        u,
        command.u_nom,
        command.u_ism,
        command.s,
        status as u8 as f64,
    ];
    let mut out = [0u8; COMMAND_BYTES];
    for (i, v) in values.iter().enumerate() {
        out[8 * i..8 * i + 8].copy_from_slice(&v.to_le_bytes());
    }
    out
}

/// The answer to the rig's end packet: its own negative `seq` echoed, a zero command,
/// status stopped.
pub fn encode_end_answer(seq: f64) -> [u8; COMMAND_BYTES] {
    let mut out = encode_command(0, &Command::default(), Status::Stopped);
    out[..8].copy_from_slice(&seq.to_le_bytes());
    out
}

/// A command packet read back: `(seq, u, u_nom, u_ism, s, status)` (the rig's side).
/// The answer to an end packet (a negative `seq`, status stopped) reads as seq 0.
pub fn decode_command(datagram: &[u8]) -> Option<(u64, [f64; 4], Status)> {
    if datagram.len() != COMMAND_BYTES {
        return None;
    }
    let d = |i| double_at(datagram, i);
    let seq = match d(0) {
        s if s.is_finite() && s < 0.0 && d(5) == 2.0 => 0,
        s => whole_seq(s)?,
    };
    let status = match d(5) {
        0.0 => Status::Running,
        1.0 => Status::Stopping,
        2.0 => Status::Stopped,
        _ => return None,
    };
    let values = [d(1), d(2), d(3), d(4)];
    values
        .iter()
        .all(|v| v.is_finite())
        .then_some((seq, values, status))
}

/// Double `i` of a datagram (little-endian); the caller checked the length.
fn double_at(datagram: &[u8], i: usize) -> f64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&datagram[8 * i..8 * i + 8]);
    f64::from_le_bytes(b)
}

/// A sequence number: a whole number in `[0, 2^53)`.
fn whole_seq(v: f64) -> Option<u64> {
    (v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < MAX_SEQ).then_some(v as u64)
}
