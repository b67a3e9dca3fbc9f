//! What the overhead camera sees of a scene, as data: each robot's markers, the discs of
//! obstacles and targets. The renderer draws it; the scene format builds it.

use serde::Serialize;

/// What one robot shows the camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotMarkers {
    /// Robot index (0-based).
    pub robot: usize,
    /// Pose: x, y (m), yaw (rad).
    pub pose: [f64; 3],
    /// Height of the top plate (m).
    pub height: f64,
    /// Centre square colour (RGB).
    pub colour: [u8; 3],
    /// Centre square side (m).
    pub centre_size: f64,
    /// Heading disc: distance ahead of the centre (m), diameter (m), colour (RGB).
    pub heading_offset: f64,
    /// Heading disc diameter (m).
    pub heading_diameter: f64,
    /// Heading disc colour (RGB).
    pub heading_colour: [u8; 3],
    /// World velocity `[vx, vy, omega]` (m/s, m/s, rad/s), for motion blur.
    pub velocity: [f64; 3],
    /// Pattern dots that number robots sharing a centre colour; all `None` in the
    /// one-colour-per-robot layout.
    pub dots: [Option<PatternDot>; MAX_PATTERN_DOTS],
}

/// The most pattern dots a robot carries.
pub const MAX_PATTERN_DOTS: usize = 8;

/// One dot of a marker pattern, on the top plate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PatternDot {
    /// Centre in the robot frame (m, x ahead).
    pub offset: [f64; 2],
    /// Diameter (m).
    pub diameter: f64,
    /// Colour (RGB).
    pub colour: [u8; 3],
}

/// A coloured disc: an obstacle or a target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiscMarker {
    /// Centre (m).
    pub centre: [f64; 2],
    /// Radius (m).
    pub radius: f64,
    /// Height of its top (m).
    pub height: f64,
    /// Colour (RGB).
    pub colour: [u8; 3],
}

/// Everything in view.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FrameScene {
    /// Robots.
    pub robots: Vec<RobotMarkers>,
    /// Obstacles and targets.
    pub discs: Vec<DiscMarker>,
}
