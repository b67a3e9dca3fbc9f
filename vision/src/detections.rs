//! What the tracker reports for one frame.

use serde::Serialize;

/// A robot: its centre marker with a heading marker associated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotDetection {
    /// Centre marker colour.
    pub colour: String,
    /// World position on the marker plane (m).
    pub x: f64,
    /// World position (m).
    pub y: f64,
    /// Heading (rad): atan2 from the centre to the heading marker, in the world frame.
    pub psi: f64,
    /// Centre marker pixel (px).
    pub u: f64,
    /// Centre marker pixel (px).
    pub v: f64,
    /// The code its pattern dots spell, with marker patterns; `None` without, or when a
    /// dot was not seen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pattern: Option<u32>,
}

/// A blob that is not a robot: an obstacle, a target, or an unmatched marker.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectDetection {
    /// Colour.
    pub colour: String,
    /// World position on the object plane (m).
    pub x: f64,
    /// World position (m).
    pub y: f64,
    /// Pixel (px).
    pub u: f64,
    /// Pixel (px).
    pub v: f64,
    /// Area (px).
    pub area_px: f64,
    /// Why it is not a robot: one of [`object_kind`]'s names.
    pub kind: String,
}

/// One frame's detections.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Detections {
    /// Robots.
    pub robots: Vec<RobotDetection>,
    /// Everything else that was seen.
    pub objects: Vec<ObjectDetection>,
}

/// The `kind`s of an [`ObjectDetection`], as the tracker writes them.
pub mod object_kind {
    /// A blob of a colour that is no robot's.
    pub const OBJECT: &str = "object";
    /// A robot colour with no heading marker beside it (an obstacle or target of that
    /// colour, or a robot whose heading marker was not seen).
    pub const NO_HEADING_MARKER: &str = "no heading marker";
    /// A heading marker with no robot's centre beside it.
    pub const HEADING_WITHOUT_CENTRE: &str = "heading marker without a centre";
    /// A pattern dot with no patterned robot beside it.
    pub const DOT_WITHOUT_ROBOT: &str = "pattern dot without a robot";
}
