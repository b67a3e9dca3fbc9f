//! What a process accepts: packets of this lab (their tag checked first), of its run,
//! from robots that exist and the addresses named for them, with values a robot can take
//! and sane times, each once. Everything else is counted and dropped, never acted on.

use super::codec::{DecodeError, decode};
use super::lab_key::LabKey;
use super::message::{Kind, LAB, Packet};
use super::seq_window::{Admission, SeqWindow};
use super::value_ranges::ValueRanges;
use std::collections::BTreeMap;
use std::net::{IpAddr, SocketAddr};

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
    /// The values a robot can take.
    pub ranges: ValueRanges,
}

/// Where a sender's packets may come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// This address and port exactly (a process that sends from the socket it listens on).
    Socket(SocketAddr),
    /// Any port of this host (a body's link, which sends from a port of its own).
    Host(IpAddr),
}

impl Origin {
    fn admits(&self, from: SocketAddr) -> bool {
        match *self {
            Self::Socket(a) => a == from,
            Self::Host(ip) => ip == from.ip(),
        }
    }
}

/// Packets of `sender` (of `kinds`, or of every kind when empty) come from one of `from`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SourceRule {
    /// The sender: a robot (from 0) or [`LAB`].
    pub sender: u16,
    /// The kinds it covers (empty: all).
    pub kinds: Vec<Kind>,
    /// Where they may come from.
    pub from: Vec<Origin>,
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
    /// Its tag is not the lab key's: a stranger, another lab, or changed on the way.
    pub unauthenticated: u64,
    /// Another run's id.
    pub other_run: u64,
    /// From or to a robot the run does not have.
    pub unknown_robot: u64,
    /// From an address other than the one named for its sender.
    pub wrong_address: u64,
    /// A value no robot of this lab can take: off the arena, faster than its wheels,
    /// after the run's longest time.
    pub out_of_range: u64,
    /// Older than the limit.
    pub stale: u64,
    /// Ahead of the receiver's clock by more than the limit.
    pub future: u64,
    /// Seen already (same sender, kind, epoch and sequence number), or too far behind
    /// to tell.
    pub duplicate: u64,
    /// Of an epoch before its sender's current one: a replay, or a packet of a process
    /// or an episode that has ended.
    pub old_epoch: u64,
}

impl DropCounts {
    /// All packets dropped.
    pub fn dropped(&self) -> u64 {
        self.malformed
            + self.wrong_version
            + self.unauthenticated
            + self.other_run
            + self.unknown_robot
            + self.wrong_address
            + self.out_of_range
            + self.stale
            + self.future
            + self.duplicate
            + self.old_epoch
    }
}

/// The filter in front of a process's socket.
#[derive(Clone, Debug)]
pub struct Inbox {
    limits: InboxLimits,
    key: LabKey,
    sources: Vec<SourceRule>,
    /// Counts so far.
    pub counts: DropCounts,
    /// One window per (sender, kind): at most (robots + 1) x 5 entries.
    windows: BTreeMap<(u16, Kind), SeqWindow>,
    /// The last packet of this run that was authentic but refused for its numbers.
    refused: Option<(u16, Kind)>,
}

impl Inbox {
    /// An inbox for `limits` of the lab whose key is `key`, any sender from anywhere.
    pub fn new(limits: InboxLimits, key: LabKey) -> Self {
        Self {
            limits,
            key,
            sources: Vec::new(),
            counts: DropCounts::default(),
            windows: BTreeMap::new(),
            refused: None,
        }
    }

    /// The sender and kind of the last packet of this run that carried the lab's tag but
    /// numbers no robot can take (not finite, or out of range), once: a world in
    /// lockstep takes it as that robot's answer, refused, and steps on.
    pub fn take_refused(&mut self) -> Option<(u16, Kind)> {
        self.refused.take()
    }

    /// The same inbox taking each sender's packets only from where `rules` say.
    pub fn with_sources(mut self, rules: Vec<SourceRule>) -> Self {
        self.sources = rules;
        self
    }

    /// A new episode: every robot's current epoch ends, so that what a robot sent in the
    /// last one (and arrives late) is dropped as of an old epoch; the robots number their
    /// packets in a new epoch from their reset on. The lab's senders (an operator, a lab
    /// PC) keep theirs.
    pub fn end_robot_epochs(&mut self) {
        self.windows
            .iter_mut()
            .filter(|((sender, _), _)| *sender != LAB)
            .for_each(|(_, w)| w.end_epoch());
    }

    /// The packet in `bytes`, sent from `from`, if it may be acted on at run time `now`
    /// (s); otherwise it is counted under its reason and `None` comes back. A start, stop
    /// or reset is not held to the clock (a process that has not started has no run time
    /// yet); its `at` must still lie within the run's longest time.
    pub fn accept(&mut self, bytes: &[u8], from: SocketAddr, now: f64) -> Option<Packet> {
        let c = &mut self.counts;
        let packet = match decode(bytes, &self.key) {
            Ok(p) => p,
            Err(DecodeError::Version(_)) => {
                c.wrong_version += 1;
                return None;
            }
            Err(DecodeError::Unauthenticated) => {
                c.unauthenticated += 1;
                return None;
            }
            Err(DecodeError::NotFinite(_)) => {
                c.malformed += 1;
                // The tag was checked before the numbers: the header is the sender's.
                if let Some((kind, h)) = crate::codec::header_of(bytes)
                    && h.run == self.limits.run
                {
                    self.refused = Some((h.sender, kind));
                }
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
        let kind = packet.kind();
        let placed = self
            .sources
            .iter()
            .filter(|r| r.sender == h.sender && (r.kinds.is_empty() || r.kinds.contains(&kind)))
            .all(|r| r.from.iter().any(|o| o.admits(from)));
        if !placed {
            c.wrong_address += 1;
            return None;
        }
        if self.limits.ranges.violation(&packet).is_some() {
            c.out_of_range += 1;
            self.refused = Some((h.sender, packet.kind()));
            return None;
        }
        // Repeats and packets of an ended epoch are told as such before their clock is
        // looked at (the last episode's times run ahead of this one's).
        let window = self
            .windows
            .entry((h.sender, kind))
            .or_insert(SeqWindow::starting_at(h.epoch, h.seq));
        match window.admit(h.epoch, h.seq) {
            Admission::New => {}
            Admission::Duplicate => {
                c.duplicate += 1;
                return None;
            }
            Admission::OldEpoch => {
                c.old_epoch += 1;
                return None;
            }
        }
        if kind != Kind::RunControl {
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
        c.accepted += 1;
        Some(packet)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::tests::{one_of_each, test_key};
    use crate::codec::{HEADER_LEN, encode};
    use crate::message::{CameraPose, Header};

    const LIMITS: InboxLimits = InboxLimits {
        run: 0x0102_0304,
        robots: 4,
        max_age_s: 5.0,
        max_ahead_s: 0.5,
        ranges: ValueRanges::LOOSE,
    };

    fn here() -> SocketAddr {
        "127.0.0.1:9".parse().unwrap()
    }

    fn pose(run: u32, sender: u16, seq: u32, robot: u16, exposed_at: f64) -> Vec<u8> {
        encode(
            &Packet::CameraPose(
                Header {
                    run,
                    sender,
                    // The golden packets' epoch.
                    epoch: 0x6500_0000,
                    seq,
                },
                CameraPose {
                    robot,
                    frame: seq,
                    exposed_at,
                    x: 0.0,
                    y: 0.0,
                    psi: 0.0,
                    sent_at: exposed_at,
                },
            ),
            &test_key(),
        )
    }

    #[test]
    fn the_run_s_packets_are_accepted_and_everything_else_is_counted_by_reason() {
        let mut inbox = Inbox::new(LIMITS, test_key());
        for p in one_of_each() {
            assert_eq!(
                inbox.accept(&encode(&p, &test_key()), here(), 1.0),
                Some(p),
                "{:?}",
                p.kind()
            );
        }
        let run = LIMITS.run;
        let accept = |inbox: &mut Inbox, b: &[u8]| inbox.accept(b, here(), 1.0);
        assert_eq!(accept(&mut inbox, &pose(run + 1, LAB, 1, 0, 1.0)), None);
        assert_eq!(accept(&mut inbox, &pose(run, 9, 1, 0, 1.0)), None, "sender 9 of 4");
        assert_eq!(accept(&mut inbox, &pose(run, LAB, 2, 4, 1.0)), None, "to robot 4 of 4");
        assert_eq!(accept(&mut inbox, &pose(run, LAB, 3, 0, 1.6)), None, "0.6 s ahead");
        assert_eq!(inbox.accept(&pose(run, LAB, 4, 0, 1.0), here(), 6.5), None, "5.5 s old");
        let mut old = pose(run, LAB, 5, 0, 1.0);
        old[2] = 1;
        assert_eq!(accept(&mut inbox, &old), None);
        assert_eq!(accept(&mut inbox, b"hello"), None);
        let stranger = encode(
            &Packet::CameraPose(
                Header {
                    run,
                    sender: LAB,
                    epoch: 9,
                    seq: 9,
                },
                CameraPose {
                    robot: 0,
                    frame: 0,
                    exposed_at: 1.0,
                    x: 0.0,
                    y: 0.0,
                    psi: 0.0,
                    sent_at: 1.0,
                },
            ),
            &LabKey::new([1; 32]),
        );
        assert_eq!(accept(&mut inbox, &stranger), None, "another key");
        assert_eq!(
            inbox.counts,
            DropCounts {
                accepted: 5,
                malformed: 1,
                wrong_version: 1,
                unauthenticated: 1,
                other_run: 1,
                unknown_robot: 2,
                stale: 1,
                future: 1,
                ..Default::default()
            }
        );
        assert_eq!(inbox.counts.dropped(), 8);
    }

    #[test]
    fn a_duplicate_or_an_old_epoch_is_dropped_and_a_reordered_packet_is_not() {
        let mut inbox = Inbox::new(LIMITS, test_key());
        let run = LIMITS.run;
        for seq in [10, 12, 11, 12, 10, 13] {
            inbox.accept(&pose(run, LAB, seq, 1, 1.0), here(), 1.0);
        }
        assert_eq!((inbox.counts.accepted, inbox.counts.duplicate), (4, 2));
        // Another sender's or kind's numbers are their own.
        assert!(inbox.accept(&pose(run, 0, 10, 1, 1.0), here(), 1.0).is_some());
        // A packet of the sender's epoch before: dropped as such.
        let mut earlier = pose(run, LAB, 14, 1, 1.0)[..HEADER_LEN + 48].to_vec();
        earlier[12..16].copy_from_slice(&0u32.to_le_bytes());
        let earlier = crate::codec::seal(&test_key(), earlier);
        assert_eq!(inbox.accept(&earlier, here(), 1.0), None);
        assert_eq!(inbox.counts.old_epoch, 1);
    }

    #[test]
    fn every_reason_counts_as_dropped() {
        let c = DropCounts {
            accepted: 1 << 20,
            malformed: 1,
            wrong_version: 1 << 1,
            unauthenticated: 1 << 2,
            other_run: 1 << 3,
            unknown_robot: 1 << 4,
            wrong_address: 1 << 5,
            out_of_range: 1 << 6,
            stale: 1 << 7,
            future: 1 << 8,
            duplicate: 1 << 9,
            old_epoch: 1 << 10,
        };
        assert_eq!(c.dropped(), (1 << 11) - 1);
    }

    #[test]
    fn times_at_the_limits_pass_and_beyond_them_do_not() {
        let mut inbox = Inbox::new(LIMITS, test_key());
        let run = LIMITS.run;
        // At 6.5 s: 0.5 s ahead and 5 s behind are the limits themselves.
        assert!(inbox.accept(&pose(run, LAB, 1, 0, 7.0), here(), 6.5).is_some());
        assert!(inbox.accept(&pose(run, LAB, 2, 0, 1.5), here(), 6.5).is_some());
        assert!(inbox.accept(&pose(run, LAB, 3, 0, 1.4), here(), 6.5).is_none());
        assert!(inbox.accept(&pose(run, LAB, 4, 0, 7.1), here(), 6.5).is_none());
        assert_eq!((inbox.counts.stale, inbox.counts.future), (1, 1));
    }

    /// Regression: after a reset the robots' last commands, still in flight, were taken
    /// as the new episode's (or counted as from its future).
    #[test]
    fn an_ended_episode_ends_the_robots_epochs_not_the_lab_s() {
        let mut inbox = Inbox::new(LIMITS, test_key());
        let run = LIMITS.run;
        assert!(inbox.accept(&pose(run, 1, 1, 0, 1.0), here(), 1.0).is_some());
        assert!(inbox.accept(&pose(run, LAB, 1, 0, 1.0), here(), 1.0).is_some());
        inbox.end_robot_epochs();
        assert!(inbox.accept(&pose(run, 1, 2, 0, 1.0), here(), 1.0).is_none());
        assert_eq!(inbox.counts.old_epoch, 1);
        assert!(inbox.accept(&pose(run, LAB, 2, 0, 1.0), here(), 1.0).is_some());
    }

    #[test]
    fn a_sender_named_at_an_address_is_taken_from_there_only() {
        let lab: SocketAddr = "127.0.0.1:4000".parse().unwrap();
        let mut inbox = Inbox::new(LIMITS, test_key()).with_sources(vec![SourceRule {
            sender: LAB,
            kinds: vec![Kind::CameraPose],
            from: vec![Origin::Socket(lab)],
        }]);
        let run = LIMITS.run;
        assert!(inbox.accept(&pose(run, LAB, 1, 0, 1.0), lab, 1.0).is_some());
        assert!(inbox.accept(&pose(run, LAB, 2, 0, 1.0), here(), 1.0).is_none());
        assert_eq!(inbox.counts.wrong_address, 1);
        // Other senders and kinds are not bound by the rule.
        assert!(inbox.accept(&pose(run, 2, 1, 0, 1.0), here(), 1.0).is_some());
        let host = Inbox::new(LIMITS, test_key()).with_sources(vec![SourceRule {
            sender: LAB,
            kinds: vec![],
            from: vec![Origin::Host(lab.ip())],
        }]);
        let mut host = host;
        assert!(
            host.accept(&pose(run, LAB, 1, 0, 1.0), "127.0.0.1:5555".parse().unwrap(), 1.0)
                .is_some()
        );
        assert!(
            host.accept(&pose(run, LAB, 2, 0, 1.0), "10.0.0.1:4000".parse().unwrap(), 1.0)
                .is_none()
        );
    }

    #[test]
    fn a_value_off_the_floor_is_out_of_range() {
        let mut inbox = Inbox::new(LIMITS, test_key());
        let mut far = pose(LIMITS.run, LAB, 1, 0, 1.0)[..HEADER_LEN + 48].to_vec();
        far[HEADER_LEN + 16..HEADER_LEN + 24].copy_from_slice(&1e308f64.to_le_bytes());
        assert_eq!(inbox.accept(&crate::codec::seal(&test_key(), far), here(), 1.0), None);
        assert_eq!(inbox.counts.out_of_range, 1);
        // It did not advance the window: the real pose with the next number passes.
        assert!(inbox.accept(&pose(LIMITS.run, LAB, 2, 0, 1.0), here(), 1.0).is_some());
    }

    #[test]
    fn an_authentic_packet_refused_for_its_numbers_names_its_sender_once_and_a_forged_one_does_not() {
        let mut inbox = Inbox::new(LIMITS, test_key());
        let good = pose(LIMITS.run, 2, 1, 0, 1.0)[..HEADER_LEN + 48].to_vec();
        let mut nan = good.clone();
        nan[HEADER_LEN + 16..HEADER_LEN + 24].copy_from_slice(&f64::NAN.to_le_bytes());
        let mut far = good.clone();
        far[HEADER_LEN + 16..HEADER_LEN + 24].copy_from_slice(&1e308f64.to_le_bytes());
        for bad in [nan.clone(), far] {
            assert_eq!(inbox.accept(&crate::codec::seal(&test_key(), bad), here(), 1.0), None);
            assert_eq!(inbox.take_refused(), Some((2, Kind::CameraPose)));
            assert_eq!(inbox.take_refused(), None, "once");
        }
        let stranger = crate::lab_key::LabKey::new([7; 32]);
        assert_eq!(
            inbox.accept(&crate::codec::seal(&stranger, nan.clone()), here(), 1.0),
            None
        );
        let mut other_run = nan;
        other_run[4] ^= 1;
        assert_eq!(
            inbox.accept(&crate::codec::seal(&test_key(), other_run), here(), 1.0),
            None
        );
        assert_eq!(
            inbox.take_refused(),
            None,
            "a forged or another run's packet names no one"
        );
        assert_eq!(
            (
                inbox.counts.malformed,
                inbox.counts.out_of_range,
                inbox.counts.unauthenticated
            ),
            (2, 1, 1)
        );
    }

    #[test]
    fn a_flood_of_malformed_or_strangers_packets_leaves_no_state_behind() {
        let mut inbox = Inbox::new(LIMITS, test_key());
        let mut junk = pose(LIMITS.run, LAB, 1, 0, 1.0);
        for k in 0..100_000u32 {
            junk[3] = (k % 200) as u8 + 6; // kinds that do not exist, the tag now wrong
            junk[4..8].copy_from_slice(&k.to_le_bytes());
            assert_eq!(inbox.accept(&junk, here(), 1.0), None);
        }
        assert_eq!(inbox.counts.unauthenticated, 100_000);
        assert!(inbox.windows.is_empty());
        // Senders are checked before a window is kept: at most (robots + 1) x kinds.
        for sender in 0..=u16::MAX {
            inbox.accept(&pose(LIMITS.run, sender, 1, 0, 1.0), here(), 1.0);
        }
        assert_eq!(inbox.windows.len(), 5);
    }
}
