//! The fast tracker: one pass of colour classification through a lookup table built with
//! OpenCV, on a coarse grid of seed pixels, then flood fill, erosion and moments only
//! inside the blobs found. It reproduces the reference pipeline's blobs (same erosion,
//! same merging of nearby boxes, same binary moments) and shares its association.
//!
//! Limit: a blob is found only if its colour mask covers a pixel of the seed grid
//! (`fast_grid_px`) or lies within that distance of one that does; any blob at least that
//! wide and tall before erosion is.

use crate::calibration::Calibration;
use crate::colour_lut::{ColourLut, MAX_COLOURS};
use crate::detections::Detections;
use crate::tracker::{Blob, PixelFormat, TrackError, Tracker};
use crate::tracker_config::TrackerConfig;
use opencv::core::Rect;
use std::sync::Arc;

/// Marks a pixel whose colour bits are not read yet.
const UNKNOWN: u8 = 0x80;

/// The fast tracker with its lookup table and per-frame scratch.
#[derive(Debug, Clone)]
pub struct FastTracker {
    reference: Tracker,
    lut: Arc<ColourLut>,
    /// Colour bits per pixel, or `UNKNOWN`; reset after each frame where it was written.
    labels: Vec<u8>,
    /// Per colour bit: pixel already in a blob of that colour (flood).
    seen: Vec<u8>,
    /// Per colour bit: pixel survives erosion.
    eroded: Vec<u8>,
    touched: Vec<u32>,
    stack: Vec<u32>,
}

impl FastTracker {
    /// Builds the colour table (about 0.2 s, once per process for a set of colours: see
    /// [`ColourLut::shared`]); at most 7 colours.
    pub fn new(calib: Calibration, config: TrackerConfig) -> Result<Self, TrackError> {
        if config.colours.len() > MAX_COLOURS {
            return Err(TrackError::TooManyColours(config.colours.len()));
        }
        let lut = ColourLut::shared(&config.colours)?;
        let n = calib.image_size[0] as usize * calib.image_size[1] as usize;
        Ok(Self {
            reference: Tracker::new(calib, config),
            lut,
            labels: vec![UNKNOWN; n],
            seen: vec![0; n],
            eroded: vec![0; n],
            touched: Vec::new(),
            stack: Vec::new(),
        })
    }

    /// The reference tracker with the same calibration and settings.
    pub fn reference(&self) -> &Tracker {
        &self.reference
    }

    /// Tracks one frame, as [`Tracker::track`] does, reading the buffer in place.
    pub fn track(
        &mut self,
        pixels: &[u8],
        width: u32,
        height: u32,
        format: PixelFormat,
    ) -> Result<Detections, TrackError> {
        self.reference.check_frame(pixels, width, height)?;
        let blobs = self.blobs(pixels, width as usize, height as usize, format);
        for &i in &self.touched {
            self.labels[i as usize] = UNKNOWN;
            self.seen[i as usize] = 0;
            self.eroded[i as usize] = 0;
        }
        self.touched.clear();
        Ok(self.reference.associate(&blobs?)?)
    }

    fn blobs(
        &mut self,
        pixels: &[u8],
        w: usize,
        h: usize,
        format: PixelFormat,
    ) -> Result<Vec<(String, Vec<Blob>)>, TrackError> {
        let cfg = self.reference.config().clone();
        let grid = cfg.fast_grid_px.max(1) as usize;
        let n_colours = cfg.colours.len();
        // Seeds: grid pixels of any colour, flooded per colour into pre-erosion components.
        let mut components: Vec<Vec<Rect>> = vec![Vec::new(); n_colours];
        for y in (0..h).step_by(grid) {
            for x in (0..w).step_by(grid) {
                let bits = self.label(pixels, w, x, y, format);
                if bits == 0 {
                    continue;
                }
                for (k, comps) in components.iter_mut().enumerate() {
                    let bit = 1u8 << k;
                    if bits & bit != 0 && self.seen[y * w + x] & bit == 0 {
                        self.flood_near(pixels, w, h, x, y, bit, grid, format, comps);
                    }
                }
            }
        }
        let radius = cfg.erode_iterations.max(0) as usize;
        let mut out = Vec::with_capacity(n_colours);
        for (k, comps) in components.into_iter().enumerate() {
            let bit = 1u8 << k;
            // Eroded pixels of each component, as the reference's contour boxes, merged
            // when they touch, like the reference.
            let mut rects: Vec<Rect> = Vec::new();
            for c in comps {
                for r in self.eroded_boxes(pixels, w, h, c, bit, radius, format) {
                    // The reference's box: Canny's edge sits a pixel outside the blob on
                    // the left and top and on it on the right and bottom, then grown by 1.
                    let mut r = crate::tracker::grow(r, 2, 1, w as i32, h as i32);
                    while let Some(i) = rects.iter().position(|q| crate::tracker::near(q, &r, cfg.merge_gap_px)) {
                        r |= rects.swap_remove(i);
                    }
                    rects.push(r);
                }
            }
            let mut blobs = Vec::new();
            for r in rects {
                let (mut m00, mut m10, mut m01) = (0.0, 0.0, 0.0);
                for y in r.y as usize..(r.y + r.height) as usize {
                    for x in r.x as usize..(r.x + r.width) as usize {
                        if self.eroded[y * w + x] & bit != 0 {
                            m00 += 1.0;
                            m10 += x as f64;
                            m01 += y as f64;
                        }
                    }
                }
                if m00 < cfg.min_area_px || m00 > cfg.max_area_px {
                    continue;
                }
                blobs.push(Blob {
                    u: m10 / m00,
                    v: m01 / m00,
                    area: m00,
                });
            }
            blobs.sort_by(|a, b| a.u.total_cmp(&b.u).then(a.v.total_cmp(&b.v)));
            out.push((cfg.colours[k].name.clone(), blobs));
        }
        Ok(out)
    }

    /// The colour bits of pixel (x, y), read through the table once per frame.
    #[inline(always)]
    fn label(&mut self, pixels: &[u8], w: usize, x: usize, y: usize, format: PixelFormat) -> u8 {
        let i = y * w + x;
        let l = self.labels[i];
        if l != UNKNOWN {
            return l;
        }
        let p = &pixels[i * 3..i * 3 + 3];
        let l = match format {
            PixelFormat::Rgb8 => self.lut.classify(p[0], p[1], p[2]),
            PixelFormat::Bgr8 => self.lut.classify(p[2], p[1], p[0]),
        };
        self.labels[i] = l;
        self.touched.push(i as u32);
        l
    }

    /// Floods the component through (x, y), then every other component of the colour
    /// within `margin` pixels of one found, so fragments of a broken marker that miss the
    /// seed grid are found with it.
    #[allow(clippy::too_many_arguments)]
    fn flood_near(
        &mut self,
        pixels: &[u8],
        w: usize,
        h: usize,
        x: usize,
        y: usize,
        bit: u8,
        margin: usize,
        format: PixelFormat,
        out: &mut Vec<Rect>,
    ) {
        let first = out.len();
        out.push(self.flood(pixels, w, h, x, y, bit, format));
        let mut next = first;
        while next < out.len() {
            let r = out[next];
            next += 1;
            let (x0, y0) = (
                (r.x as usize).saturating_sub(margin),
                (r.y as usize).saturating_sub(margin),
            );
            let x1 = (r.x as usize + r.width as usize + margin).min(w);
            let y1 = (r.y as usize + r.height as usize + margin).min(h);
            for ny in y0..y1 {
                for nx in x0..x1 {
                    if self.seen[ny * w + nx] & bit == 0 && self.label(pixels, w, nx, ny, format) & bit != 0 {
                        out.push(self.flood(pixels, w, h, nx, ny, bit, format));
                    }
                }
            }
        }
    }

    /// Marks the 8-connected component of colour `bit` through (x, y); returns its box.
    #[allow(clippy::too_many_arguments)]
    fn flood(&mut self, pixels: &[u8], w: usize, h: usize, x: usize, y: usize, bit: u8, format: PixelFormat) -> Rect {
        let (mut x0, mut y0, mut x1, mut y1) = (x, y, x, y);
        self.seen[y * w + x] |= bit;
        self.stack.push((y * w + x) as u32);
        while let Some(i) = self.stack.pop() {
            let (px, py) = (i as usize % w, i as usize / w);
            (x0, y0, x1, y1) = (x0.min(px), y0.min(py), x1.max(px), y1.max(py));
            for ny in py.saturating_sub(1)..=(py + 1).min(h - 1) {
                for nx in px.saturating_sub(1)..=(px + 1).min(w - 1) {
                    let j = ny * w + nx;
                    if self.seen[j] & bit == 0 && self.label(pixels, w, nx, ny, format) & bit != 0 {
                        self.seen[j] |= bit;
                        self.stack.push(j as u32);
                    }
                }
            }
        }
        Rect::new(x0 as i32, y0 as i32, (x1 - x0 + 1) as i32, (y1 - y0 + 1) as i32)
    }

    /// Marks the pixels of box `c` that survive erosion by a (2r+1)^2 square (OpenCV's
    /// `erode` with a 3x3 kernel r times; outside the image counts as set, as with
    /// OpenCV's default border) and returns the boxes of their 8-connected parts.
    #[allow(clippy::too_many_arguments)]
    fn eroded_boxes(
        &mut self,
        pixels: &[u8],
        w: usize,
        h: usize,
        c: Rect,
        bit: u8,
        r: usize,
        format: PixelFormat,
    ) -> Vec<Rect> {
        let (bx, by, bw, bh) = (c.x as usize, c.y as usize, c.width as usize, c.height as usize);
        // The mask over the box grown by r (clipped), then the erosion as a horizontal and
        // a vertical run test: each pixel's colour is read once.
        let (gx0, gy0) = (bx.saturating_sub(r), by.saturating_sub(r));
        let (gx1, gy1) = ((bx + bw + r).min(w), (by + bh + r).min(h));
        let gw = gx1 - gx0;
        let mut mask = vec![false; gw * (gy1 - gy0)];
        for y in gy0..gy1 {
            for x in gx0..gx1 {
                mask[(y - gy0) * gw + x - gx0] = self.label(pixels, w, x, y, format) & bit != 0;
            }
        }
        let mut rows = vec![false; bw * (gy1 - gy0)];
        for y in 0..gy1 - gy0 {
            for x in 0..bw {
                let cx = bx + x;
                let (x0, x1) = (cx.saturating_sub(r), (cx + r).min(w - 1));
                rows[y * bw + x] = (x0..=x1).all(|nx| mask[y * gw + nx - gx0]);
            }
        }
        let mut inside = vec![false; bw * bh];
        for y in 0..bh {
            let cy = by + y;
            let (y0, y1) = (cy.saturating_sub(r), (cy + r).min(h - 1));
            for x in 0..bw {
                let e = (y0..=y1).all(|ny| rows[(ny - gy0) * bw + x]);
                inside[y * bw + x] = e;
                if e {
                    self.eroded[cy * w + bx + x] |= bit;
                }
            }
        }
        let mut boxes = Vec::new();
        let mut stack = Vec::new();
        for start in 0..inside.len() {
            if !inside[start] {
                continue;
            }
            inside[start] = false;
            stack.push(start);
            let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
            while let Some(i) = stack.pop() {
                let (px, py) = (i % bw, i / bw);
                (x0, y0, x1, y1) = (x0.min(px), y0.min(py), x1.max(px), y1.max(py));
                for ny in py.saturating_sub(1)..=(py + 1).min(bh - 1) {
                    for nx in px.saturating_sub(1)..=(px + 1).min(bw - 1) {
                        if inside[ny * bw + nx] {
                            inside[ny * bw + nx] = false;
                            stack.push(ny * bw + nx);
                        }
                    }
                }
            }
            boxes.push(Rect::new(
                (bx + x0) as i32,
                (by + y0) as i32,
                (x1 - x0 + 1) as i32,
                (y1 - y0 + 1) as i32,
            ));
        }
        boxes
    }
}
