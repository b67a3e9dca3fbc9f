//! HSV colour ranges in OpenCV's 8-bit scale (H 0-180, S and V 0-255).

use serde::{Deserialize, Serialize};

/// One marker colour: hue centre and half-width, and minimum saturation and value. Red's
/// range wraps through 0/180.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColourRange {
    /// Name: blue, red, green, cyan, yellow, magenta.
    pub name: String,
    /// Hue centre (0-180).
    pub hue: f64,
    /// Hue half-width.
    pub hue_tolerance: f64,
    /// Minimum saturation (0-255).
    pub min_saturation: f64,
    /// Minimum value (0-255).
    pub min_value: f64,
}

impl ColourRange {
    /// The default range of a colour (the table: +-12 in H, S >= 100, V >= 80).
    pub fn default_for(name: &str, hue: f64) -> Self {
        Self {
            name: name.into(),
            hue,
            hue_tolerance: 12.0,
            min_saturation: 100.0,
            min_value: 80.0,
        }
    }

    /// The six lab colours.
    pub fn defaults() -> Vec<Self> {
        [
            ("red", 0.0),
            ("yellow", 30.0),
            ("green", 60.0),
            ("cyan", 90.0),
            ("blue", 120.0),
            ("magenta", 150.0),
        ]
        .iter()
        .map(|(n, h)| Self::default_for(n, *h))
        .collect()
    }

    /// `(low, high)` HSV bounds for `inRange`, one pair, or two when the hue range wraps.
    pub fn bounds(&self) -> Vec<([f64; 3], [f64; 3])> {
        let (lo, hi) = (self.hue - self.hue_tolerance, self.hue + self.hue_tolerance);
        let (s, v) = (self.min_saturation, self.min_value);
        if lo < 0.0 {
            vec![
                ([0.0, s, v], [hi, 255.0, 255.0]),
                ([180.0 + lo, s, v], [180.0, 255.0, 255.0]),
            ]
        } else if hi > 180.0 {
            vec![
                ([lo, s, v], [180.0, 255.0, 255.0]),
                ([0.0, s, v], [hi - 180.0, 255.0, 255.0]),
            ]
        } else {
            vec![([lo, s, v], [hi, 255.0, 255.0])]
        }
    }
}
