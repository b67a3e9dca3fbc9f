//! Tracker settings: colour ranges, which colours are robots, plane heights, blob filters.

use crate::colour_range::ColourRange;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Tracker settings (JSON); every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackerConfig {
    /// HSV ranges of the marker colours.
    pub colours: Vec<ColourRange>,
    /// Colour of every robot's heading marker.
    pub heading_colour: String,
    /// Centre-marker colours that are robots; other colours are objects.
    pub robot_colours: Vec<String>,
    /// Height of the robots' marker plane (m).
    pub robot_height: f64,
    /// Height of objects' tops (m), unless `object_heights` names the colour.
    pub object_height: f64,
    /// Plane height per object colour (m), e.g. a target disc on the floor: `{"blue": 0.0}`.
    pub object_heights: BTreeMap<String, f64>,
    /// Erosion iterations (3x3) against speckle noise.
    pub erode_iterations: i32,
    /// Blobs smaller than this are noise (px).
    pub min_area_px: f64,
    /// Blobs larger than this are not markers (px).
    pub max_area_px: f64,
    /// A heading marker belongs to a centre marker at most this far away (m).
    pub max_heading_distance: f64,
    /// Contours whose boxes come within this many pixels are one blob (>= 0): a marker
    /// broken up by noise or shading is still one marker.
    pub merge_gap_px: i32,
    /// The fast tracker's seed grid pitch (px, >= 1): a blob is found if its colour mask
    /// covers a grid pixel, so every blob at least this wide and tall is.
    pub fast_grid_px: u32,
    /// Marker patterns: dots that number the robots sharing a centre colour; absent, each
    /// robot has a centre colour of its own (the thesis' layout).
    pub pattern: Option<crate::PatternLayout>,
}

impl TrackerConfig {
    /// Reads and checks a tracker settings file; errors name the file (one that is not
    /// UTF-8 text is refused as such).
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let file = path.display().to_string();
        let text = omni_camera::read_camera_file(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
        Self::parse(&text, &file)
    }

    /// Parses and checks tracker settings JSON; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, String> {
        let c: Self = serde_json::from_str(text).map_err(|e| format!("{file}: {e}"))?;
        c.validate()
            .map_err(|(field, why)| format!("{file}: field `{field}`: {why}"))?;
        Ok(c)
    }

    /// Checks every field's range: `(field, what is wrong and the fix)`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |f: &str, why: String| Err((f.to_string(), why));
        for (i, r) in self.colours.iter().enumerate() {
            let at = |f: &str| format!("colours[{}].{f}", i + 1);
            for (f, v, lo, hi) in [
                ("hue", r.hue, 0.0, 180.0),
                ("hue_tolerance", r.hue_tolerance, 0.0, 90.0),
                ("min_saturation", r.min_saturation, 0.0, 255.0),
                ("min_value", r.min_value, 0.0, 255.0),
            ] {
                if !(v.is_finite() && (lo..=hi).contains(&v)) {
                    return bad(&at(f), format!("must be in [{lo}, {hi}], found {v}"));
                }
            }
        }
        let named = |c: &str| self.colours.iter().any(|r| r.name == c);
        if !named(&self.heading_colour) {
            return bad(
                "heading_colour",
                format!("`{}` has no entry in `colours`", self.heading_colour),
            );
        }
        for (f, v, lo, hi) in [
            ("robot_height", self.robot_height, 0.0, 10.0),
            ("object_height", self.object_height, 0.0, 10.0),
            ("min_area_px", self.min_area_px, 0.0, 1e8),
            ("max_area_px", self.max_area_px, 0.0, 1e8),
            ("max_heading_distance", self.max_heading_distance, 0.0, 10.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return bad(f, format!("must be in [{lo}, {hi}], found {v}"));
            }
        }
        for (colour, h) in &self.object_heights {
            if !(h.is_finite() && (0.0..=10.0).contains(h)) {
                return bad(
                    &format!("object_heights.{colour}"),
                    format!("must be in [0, 10] m, found {h}"),
                );
            }
        }
        if self.min_area_px > self.max_area_px {
            return bad("min_area_px", "must not exceed max_area_px".into());
        }
        if !(0..=20).contains(&self.erode_iterations) {
            return bad(
                "erode_iterations",
                format!("must be in 0..=20, found {}", self.erode_iterations),
            );
        }
        if !(0..=100).contains(&self.merge_gap_px) {
            return bad(
                "merge_gap_px",
                format!("must be in 0..=100, found {}", self.merge_gap_px),
            );
        }
        if !(1..=64).contains(&self.fast_grid_px) {
            return bad(
                "fast_grid_px",
                format!("must be in 1..=64, found {}", self.fast_grid_px),
            );
        }
        if let Some(p) = &self.pattern {
            let names: Vec<String> = self.colours.iter().map(|c| c.name.clone()).collect();
            p.validate(&names, &self.heading_colour, &self.robot_colours)?;
        }
        Ok(())
    }
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            colours: ColourRange::defaults(),
            heading_colour: "yellow".into(),
            robot_colours: vec!["green".into(), "magenta".into(), "blue".into(), "cyan".into()],
            robot_height: 0.12,
            object_height: 0.1,
            object_heights: BTreeMap::new(),
            erode_iterations: 1,
            min_area_px: 12.0,
            max_area_px: 40_000.0,
            max_heading_distance: 0.15,
            merge_gap_px: 2,
            fast_grid_px: 4,
            pattern: None,
        }
    }
}
