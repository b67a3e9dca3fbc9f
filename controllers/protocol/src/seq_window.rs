//! Which sequence numbers of one sender and kind came already: the newest, by serial
//! number arithmetic so that the counter wraps past `0xFFFFFFFF`, and the 64 before it,
//! within the sender's epoch (a larger epoch starts the window afresh).

/// How many sequence numbers behind the newest are still told apart from duplicates.
pub const WINDOW: u32 = 64;

/// What [`SeqWindow::admit`] made of a packet's epoch and sequence number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Admission {
    /// Not seen before: act on it.
    New,
    /// Seen already, or too far behind the newest to tell.
    Duplicate,
    /// Of an epoch before the sender's current one: a replay, or a packet of a
    /// process or episode that has ended.
    OldEpoch,
}

/// The newest (epoch, sequence number) of one sender and kind, and which of the 64
/// numbers before it came.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeqWindow {
    epoch: u32,
    newest: u32,
    seen: u64,
    /// The earliest epoch still taken: past the current one once it has ended.
    floor: u32,
}

impl SeqWindow {
    /// A window whose first packet is (`epoch`, `seq`), not yet admitted.
    pub fn starting_at(epoch: u32, seq: u32) -> Self {
        Self {
            epoch,
            newest: seq,
            seen: 0,
            floor: 0,
        }
    }

    /// Ends the current epoch: from now on only a later one is taken (the world's next
    /// episode, in which each robot numbers its packets anew).
    pub fn end_epoch(&mut self) {
        self.floor = self.epoch.saturating_add(1);
    }

    /// Whether `epoch` is before the sender's current one (or of one that has ended).
    pub fn is_old(&self, epoch: u32) -> bool {
        epoch < self.epoch.max(self.floor)
    }

    /// Notes (`epoch`, `seq`) and says whether it is new. A number up to 2^31 ahead of
    /// the newest (modulo 2^32) is ahead of it: after `0xFFFFFFFF` comes 0.
    pub fn admit(&mut self, epoch: u32, seq: u32) -> Admission {
        if self.is_old(epoch) {
            return Admission::OldEpoch;
        }
        if epoch > self.epoch {
            // The new epoch is at or past the floor: the floor has done its work.
            *self = Self::starting_at(epoch, seq);
        }
        let ahead = seq.wrapping_sub(self.newest);
        if ahead != 0 && ahead < 1 << 31 {
            self.seen = if ahead >= WINDOW { 0 } else { self.seen << ahead };
            self.seen |= 1;
            self.newest = seq;
            return Admission::New;
        }
        let behind = self.newest.wrapping_sub(seq);
        if behind >= WINDOW || self.seen & (1 << behind) != 0 {
            return Admission::Duplicate;
        }
        self.seen |= 1 << behind;
        Admission::New
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Admission::*;

    fn run(window: &mut SeqWindow, packets: &[(u32, u32)]) -> Vec<Admission> {
        packets.iter().map(|&(e, s)| window.admit(e, s)).collect()
    }

    #[test]
    fn a_duplicate_is_dropped_and_a_reordered_packet_is_not() {
        let mut w = SeqWindow::starting_at(1, 10);
        let got = run(&mut w, &[(1, 10), (1, 12), (1, 11), (1, 12), (1, 10), (1, 13), (1, 11)]);
        assert_eq!(got, [New, New, New, Duplicate, Duplicate, New, Duplicate]);
        // 64 behind the newest is too old to tell: a duplicate; 63 behind is not.
        assert_eq!(
            run(&mut w, &[(1, 13 + 100), (1, 13 + 100 - 64), (1, 13 + 100 - 63)]),
            [New, Duplicate, New]
        );
    }

    /// Regression: the counter did not wrap, so after one packet numbered 0xFFFFFFFF
    /// every later one was a duplicate.
    #[test]
    fn sequence_numbers_wrap_past_the_largest() {
        let mut w = SeqWindow::starting_at(1, u32::MAX - 1);
        let got = run(
            &mut w,
            &[(1, u32::MAX - 1), (1, u32::MAX), (1, 0), (1, 1), (1, u32::MAX), (1, 2)],
        );
        assert_eq!(got, [New, New, New, New, Duplicate, New]);
        // Half the circle ahead or more is behind: an old number, not a new one.
        assert_eq!(w.admit(1, 2u32.wrapping_add(1 << 31)), Duplicate);
        assert_eq!(w.admit(1, 2u32.wrapping_add((1 << 31) - 1)), New);
    }

    /// Regression: a new episode's sender counted from 0 again and every packet of it was
    /// a duplicate of the episode before.
    #[test]
    fn a_new_epoch_starts_afresh_and_an_old_one_is_refused() {
        let mut w = SeqWindow::starting_at(5, 1000);
        assert_eq!(run(&mut w, &[(5, 1000), (5, 1001)]), [New, New]);
        assert_eq!(run(&mut w, &[(6, 1), (6, 2), (6, 1)]), [New, New, Duplicate]);
        assert_eq!(run(&mut w, &[(5, 1002), (4, 5000)]), [OldEpoch, OldEpoch]);
        // An ended epoch takes nothing more of itself, and the next one starts afresh.
        w.end_epoch();
        assert_eq!(
            run(&mut w, &[(6, 3), (7, 1), (7, 2), (6, 4)]),
            [OldEpoch, New, New, OldEpoch]
        );
    }
}
