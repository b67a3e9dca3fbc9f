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
        }
    }
}
