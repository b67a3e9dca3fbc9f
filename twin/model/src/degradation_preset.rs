//! Named degradation sets: `clean`, the everyday `lab` camera (the default degradations),
//! and one preset per effect on top of `lab`, each stronger than a good lab would see.

use crate::degradation::{DegradationError, Degradations, HotSpot};

/// Every preset name, in the order the README's table lists them.
pub const PRESET_NAMES: [&str; 12] = [
    "clean", "lab", "dim", "bright", "warm", "glare", "defocus", "motion", "noisy", "jpeg", "dropped", "latency",
];

/// The default degradations: what the lab camera of the thesis plausibly adds to every
/// frame (slightly dark, warm, vignetted, soft, noisy).
pub fn lab() -> Degradations {
    Degradations {
        gain: 0.95,
        colour_cast: [1.03, 1.0, 0.95],
        vignetting: 0.2,
        blur_sigma: 0.6,
        noise_sigma: 2.0,
        ..Default::default()
    }
}

/// The preset called `name`, if there is one.
pub fn preset(name: &str) -> Option<Degradations> {
    let lab = lab();
    Some(match name {
        "clean" => Degradations::default(),
        "lab" => lab,
        "dim" => Degradations {
            gain: 0.5,
            noise_sigma: 4.0,
            vignetting: 0.3,
            ..lab
        },
        "bright" => Degradations { gain: 1.5, ..lab },
        "warm" => Degradations {
            colour_cast: [1.15, 1.0, 0.8],
            ..lab
        },
        "glare" => Degradations {
            hot_spot: Some(HotSpot {
                centre: [0.7, 0.35],
                radius: 0.1,
                strength: 170.0,
            }),
            ..lab
        },
        "defocus" => Degradations { blur_sigma: 1.5, ..lab },
        "motion" => Degradations { exposure: 0.04, ..lab },
        "noisy" => Degradations {
            noise_sigma: 8.0,
            ..lab
        },
        "jpeg" => Degradations {
            jpeg_quality: Some(40),
            ..lab
        },
        "dropped" => Degradations {
            drop_probability: 0.2,
            ..lab
        },
        "latency" => Degradations { latency: 0.1, ..lab },
        _ => return None,
    })
}

impl Degradations {
    /// A preset by name (see [`preset`]) or else a TOML file at `name`.
    pub fn named_or_file(name: &str) -> Result<Self, DegradationError> {
        if let Some(d) = preset(name) {
            return Ok(d);
        }
        match omni_camera::read_camera_file(std::path::Path::new(name)) {
            Ok(text) => Self::parse(&text, name),
            Err(source) => Err(DegradationError::Unknown {
                name: name.into(),
                presets: PRESET_NAMES.join(", "),
                source,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_preset_exists_and_is_valid() {
        for name in PRESET_NAMES {
            let d = preset(name).unwrap_or_else(|| panic!("{name} listed but missing"));
            d.validate(name).unwrap();
        }
        assert!(preset("lab2").is_none());
    }
}
