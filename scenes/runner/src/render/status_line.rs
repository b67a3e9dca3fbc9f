//! The status line (scene, time, mission state): stamped on each read-back frame with the
//! bundled font on the CPU, and shown as the window's title, so the renderer carries no
//! text stack (bevy's text pulls in about fifty crates of shaping and Unicode data).

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use bevy::prelude::*;

/// The bundled DejaVu Sans, the plots' font.
const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
/// The line's height (px).
const SIZE_PX: f32 = 20.0;
/// Where the middle of the line sits below the frame's top edge (px).
const MIDDLE_FROM_TOP: f32 = 18.0;
/// The ink's sRGB colour.
const INK: [u8; 3] = [20, 20, 20];

/// The status line of the current update, written by the view's `draw`.
#[derive(Resource, Clone, Default, Debug, PartialEq, Eq)]
pub struct StatusLine(pub String);

impl StatusLine {
    /// The line for `scene` at `time_s` (s) with the leader's mission state, if any.
    pub fn of(scene: &str, time_s: f64, mission: Option<&str>) -> Self {
        Self(format!(
            "{scene}   t = {time_s:5.1} s   mission: {}",
            mission.unwrap_or("-")
        ))
    }
}

/// Draws `text` centred at the top of a `width x height` frame of `channels` bytes per
/// pixel (3 or 4, the colour first), blending the ink by each pixel's glyph coverage.
/// A buffer of another size is left as it is.
pub fn stamp(pixels: &mut [u8], width: u32, height: u32, channels: usize, text: &str) {
    let (w, h) = (width as usize, height as usize);
    if channels < 3 || pixels.len() != w * h * channels {
        return;
    }
    // The font is bundled and valid; should it ever fail to parse, the frame goes unmarked.
    let Ok(font) = FontRef::try_from_slice(FONT) else {
        return;
    };
    let font = font.as_scaled(PxScale::from(SIZE_PX));
    let mut glyphs = Vec::with_capacity(text.len());
    let (mut x, mut previous) = (0.0f32, None);
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = previous {
            x += font.kern(p, id);
        }
        glyphs.push((id, x));
        x += font.h_advance(id);
        previous = Some(id);
    }
    let left = (width as f32 - x) / 2.0;
    // The line box runs from ascent above the baseline to descent (negative) below it.
    let baseline = MIDDLE_FROM_TOP + (font.ascent() + font.descent()) / 2.0;
    for (id, gx) in glyphs {
        let glyph = id.with_scale_and_position(SIZE_PX, point(left + gx, baseline));
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let bounds = outline.px_bounds();
        outline.draw(|dx, dy, coverage| {
            let (px, py) = (bounds.min.x as i64 + dx as i64, bounds.min.y as i64 + dy as i64);
            if px < 0 || py < 0 || px >= w as i64 || py >= h as i64 {
                return;
            }
            let at = (py as usize * w + px as usize) * channels;
            let c = coverage.clamp(0.0, 1.0);
            for (s, ink) in pixels[at..at + 3].iter_mut().zip(INK) {
                *s = (*s as f32 + (ink as f32 - *s as f32) * c).round() as u8;
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inked(pixels: &[u8], channels: usize) -> usize {
        pixels.chunks_exact(channels).filter(|p| p[0] < 128).count()
    }

    #[test]
    fn the_line_is_inked_centred_at_the_top_and_leaves_alpha_and_the_rest_alone() {
        let (w, h) = (320u32, 120u32);
        let mut rgba = vec![255u8; (w * h * 4) as usize];
        stamp(&mut rgba, w, h, 4, &StatusLine::of("4.7", 12.3, Some("formation")).0);
        let dark: Vec<(usize, usize)> = rgba
            .chunks_exact(4)
            .enumerate()
            .filter(|(_, p)| p[0] < 128)
            .map(|(i, _)| (i % w as usize, i / w as usize))
            .collect();
        assert!(dark.len() > 200, "{} inked pixels", dark.len());
        assert!(
            dark.iter().all(|&(_, y)| (2..34).contains(&y)),
            "ink outside the top line"
        );
        let (x0, x1) = (
            dark.iter().map(|d| d.0).min().unwrap(),
            dark.iter().map(|d| d.0).max().unwrap(),
        );
        let (gap_left, gap_right) = (x0 as i64, w as i64 - 1 - x1 as i64);
        assert!(
            (gap_left - gap_right).abs() <= 4,
            "not centred: {gap_left} px left, {gap_right} right"
        );
        assert!(rgba.chunks_exact(4).all(|p| p[3] == 255), "alpha changed");
    }

    #[test]
    fn rgb_and_rgba_frames_get_the_same_ink_and_a_wrong_size_gets_none() {
        let (w, h) = (200u32, 40u32);
        let mut rgb = vec![200u8; (w * h * 3) as usize];
        let mut rgba = vec![200u8; (w * h * 4) as usize];
        stamp(&mut rgb, w, h, 3, "t = 1.0 s");
        stamp(&mut rgba, w, h, 4, "t = 1.0 s");
        assert!(inked(&rgb, 3) > 20);
        assert_eq!(inked(&rgb, 3), inked(&rgba, 4));
        let mut short = vec![200u8; 10];
        stamp(&mut short, w, h, 3, "t = 1.0 s");
        assert!(short.iter().all(|&s| s == 200));
    }

    #[test]
    fn the_line_names_the_scene_the_time_and_the_mission() {
        assert_eq!(StatusLine::of("4.7", 3.06, None).0, "4.7   t =   3.1 s   mission: -");
        assert_eq!(
            StatusLine::of("x", 100.0, Some("done")).0,
            "x   t = 100.0 s   mission: done"
        );
    }
}
