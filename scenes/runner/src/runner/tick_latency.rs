//! Wall-time distribution of the controllers' ticks, for `omnitwin stress`: a log-bucketed
//! histogram (about 3 % wide buckets), so millions of ticks cost a few kilobytes.

use bevy::prelude::*;

/// Buckets per doubling; values below this many nanoseconds are counted exactly.
const PER_OCTAVE: u64 = 32;

/// How long `Agent::tick` took, over every tick of a run. Insert it to have the agents
/// timed (each tick then costs two clock reads more).
#[derive(Resource, Debug, Clone, Default)]
pub struct TickLatency {
    counts: Vec<u64>,
    total: u64,
    max_ns: u64,
    sum_ns: u128,
}

fn bucket(ns: u64) -> usize {
    if ns < PER_OCTAVE {
        return ns as usize;
    }
    let octave = 63 - ns.leading_zeros() as u64; // >= 5
    let mantissa = ns >> (octave - 5); // 32..64
    (PER_OCTAVE * (octave - 4) + mantissa - PER_OCTAVE) as usize
}

/// The middle of bucket `b` (ns).
fn bucket_middle(b: usize) -> f64 {
    let b = b as u64;
    if b < PER_OCTAVE {
        return b as f64;
    }
    let octave = b / PER_OCTAVE + 4;
    let mantissa = PER_OCTAVE + b % PER_OCTAVE;
    let width = 1u64 << (octave - 5);
    (mantissa * width) as f64 + width as f64 / 2.0
}

impl TickLatency {
    /// Counts one tick of `ns` nanoseconds.
    pub fn record(&mut self, ns: u64) {
        let b = bucket(ns);
        if b >= self.counts.len() {
            self.counts.resize(b + 1, 0);
        }
        self.counts[b] += 1;
        self.total += 1;
        self.max_ns = self.max_ns.max(ns);
        self.sum_ns += ns as u128;
    }

    /// Ticks counted.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// The `q` quantile (0..=1) in µs, to the bucket's width; `None` before any tick.
    pub fn quantile_us(&self, q: f64) -> Option<f64> {
        if self.total == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return Some((bucket_middle(b) / 1e3).min(self.max_ns as f64 / 1e3));
            }
        }
        Some(self.max_ns as f64 / 1e3)
    }

    /// The longest tick (µs), exact.
    pub fn max_us(&self) -> Option<f64> {
        (self.total > 0).then(|| self.max_ns as f64 / 1e3)
    }

    /// The mean tick (µs).
    pub fn mean_us(&self) -> Option<f64> {
        (self.total > 0).then(|| self.sum_ns as f64 / self.total as f64 / 1e3)
    }

    /// Adds another histogram's counts.
    pub fn merge(&mut self, other: &TickLatency) {
        if other.counts.len() > self.counts.len() {
            self.counts.resize(other.counts.len(), 0);
        }
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        self.total += other.total;
        self.max_ns = self.max_ns.max(other.max_ns);
        self.sum_ns += other.sum_ns;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_contiguous_and_about_three_percent_wide() {
        let mut last = 0;
        for ns in 0..200_000u64 {
            let b = bucket(ns);
            assert!(b == last || b == last + 1, "{ns} ns jumps from {last} to {b}");
            last = b;
            let mid = bucket_middle(b);
            assert!(
                (mid - ns as f64).abs() <= 0.5 + ns as f64 * 0.016,
                "{ns} ns in a bucket around {mid}"
            );
        }
    }

    #[test]
    fn quantiles_of_a_known_distribution() {
        let mut h = TickLatency::default();
        for ns in 1..=10_000u64 {
            h.record(ns * 1000); // 1 µs .. 10 ms, uniform
        }
        let near = |a: f64, b: f64| (a - b).abs() <= b * 0.02;
        assert!(near(h.quantile_us(0.5).unwrap(), 5000.0), "{:?}", h.quantile_us(0.5));
        assert!(near(h.quantile_us(0.99).unwrap(), 9900.0), "{:?}", h.quantile_us(0.99));
        assert_eq!(h.max_us(), Some(10_000.0));
        assert!(near(h.mean_us().unwrap(), 5000.5));
        assert_eq!(TickLatency::default().quantile_us(0.5), None);
        let mut m = TickLatency::default();
        m.merge(&h);
        m.merge(&h);
        assert_eq!(m.count(), 20_000);
        assert!(near(m.quantile_us(0.5).unwrap(), 5000.0));
    }
}
