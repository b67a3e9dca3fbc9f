//! How the camera tells the robots apart: a centre colour each (the thesis' layout, the
//! default) or marker patterns, where robots share centre colours and dots number them.

use super::Colour;
use serde::Deserialize;

/// `[robot] markers`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MarkerLayout {
    /// One centre colour per robot, as in the thesis' lab (at most five robots).
    #[default]
    Colour,
    /// A centre colour and four dots, each green, magenta or cyan: 81 robots per centre
    /// colour (blue, red), 162 in all.
    Pattern,
}

/// The dot colours, as the digits 0, 1, 2 of a robot's code.
pub const PATTERN_DOT_COLOURS: [Colour; 3] = [Colour::Green, Colour::Magenta, Colour::Cyan];

/// Where the four dots sit: bearings from the heading (deg), clear of the heading disc.
pub const PATTERN_BEARINGS_DEG: [f64; 4] = [60.0, 140.0, 220.0, 300.0];

/// Dot centres from the robot's centre (m) and their diameter (m).
pub const PATTERN_DOT_DISTANCE: f64 = 0.075;
/// Dot diameter (m): about 8 px across under the lab camera.
pub const PATTERN_DOT_DIAMETER: f64 = 0.03;

/// The tracker's view of the pattern layout.
pub fn pattern_layout() -> omni_camera::PatternLayout {
    omni_camera::PatternLayout {
        dot_colours: PATTERN_DOT_COLOURS.iter().map(|c| c.name().to_string()).collect(),
        dot_offsets: PATTERN_BEARINGS_DEG
            .iter()
            .map(|b| {
                let (s, c) = b.to_radians().sin_cos();
                [PATTERN_DOT_DISTANCE * c, PATTERN_DOT_DISTANCE * s]
            })
            .collect(),
        tolerance: PATTERN_DOT_DISTANCE * 0.4,
    }
}

/// Each robot's code: the `k`-th robot (in file order) of a centre colour wears code `k`.
pub fn robot_codes(colours: &[Colour]) -> Vec<u32> {
    colours
        .iter()
        .enumerate()
        .map(|(i, c)| colours[..i].iter().filter(|d| *d == c).count() as u32)
        .collect()
}

/// The dots a robot wearing `code` carries, for the renderer.
pub fn pattern_dots(
    code: u32,
) -> [Option<omni_twin_model::frame_scene::PatternDot>; omni_twin_model::frame_scene::MAX_PATTERN_DOTS] {
    let layout = pattern_layout();
    let mut dots = [None; omni_twin_model::frame_scene::MAX_PATTERN_DOTS];
    for (k, digit) in layout.digits(code).into_iter().enumerate() {
        dots[k] = Some(omni_twin_model::frame_scene::PatternDot {
            offset: layout.dot_offsets[k],
            diameter: PATTERN_DOT_DIAMETER,
            colour: PATTERN_DOT_COLOURS[digit].camera_rgb(),
        });
    }
    dots
}

/// Whether the camera can tell every robot apart: none yellow (the heading markers'
/// colour), and no two with one colour (and, with patterns, one code). The error names
/// the first robot at fault (from 0) and why.
pub fn robots_told_apart(colours: &[Colour], layout: MarkerLayout) -> Result<(), (usize, String)> {
    let codes = robot_codes(colours);
    let mut seen = std::collections::BTreeMap::new();
    for (i, c) in colours.iter().enumerate() {
        if *c == Colour::Yellow {
            return Err((
                i,
                "yellow is the heading markers' colour: the camera cannot tell this robot apart; give it blue, red, green, cyan or magenta".into(),
            ));
        }
        let code = (layout == MarkerLayout::Pattern).then_some(codes[i]);
        if let Some(first) = seen.insert((c.name(), code), i) {
            return Err((
                i,
                format!(
                    "robots {} and {} are both {}: the camera tells robots apart by colour, give each its own (or `markers = \"pattern\"`)",
                    first + 1,
                    i + 1,
                    c.name()
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_of_a_colour_are_numbered_in_file_order() {
        use Colour::*;
        assert_eq!(robot_codes(&[Blue, Red, Blue, Blue, Red]), vec![0, 0, 1, 2, 1]);
        let layout = pattern_layout();
        assert_eq!(layout.codes(), 81);
        let dots = pattern_dots(5);
        let colours: Vec<[u8; 3]> = dots.iter().flatten().map(|d| d.colour).collect();
        assert_eq!(colours, [Cyan, Magenta, Green, Green].map(|c| c.camera_rgb()));
    }

    #[test]
    fn robots_are_told_apart_by_colour_or_by_pattern() {
        use Colour::*;
        assert!(robots_told_apart(&[Blue, Red, Green], MarkerLayout::Colour).is_ok());
        let (i, why) = robots_told_apart(&[Blue, Red, Blue], MarkerLayout::Colour).unwrap_err();
        assert_eq!(i, 2);
        assert!(why.contains("robots 1 and 3 are both blue"), "{why}");
        assert_eq!(
            robots_told_apart(&[Blue, Yellow], MarkerLayout::Colour).unwrap_err().0,
            1
        );
        // With patterns, two blue robots carry two codes.
        assert!(robots_told_apart(&[Blue, Blue, Red], MarkerLayout::Pattern).is_ok());
    }
}
