//! Marker patterns: coloured dots around the centre marker that number the robots sharing
//! a centre colour (as SSL-Vision's patterns do), decoded from the blobs of one frame.

use serde::{Deserialize, Serialize};

/// Where the dots sit and what their colours mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatternLayout {
    /// Dot colours; a dot of `dot_colours[d]` is digit `d` of the robot's code.
    pub dot_colours: Vec<String>,
    /// Each dot's centre in the robot frame (m, x ahead): slot `k` is the `k`-th digit, least
    /// significant first.
    pub dot_offsets: Vec<[f64; 2]>,
    /// A dot belongs to a slot when it lies at most this far from where the slot falls (m).
    pub tolerance: f64,
}

impl PatternLayout {
    /// How many robots one centre colour can number: `colours ^ slots`.
    pub fn codes(&self) -> u64 {
        (self.dot_colours.len() as u64).saturating_pow(self.dot_offsets.len() as u32)
    }

    /// The dot colour (index into `dot_colours`) of each slot for `code`.
    pub fn digits(&self, code: u32) -> Vec<usize> {
        let base = self.dot_colours.len().max(1) as u32;
        let mut rest = code;
        (0..self.dot_offsets.len())
            .map(|_| {
                let d = rest % base;
                rest /= base;
                d as usize
            })
            .collect()
    }

    /// The code of a robot whose slots show these digits.
    pub fn code(&self, digits: &[usize]) -> u32 {
        let base = self.dot_colours.len() as u32;
        digits.iter().rev().fold(0, |code, &d| code * base + d as u32)
    }

    /// Where slot `k` falls for a robot at `(x, y)` heading `psi` (m, rad).
    pub fn slot_position(&self, k: usize, x: f64, y: f64, psi: f64) -> [f64; 2] {
        let [ox, oy] = self.dot_offsets[k];
        let (s, c) = psi.sin_cos();
        [x + c * ox - s * oy, y + s * ox + c * oy]
    }

    /// Checks the layout against the tracker's colours; `(field, message)` on error.
    pub fn validate(&self, colours: &[String], heading: &str, robots: &[String]) -> Result<(), (String, String)> {
        let bad = |f: &str, m: String| Err((format!("pattern.{f}"), m));
        if self.dot_colours.len() < 2 {
            return bad("dot_colours", "needs at least 2 colours".into());
        }
        for (i, c) in self.dot_colours.iter().enumerate() {
            if !colours.contains(c) {
                return bad("dot_colours", format!("`{c}` has no colour range in `colours`"));
            }
            if c == heading || robots.contains(c) {
                return bad(
                    "dot_colours",
                    format!("`{c}` is also a heading or centre colour: dots need colours of their own"),
                );
            }
            if self.dot_colours[..i].contains(c) {
                return bad("dot_colours", format!("`{c}` is listed twice"));
            }
        }
        if !(1..=8).contains(&self.dot_offsets.len()) {
            return bad(
                "dot_offsets",
                format!("needs 1 to 8 slots, found {}", self.dot_offsets.len()),
            );
        }
        if self
            .dot_offsets
            .iter()
            .flatten()
            .any(|v| !v.is_finite() || v.abs() > 1.0)
        {
            return bad("dot_offsets", "each offset must be finite and within 1 m".into());
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance <= 0.5) {
            return bad("tolerance", format!("must be in (0, 0.5] m, found {}", self.tolerance));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_digits_round_trip() {
        let p = PatternLayout {
            dot_colours: vec!["green".into(), "magenta".into(), "cyan".into()],
            dot_offsets: vec![[0.0, 0.07], [-0.07, 0.0], [0.0, -0.07], [0.05, -0.05]],
            tolerance: 0.03,
        };
        assert_eq!(p.codes(), 81);
        for code in 0..81 {
            assert_eq!(p.code(&p.digits(code)), code);
        }
        assert_eq!(p.digits(5), vec![2, 1, 0, 0]);
        let s = p.slot_position(0, 1.0, 2.0, std::f64::consts::FRAC_PI_2);
        assert!((s[0] - 0.93).abs() < 1e-12 && (s[1] - 2.0).abs() < 1e-12, "{s:?}");
    }
}
