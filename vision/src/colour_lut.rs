//! Every 24-bit colour classified once: bit k of `lut[rgb]` says whether OpenCV's own
//! `cvtColor` and `inRange` put that colour in the tracker's k-th range. The fast mode
//! reads one byte a pixel and agrees with the reference pipeline exactly.

use crate::colour_range::ColourRange;
use crate::tracker::colour_mask;
use opencv::core::{Mat, MatTraitConstManual, Vec3b};
use opencv::imgproc;

/// At most this many colours fit the byte (the top bit marks "not classified yet").
pub const MAX_COLOURS: usize = 7;

/// Colours per build chunk: 16 values of red, 1 Mi colours, about 3 MiB of BGR.
const CHUNK_RED: usize = 16;

/// The classification of all 2^24 RGB colours.
#[derive(Clone)]
pub struct ColourLut {
    bits: Vec<u8>,
    /// The lowest `min_value` of any range: darker pixels are in none.
    min_value: u8,
    /// The lowest `min_saturation` of any range, less a margin of 2 for OpenCV's rounding.
    min_saturation: u32,
}

impl std::fmt::Debug for ColourLut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ColourLut(16 MiB)")
    }
}

/// Tables built so far, newest last: a process that builds trackers again and again (a
/// soak, a sweep, the tests) builds each table once. At most this many are kept (16 MiB
/// each).
const SHARED_TABLES: usize = 4;

static SHARED: std::sync::Mutex<Vec<(Vec<ColourRange>, std::sync::Arc<ColourLut>)>> = std::sync::Mutex::new(Vec::new());

impl ColourLut {
    /// The table of `ranges`, built once per process and shared (the table depends on
    /// nothing else, so a shared one classifies exactly as a fresh one).
    pub fn shared(ranges: &[ColourRange]) -> opencv::Result<std::sync::Arc<Self>> {
        let mut tables = SHARED.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(k) = tables.iter().position(|(r, _)| r == ranges) {
            let entry = tables.remove(k);
            let lut = entry.1.clone();
            tables.push(entry);
            return Ok(lut);
        }
        let lut = std::sync::Arc::new(Self::build(ranges)?);
        if tables.len() == SHARED_TABLES {
            tables.remove(0);
        }
        tables.push((ranges.to_vec(), lut.clone()));
        Ok(lut)
    }

    /// Classifies every colour against `ranges` (at most [`MAX_COLOURS`]) with OpenCV.
    pub fn build(ranges: &[ColourRange]) -> opencv::Result<Self> {
        assert!(ranges.len() <= MAX_COLOURS, "checked by the caller");
        let mut bits = vec![0u8; 1 << 24];
        let side = (CHUNK_RED * 65536) as i32;
        let mut rgb = vec![0u8; CHUNK_RED * 65536 * 3];
        let (mut hsv, mut mask) = (Mat::default(), Mat::default());
        for r0 in (0..256).step_by(CHUNK_RED) {
            for (i, px) in rgb.chunks_exact_mut(3).enumerate() {
                px.copy_from_slice(&[(r0 + (i >> 16)) as u8, (i >> 8) as u8, i as u8]);
            }
            let img = Mat::new_rows_cols_with_bytes::<Vec3b>(1, side, &rgb)?;
            imgproc::cvt_color(&img, &mut hsv, imgproc::COLOR_RGB2HSV, 0)?;
            let out = &mut bits[r0 << 16..(r0 + CHUNK_RED) << 16];
            for (k, range) in ranges.iter().enumerate() {
                colour_mask(&hsv, range, &mut mask)?;
                for (o, &m) in out.iter_mut().zip(mask.data_bytes()?) {
                    *o |= (m != 0) as u8 * (1 << k);
                }
            }
        }
        let low = |f: fn(&ColourRange) -> f64| ranges.iter().map(f).fold(255.0, f64::min).clamp(0.0, 255.0);
        Ok(Self {
            bits,
            min_value: low(|r| r.min_value).ceil() as u8,
            min_saturation: (low(|r| r.min_saturation).floor() as u32).saturating_sub(2),
        })
    }

    /// The colour bits of the pixel `[r, g, b]`. Grey and dark pixels (most of a frame)
    /// are answered from their value and saturation without touching the 16 MiB table.
    #[inline]
    pub fn classify(&self, r: u8, g: u8, b: u8) -> u8 {
        let v = r.max(g).max(b);
        let diff = (v - r.min(g).min(b)) as u32;
        if v < self.min_value || 255 * diff < self.min_saturation * v as u32 {
            return 0;
        }
        self.bits[(r as usize) << 16 | (g as usize) << 8 | b as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shortcut_for_grey_and_dark_pixels_agrees_with_the_table() {
        let lut = ColourLut::build(&ColourRange::defaults()).unwrap();
        for i in 0..1usize << 24 {
            let (r, g, b) = ((i >> 16) as u8, (i >> 8) as u8, i as u8);
            assert_eq!(lut.classify(r, g, b), lut.bits[i], "rgb {r} {g} {b}");
        }
        assert_eq!(lut.classify(0, 210, 0), 1 << 2, "pure green is green");
        assert_eq!(lut.classify(105, 105, 100), 0, "the floor is nothing");
    }

    #[test]
    fn a_shared_table_is_built_once_per_set_of_colours_and_is_the_built_one() {
        let ranges = ColourRange::defaults();
        let (a, b) = (ColourLut::shared(&ranges).unwrap(), ColourLut::shared(&ranges).unwrap());
        assert!(std::sync::Arc::ptr_eq(&a, &b));
        let fresh = ColourLut::build(&ranges).unwrap();
        assert!(a.bits == fresh.bits && (a.min_value, a.min_saturation) == (fresh.min_value, fresh.min_saturation));
        let fewer = &ranges[..2];
        let c = ColourLut::shared(fewer).unwrap();
        assert!(!std::sync::Arc::ptr_eq(&a, &c));
        assert!(std::sync::Arc::ptr_eq(&ColourLut::shared(fewer).unwrap(), &c));
    }
}
