//! What a real camera does to a clean frame: lighting gain and colour cast, a hot spot,
//! vignetting, defocus blur, sensor noise, JPEG compression; motion blur, dropped frames and
//! latency are parameters here and act in the renderer and the camera stream.
//!
//! Every degradation is off unless set, and every random draw comes from the seed and the
//! frame number, so a frame is reproducible on its own.

use serde::{Deserialize, Serialize};

/// A glare from a lamp on the floor: white light added around a point of the image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HotSpot {
    /// Centre as a fraction of the image size, `[0, 0]` top left, `[1, 1]` bottom right.
    pub centre: [f64; 2],
    /// Gaussian radius (standard deviation) as a fraction of the image width, > 0.
    pub radius: f64,
    /// Light added at the centre (8-bit levels, 0-255), falling off as a Gaussian.
    pub strength: f64,
}

/// The degradations of one camera (a preset or a file); all default to off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Degradations {
    /// Global lighting gain on all channels, > 0 (1 = as rendered).
    pub gain: f64,
    /// Colour cast: per-channel gains `[r, g, b]`, each > 0 (1 = neutral).
    pub colour_cast: [f64; 3],
    /// A hot spot of glare, if any.
    pub hot_spot: Option<HotSpot>,
    /// Vignetting: brightness lost in the image corners, in [0, 1), quadratic in radius.
    pub vignetting: f64,
    /// Defocus: Gaussian blur standard deviation (px), in [0, 10].
    pub blur_sigma: f64,
    /// Motion blur: exposure time (s), in [0, 0.5]; markers move with their velocity.
    pub exposure: f64,
    /// Sub-frames averaged over the exposure, in 2..=64.
    pub exposure_samples: u32,
    /// Sensor noise standard deviation (8-bit levels), in [0, 64].
    pub noise_sigma: f64,
    /// JPEG quality 1..=100 of a compress-decompress round trip, if any.
    pub jpeg_quality: Option<u8>,
    /// Probability that a frame never arrives, in [0, 1).
    pub drop_probability: f64,
    /// Delay from exposure to delivery (s), in [0, 2].
    pub latency: f64,
}

impl Default for Degradations {
    fn default() -> Self {
        Self {
            gain: 1.0,
            colour_cast: [1.0; 3],
            hot_spot: None,
            vignetting: 0.0,
            blur_sigma: 0.0,
            exposure: 0.0,
            exposure_samples: 8,
            noise_sigma: 0.0,
            jpeg_quality: None,
            drop_probability: 0.0,
            latency: 0.0,
        }
    }
}

/// Why a degradation set was refused.
#[derive(Debug, thiserror::Error)]
pub enum DegradationError {
    /// Not a preset name and not a readable file.
    #[error("`{name}` is neither a degradation preset ({presets}) nor a readable file: {source}")]
    Unknown {
        /// What was asked for.
        name: String,
        /// The preset names.
        presets: String,
        /// Why the file could not be read.
        source: std::io::Error,
    },
    /// The file is not TOML for `Degradations`.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message, with line and field.
        message: String,
    },
    /// A value out of range.
    #[error("{file}: field `{field}` = {value}: {fix}")]
    Invalid {
        /// The file or preset.
        file: String,
        /// The field.
        field: &'static str,
        /// The value given.
        value: String,
        /// The allowed range.
        fix: &'static str,
    },
}

impl Degradations {
    /// Checks every range; `file` names the source in errors.
    pub fn validate(&self, file: &str) -> Result<(), DegradationError> {
        let bad = |field, value: String, fix| {
            Err(DegradationError::Invalid {
                file: file.into(),
                field,
                value,
                fix,
            })
        };
        let ok = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        if !(self.gain.is_finite() && self.gain > 0.0 && self.gain <= 10.0) {
            return bad("gain", self.gain.to_string(), "use a gain in (0, 10], 1 = as rendered");
        }
        if !self.colour_cast.iter().all(|&c| c.is_finite() && c > 0.0 && c <= 10.0) {
            return bad(
                "colour_cast",
                format!("{:?}", self.colour_cast),
                "use three gains in (0, 10], [1, 1, 1] = neutral",
            );
        }
        if let Some(h) = &self.hot_spot {
            if !(h.centre.iter().all(|c| c.is_finite()) && h.radius.is_finite() && h.radius > 0.0) {
                return bad(
                    "hot_spot",
                    format!("{h:?}"),
                    "give a finite centre (fractions of the image) and a radius > 0",
                );
            }
            if !ok(h.strength, 0.0, 255.0) {
                return bad("hot_spot.strength", h.strength.to_string(), "use 0..=255 levels");
            }
        }
        if !(self.vignetting.is_finite() && (0.0..1.0).contains(&self.vignetting)) {
            return bad("vignetting", self.vignetting.to_string(), "use a fraction in [0, 1)");
        }
        if !ok(self.blur_sigma, 0.0, 10.0) {
            return bad("blur_sigma", self.blur_sigma.to_string(), "use 0..=10 px");
        }
        if !ok(self.exposure, 0.0, 0.5) {
            return bad("exposure", self.exposure.to_string(), "use 0..=0.5 s");
        }
        if !(2..=64).contains(&self.exposure_samples) {
            return bad("exposure_samples", self.exposure_samples.to_string(), "use 2..=64");
        }
        if !ok(self.noise_sigma, 0.0, 64.0) {
            return bad("noise_sigma", self.noise_sigma.to_string(), "use 0..=64 levels");
        }
        if let Some(q) = self.jpeg_quality
            && !(1..=100).contains(&q)
        {
            return bad("jpeg_quality", q.to_string(), "use 1..=100");
        }
        if !(self.drop_probability.is_finite() && (0.0..1.0).contains(&self.drop_probability)) {
            return bad(
                "drop_probability",
                self.drop_probability.to_string(),
                "use a probability in [0, 1)",
            );
        }
        if !ok(self.latency, 0.0, 2.0) {
            return bad("latency", self.latency.to_string(), "use 0..=2 s");
        }
        Ok(())
    }

    /// Parses and checks a TOML degradation file; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, DegradationError> {
        let d: Self = toml::from_str(text).map_err(|e| DegradationError::Parse {
            file: file.into(),
            message: e.to_string(),
        })?;
        d.validate(file)?;
        Ok(d)
    }

    /// Whether the frame with this number (from 0) is dropped, for this seed.
    pub fn dropped(&self, seed: u64, frame: u64) -> bool {
        self.drop_probability > 0.0 && unit(crate::seed::mix(seed ^ 0xd409_f2a1, frame)) < self.drop_probability
    }
}

/// A uniform draw in [0, 1) from 64 random bits.
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_values_name_their_field() {
        let e = Degradations::parse("noise_sigma = -1.0", "cam.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cam.toml") && e.contains("noise_sigma") && e.contains("0..=64"),
            "{e}"
        );
        let e = Degradations::parse("blurr_sigma = 1.0", "cam.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("blurr_sigma") && e.contains("line 1"), "{e}");
        let e = Degradations::named_or_file("no-such-preset").unwrap_err().to_string();
        assert!(e.contains("lab") && e.contains("clean"), "{e}");
    }

    #[test]
    fn drops_follow_the_probability_and_the_seed() {
        let d = Degradations {
            drop_probability: 0.25,
            ..Default::default()
        };
        let n = (0..10_000).filter(|&k| d.dropped(7, k)).count();
        assert!((2300..2700).contains(&n), "{n} of 10000 dropped");
        let a: Vec<bool> = (0..100).map(|k| d.dropped(7, k)).collect();
        let b: Vec<bool> = (0..100).map(|k| d.dropped(7, k)).collect();
        assert_eq!(a, b);
        assert_ne!(a, (0..100).map(|k| d.dropped(8, k)).collect::<Vec<_>>());
    }
}
