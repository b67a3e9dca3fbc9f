//! What a process sends: its packets framed with its run, its sender id and epoch, a
//! counter per kind, and the lab key's tag.

use super::codec::encode;
use super::lab_key::LabKey;
use super::message::{Header, Kind, Packet};

/// An epoch for a sender starting now: the wall clock's unix seconds, so that a process
/// started later (or the world's next episode) numbers after an earlier one.
pub fn epoch_now() -> u32 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(1, |d| d.as_secs().clamp(1, u32::MAX as u64) as u32)
}

/// One sender's framing of what it sends.
#[derive(Clone, Debug)]
pub struct Outgoing {
    run: u32,
    sender: u16,
    epoch: u32,
    /// The last sequence number sent, per kind (in [`Kind::ALL`]'s order).
    seqs: [u32; 5],
    key: LabKey,
}

impl Outgoing {
    /// Packets of run `run` from `sender` (a robot from 0, or `LAB`), tagged under `key`,
    /// in an epoch starting now.
    pub fn new(run: u32, sender: u16, key: LabKey) -> Self {
        Self::in_epoch(run, sender, key, epoch_now())
    }

    /// The same in epoch `epoch`.
    pub fn in_epoch(run: u32, sender: u16, key: LabKey, epoch: u32) -> Self {
        Self {
            run,
            sender,
            epoch,
            seqs: [0; 5],
            key,
        }
    }

    /// Its epoch now.
    pub fn epoch(&self) -> u32 {
        self.epoch
    }

    /// A new epoch, after the current one and not before the wall clock's: the counters
    /// start afresh and receivers forget what they saw of the old one (a new episode).
    pub fn next_epoch(&mut self) {
        self.epoch = epoch_now().max(self.epoch.saturating_add(1));
        self.seqs = [0; 5];
    }

    fn next_seq(&mut self, kind: Kind) -> u32 {
        let slot = &mut self.seqs[kind as usize - 1];
        *slot = slot.wrapping_add(1);
        *slot
    }

    /// `packet` (its header replaced) as the bytes to send: the next number of its kind.
    pub fn frame(&mut self, packet: Packet) -> Vec<u8> {
        let seq = self.next_seq(packet.kind());
        self.frame_as(self.sender, seq, packet)
    }

    /// `packet` in `sender`'s name with sequence number `seq` (a relay of its broadcast).
    pub fn frame_as(&self, sender: u16, seq: u32, packet: Packet) -> Vec<u8> {
        let header = Header {
            run: self.run,
            sender,
            epoch: self.epoch,
            seq,
        };
        encode(&packet.with_header(header), &self.key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::decode;
    use crate::codec::tests::{one_of_each, test_key};

    #[test]
    fn a_new_epoch_is_the_wall_clock_s_unix_seconds() {
        let unix = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs();
        let epoch = epoch_now() as u64;
        // Not before this second (nor before this code was written), not after the next.
        assert!(
            epoch >= unix.max(1_700_000_000) && epoch <= unix + 1,
            "{epoch} at {unix}"
        );
    }

    #[test]
    fn each_kind_counts_on_its_own_and_a_new_epoch_counts_from_one() {
        let mut out = Outgoing::in_epoch(5, 2, test_key(), 100);
        let packets = one_of_each();
        let header = |b: &[u8]| *decode(b, &test_key()).unwrap().header();
        let seqs: Vec<u32> = [0, 0, 2, 0, 4, 4, 3]
            .iter()
            .map(|&k| header(&out.frame(packets[k])).seq)
            .collect();
        assert_eq!(seqs, [1, 2, 1, 3, 1, 2, 1]);
        let h = header(&out.frame(packets[1]));
        assert_eq!((h.run, h.sender, h.epoch), (5, 2, 100));
        out.next_epoch();
        assert!(out.epoch() > 100);
        let h = header(&out.frame(packets[0]));
        assert_eq!((h.epoch, h.seq), (out.epoch(), 1));
        let relayed = header(&out.frame_as(3, 4242, packets[1]));
        assert_eq!((relayed.sender, relayed.seq), (3, 4242));
    }
}
