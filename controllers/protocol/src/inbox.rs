//! What a process accepts: packets of its run, from robots that exist, with sane times,
//! each once. Everything else is counted and dropped, never acted on.

use super::codec::{DecodeError, decode};
use super::message::{Kind, LAB, Packet};
use std::collections::BTreeMap;

/// What an [`Inbox`] accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InboxLimits {
    /// The run id (packets of any other run are dropped).
    pub run: u32,
    /// Robots in the run: senders and receivers are `0..robots` (or [`LAB`]).
    pub robots: u16,
    /// Older than this (s of run time) is stale: a pose minutes old steers nothing.
    pub max_age_s: f64,
    /// Further ahead of the receiver's clock than this (s) is from the future: clocks
    /// disagree by more than the lab tolerates.
    pub max_ahead_s: f64,
}

/// Packets dropped, by reason, and those accepted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct DropCounts {
    /// Accepted.
    pub accepted: u64,
    /// Not a packet of this protocol: short, bad magic, unknown kind, wrong length,
    /// not-finite numbers, undefined codes.
    pub malformed: u64,
    /// Another protocol version.
    pub wrong_version: u64,
    /// Another run's id.
    pub other_run: u64,
    /// From or to a robot the run does not have.
    pub unknown_robot: u64,
    /// Older than the limit.
    pub stale: u64,
    /// Ahead of the receiver's clock by more than the limit.
    pub future: u64,
    /// Seen already (same sender, kind and sequence number), or too far behind to tell.
    pub duplicate: u64,
}

impl DropCounts {
    /// All packets dropped.
    pub fn dropped(&self) -> u64 {
        self.malformed
            + self.wrong_version
            + self.other_run
            + self.unknown_robot
            + self.stale
            + self.future
            + self.duplicate
    }
}

/// How many sequence numbers behind the newest are still told apart from duplicates.
const WINDOW: u32 = 64;

/// The newest sequence number of one sender and kind, and which of the 64 before it came.
#[derive(Clone, Copy, Debug)]
struct SeqWindow {
    newest: u32,
    seen: u64,
}

impl SeqWindow {
    /// Notes `seq`; false when it came before or is too old to tell.
    fn admit(&mut self, seq: u32) -> bool {
        if seq > self.newest {
            let shift = seq - self.newest;
            self.seen = if shift >= WINDOW { 0 } else { self.seen << shift };
            self.seen |= 1;
            self.newest = seq;
            return true;
        }
        let behind = self.newest - seq;
        if behind >= WINDOW || self.seen & (1 << behind) != 0 {
            return false;
        }
        self.seen |= 1 << behind;
        true
    }
}

/// The filter in front of a process's socket.
#[derive(Clone, Debug)]
pub struct Inbox {
    limits: InboxLimits,
    /// Counts so far.
    pub counts: DropCounts,
    /// One window per (sender, kind): at most (robots + 1) x 5 entries.
    windows: BTreeMap<(u16, Kind), SeqWindow>,
}

impl Inbox {
    /// An inbox for `limits`.
    pub fn new(limits: InboxLimits) -> Self {
        Self {
            limits,
            counts: DropCounts::default(),
            windows: BTreeMap::new(),
        }
    }

    /// The packet in `bytes` if it may be acted on at run time `now` (s); otherwise it is
    /// counted under its reason and `None` comes back. A start, stop or reset is not held
    /// to the clock (a process that has not started has no run time yet).
    pub fn accept(&mut self, bytes: &[u8], now: f64) -> Option<Packet> {
        let c = &mut self.counts;
        let packet = match decode(bytes) {
            Ok(p) => p,
            Err(DecodeError::Version(_)) => {
                c.wrong_version += 1;
                return None;
            }
            Err(_) => {
                c.malformed += 1;
                return None;
            }
        };
        let h = *packet.header();
        let known = |r: u16| r < self.limits.robots;
        if h.run != self.limits.run {
            c.other_run += 1;
            return None;
        }
        let to_known = match &packet {
            Packet::CameraPose(_, p) => known(p.robot),
            _ => true,
        };
        if !(known(h.sender) || h.sender == LAB) || !to_known {
            c.unknown_robot += 1;
            return None;
        }
        if packet.kind() != Kind::RunControl {
            let t = packet.time();
            if t > now + self.limits.max_ahead_s {
                c.future += 1;
                return None;
            }
            if t < now - self.limits.max_age_s {
                c.stale += 1;
                return None;
            }
        }
        let window = self
            .windows
            .entry((h.sender, packet.kind()))
            .or_insert(SeqWindow { newest: h.seq, seen: 0 });
        if !window.admit(h.seq) {
            c.duplicate += 1;
            return None;
        }
        c.accepted += 1;
        Some(packet)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::encode;
    use crate::codec::tests::one_of_each;
    use crate::message::{CameraPose, Header};

    const LIMITS: InboxLimits = InboxLimits {
        run: 0x0102_0304,
        robots: 4,
        max_age_s: 5.0,
        max_ahead_s: 0.5,
    };

    fn pose(run: u32, sender: u16, seq: u32, robot: u16, exposed_at: f64) -> Vec<u8> {
        encode(&Packet::CameraPose(
            Header { run, sender, seq },
            CameraPose {
                robot,
                frame: seq,
                exposed_at,
                x: 0.0,
                y: 0.0,
                psi: 0.0,
                sent_at: exposed_at,
            },
        ))
    }

    #[test]
    fn the_run_s_packets_are_accepted_and_everything_else_is_counted_by_reason() {
        let mut inbox = Inbox::new(LIMITS);
        for p in one_of_each() {
            assert_eq!(inbox.accept(&encode(&p), 1.0), Some(p), "{:?}", p.kind());
        }
        let run = LIMITS.run;
        assert_eq!(inbox.accept(&pose(run + 1, LAB, 1, 0, 1.0), 1.0), None);
        assert_eq!(inbox.accept(&pose(run, 9, 1, 0, 1.0), 1.0), None, "sender 9 of 4");
        assert_eq!(inbox.accept(&pose(run, LAB, 2, 4, 1.0), 1.0), None, "to robot 4 of 4");
        assert_eq!(inbox.accept(&pose(run, LAB, 3, 0, 1.6), 1.0), None, "0.6 s ahead");
        assert_eq!(inbox.accept(&pose(run, LAB, 4, 0, -4.5), 1.0), None, "5.5 s old");
        let mut old = pose(run, LAB, 5, 0, 1.0);
        old[2] = 0;
        assert_eq!(inbox.accept(&old, 1.0), None);
        assert_eq!(inbox.accept(b"hello", 1.0), None);
        assert_eq!(
            inbox.counts,
            DropCounts {
                accepted: 5,
                malformed: 1,
                wrong_version: 1,
                other_run: 1,
                unknown_robot: 2,
                stale: 1,
                future: 1,
                duplicate: 0,
            }
        );
        assert_eq!(inbox.counts.dropped(), 7);
    }

    #[test]
    fn a_duplicate_is_dropped_and_a_reordered_packet_is_not() {
        let mut inbox = Inbox::new(LIMITS);
        let run = LIMITS.run;
        for seq in [10, 12, 11, 12, 10, 13] {
            inbox.accept(&pose(run, LAB, seq, 1, 1.0), 1.0);
        }
        assert_eq!((inbox.counts.accepted, inbox.counts.duplicate), (4, 2));
        // Another sender's or kind's numbers are their own.
        assert!(inbox.accept(&pose(run, 0, 10, 1, 1.0), 1.0).is_some());
        // Too far behind the newest to tell: dropped as a duplicate.
        inbox.accept(&pose(run, LAB, 1000, 1, 1.0), 1.0);
        assert_eq!(inbox.accept(&pose(run, LAB, 900, 1, 1.0), 1.0), None);
    }

    #[test]
    fn a_flood_of_malformed_packets_leaves_no_state_behind() {
        let mut inbox = Inbox::new(LIMITS);
        let mut junk = pose(LIMITS.run, LAB, 1, 0, 1.0);
        for k in 0..100_000u32 {
            junk[3] = (k % 200) as u8 + 6; // kinds that do not exist
            junk[4..8].copy_from_slice(&k.to_le_bytes());
            assert_eq!(inbox.accept(&junk, 1.0), None);
        }
        assert_eq!(inbox.counts.malformed, 100_000);
        assert!(inbox.windows.is_empty());
        // Senders are checked before a window is kept: at most (robots + 1) x kinds.
        for sender in 0..=u16::MAX {
            inbox.accept(&pose(LIMITS.run, sender, 1, 0, 1.0), 1.0);
        }
        assert_eq!(inbox.windows.len(), 5);
    }
}
