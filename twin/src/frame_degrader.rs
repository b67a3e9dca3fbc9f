//! Applies [`Degradations`] to rendered RGB8 frames, in the order light meets a sensor:
//! illumination (gain, colour cast, hot spot), the lens (vignetting, defocus blur), the
//! sensor (noise, 8-bit quantisation) and the encoder (JPEG).
//!
//! Maps that depend only on the image size (vignetting, hot spot, blur kernel) are made
//! once per degrader (the noise field once per seed), so a frame costs a few passes over
//! its bytes.

use crate::degradation::Degradations;
use crate::frame_renderer::RenderedFrame;
use crate::seed::mix;

/// Extra noise samples beyond one frame: each frame reads the field at an offset in
/// `0..NOISE_OFFSETS` drawn from its seed.
const NOISE_OFFSETS: usize = 1 << 16;

/// Degrades frames of one size with one set of degradations.
#[derive(Debug, Clone)]
pub struct FrameDegrader {
    params: Degradations,
    width: u32,
    height: u32,
    /// Per-sample light factor (x256): gain, colour cast and vignetting; empty when 1.
    light: Vec<u16>,
    /// Per-pixel glare added (levels); empty without a hot spot.
    glare: Vec<u8>,
    /// Blur weights from the centre tap outwards, summing (both sides) to 256.
    blur: Vec<u16>,
    /// Gaussian sensor noise (levels, rounded), one frame plus `NOISE_OFFSETS` long, drawn
    /// for `noise_seed`.
    noise: Vec<i16>,
    noise_seed: Option<u64>,
    scratch: Vec<u8>,
}

/// One-sided integer Gaussian weights (sum of both sides 256); taps under 1 % of the
/// kernel's weight are dropped and their share given to the centre, so a soft blur stays
/// a short kernel.
fn blur_weights(sigma: f64) -> Vec<u16> {
    if sigma <= 0.0 {
        return Vec::new();
    }
    let radius = (4.0 * sigma).ceil() as usize;
    let raw: Vec<f64> = (0..=radius)
        .map(|i| (-((i * i) as f64) / (2.0 * sigma * sigma)).exp())
        .collect();
    let total = raw[0] + 2.0 * raw[1..].iter().sum::<f64>();
    let mut w: Vec<u16> = raw
        .iter()
        .map(|r| {
            if r / total < 0.01 {
                0
            } else {
                (r / total * 256.0).round() as u16
            }
        })
        .collect();
    while w.len() > 1 && *w.last().unwrap() == 0 {
        w.pop();
    }
    let side: u16 = w[1..].iter().sum();
    w[0] = 256 - 2 * side;
    w
}

impl FrameDegrader {
    /// A degrader for `width x height` frames; `params` must be valid.
    pub fn new(params: Degradations, width: u32, height: u32) -> Self {
        let (w, h) = (width as usize, height as usize);
        let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        let corner2 = (cx * cx + cy * cy).max(1.0);
        let uniform = params.vignetting == 0.0 && params.gain == 1.0 && params.colour_cast == [1.0; 3];
        let light = if uniform {
            Vec::new()
        } else {
            let mut m = Vec::with_capacity(w * h * 3);
            for y in 0..h {
                for x in 0..w {
                    let r2 = ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)) / corner2;
                    let l = params.gain * (1.0 - params.vignetting * r2);
                    m.extend(params.colour_cast.map(|c| (l * c * 256.0).round().min(65535.0) as u16));
                }
            }
            m
        };
        let glare = match &params.hot_spot {
            Some(s) if s.strength > 0.0 => {
                let (sx, sy) = (s.centre[0] * w as f64, s.centre[1] * h as f64);
                let r = s.radius * w as f64;
                let mut m = Vec::with_capacity(w * h);
                for y in 0..h {
                    for x in 0..w {
                        let d2 = (x as f64 - sx).powi(2) + (y as f64 - sy).powi(2);
                        m.push((s.strength * (-d2 / (2.0 * r * r)).exp()).round() as u8);
                    }
                }
                m
            }
            _ => Vec::new(),
        };
        let blur = blur_weights(params.blur_sigma);
        Self {
            params,
            width,
            height,
            light,
            glare,
            blur,
            noise: Vec::new(),
            noise_seed: None,
            scratch: Vec::new(),
        }
    }

    /// The degradations.
    pub fn params(&self) -> &Degradations {
        &self.params
    }

    /// Degrades `frame` in place; `seed` and `index` (the frame number) fix the noise.
    /// Frames of another size than the degrader's are left as they are.
    pub fn degrade(&mut self, frame: &mut RenderedFrame, seed: u64, index: u64) {
        if (frame.width, frame.height) != (self.width, self.height) {
            return;
        }
        let noise = self.noise_for(frame.rgb.len(), seed, index);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            unsafe { self.degrade_pixels_avx2(&mut frame.rgb, noise) };
        } else {
            self.degrade_pixels(&mut frame.rgb, noise);
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.degrade_pixels(&mut frame.rgb, noise);
        if let Some(q) = self.params.jpeg_quality {
            jpeg_round_trip(&mut frame.rgb, self.width, self.height, q);
        }
    }

    /// The pixel passes compiled for AVX2: the same code, twice as wide.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn degrade_pixels_avx2(&mut self, rgb: &mut [u8], noise: Option<usize>) {
        self.degrade_pixels(rgb, noise);
    }

    /// Illumination, blur and noise over the frame's samples.
    #[inline(always)]
    fn degrade_pixels(&mut self, rgb: &mut [u8], noise: Option<usize>) {
        let row = self.width as usize * 3;
        if self.blur.len() < 2 {
            for (y, line) in rgb.chunks_exact_mut(row).enumerate() {
                self.illuminate(line, y);
                if let Some(n) = noise {
                    add_noise(line, &self.noise[n + y * row..n + (y + 1) * row]);
                }
            }
        } else {
            self.defocus(rgb, noise);
        }
    }

    /// Gain, colour cast, vignetting and glare on image row `y`.
    #[inline(always)]
    fn illuminate(&self, line: &mut [u8], y: usize) {
        let row = line.len();
        if !self.light.is_empty() {
            for (s, &f) in line.iter_mut().zip(&self.light[y * row..(y + 1) * row]) {
                *s = ((*s as u32 * f as u32 + 128) >> 8).min(255) as u8;
            }
        }
        if !self.glare.is_empty() {
            let w = row / 3;
            for (px, &g) in line.chunks_exact_mut(3).zip(&self.glare[y * w..(y + 1) * w]) {
                for s in px {
                    *s = s.saturating_add(g);
                }
            }
        }
    }

    /// Illumination, then a separable Gaussian blur (edges replicated), then noise, in two
    /// sweeps: each row is lit and blurred horizontally while in cache, and noise is added
    /// as the vertical pass writes the row. Weights sum to 256, so sums fit 16 bits.
    #[inline(always)]
    fn defocus(&mut self, rgb: &mut [u8], noise: Option<usize>) {
        let (w, h) = (self.width as usize, self.height as usize);
        let r = self.blur.len() - 1;
        let row = w * 3;
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.resize(rgb.len(), 0);
        let mut padded = vec![0u8; row + 6 * r];
        let mut acc = vec![0u16; row];
        let wt = self.blur.clone();
        for y in 0..h {
            let line = &mut padded[3 * r..3 * r + row];
            line.copy_from_slice(&rgb[y * row..(y + 1) * row]);
            self.illuminate(line, y);
            let (first, last) = ([padded[3 * r], padded[3 * r + 1], padded[3 * r + 2]], {
                let e = 3 * r + row - 3;
                [padded[e], padded[e + 1], padded[e + 2]]
            });
            for k in 0..r {
                padded[3 * k..3 * k + 3].copy_from_slice(&first);
                padded[3 * r + row + 3 * k..3 * r + row + 3 * k + 3].copy_from_slice(&last);
            }
            for (a, &c) in acc.iter_mut().zip(&padded[3 * r..3 * r + row]) {
                *a = wt[0] * c as u16 + 128;
            }
            for (k, &wk) in wt.iter().enumerate().skip(1) {
                let left = &padded[3 * (r - k)..3 * (r - k) + row];
                let right = &padded[3 * (r + k)..3 * (r + k) + row];
                for ((a, &l), &q) in acc.iter_mut().zip(left).zip(right) {
                    *a += wk * (l as u16 + q as u16);
                }
            }
            for (o, &a) in scratch[y * row..(y + 1) * row].iter_mut().zip(&acc) {
                *o = (a >> 8) as u8;
            }
        }
        for y in 0..h {
            for (a, &c) in acc.iter_mut().zip(&scratch[y * row..(y + 1) * row]) {
                *a = wt[0] * c as u16 + 128;
            }
            for (k, &wk) in wt.iter().enumerate().skip(1) {
                let (up, down) = (y.saturating_sub(k), (y + k).min(h - 1));
                let ru = &scratch[up * row..(up + 1) * row];
                let rd = &scratch[down * row..(down + 1) * row];
                for ((a, &u), &d) in acc.iter_mut().zip(ru).zip(rd) {
                    *a += wk * (u as u16 + d as u16);
                }
            }
            let out = &mut rgb[y * row..(y + 1) * row];
            for (o, &a) in out.iter_mut().zip(&acc) {
                *o = (a >> 8) as u8;
            }
            if let Some(n) = noise {
                add_noise(out, &self.noise[n + y * row..n + (y + 1) * row]);
            }
        }
        self.scratch = scratch;
    }

    /// Zero-mean Gaussian noise of `noise_sigma` levels on every sample: the offset of
    /// this frame into the noise field, or `None` without noise. The field of independent
    /// draws (Box-Muller from the seed) is made once per seed; each frame reads it from its
    /// own offset, so the hot loop is one saturating add per sample.
    fn noise_for(&mut self, samples: usize, seed: u64, index: u64) -> Option<usize> {
        let sigma = self.params.noise_sigma;
        if sigma <= 0.0 {
            return None;
        }
        if self.noise_seed != Some(seed) {
            let n = samples + NOISE_OFFSETS;
            let mut field = Vec::with_capacity(n + 1);
            let mut k = 0u64;
            while field.len() < n {
                let (a, b) = (mix(seed ^ 0x006e_6f69_7365, k), mix(seed ^ 0x006e_6f69_7365, k + 1));
                k += 2;
                let u1 = ((a >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
                let u2 = (b >> 11) as f64 / (1u64 << 53) as f64;
                let radius = sigma * (-2.0 * u1.ln()).sqrt();
                let angle = std::f64::consts::TAU * u2;
                field.push((radius * angle.cos()).round() as i16);
                field.push((radius * angle.sin()).round() as i16);
            }
            field.truncate(n);
            self.noise = field;
            self.noise_seed = Some(seed);
        }
        Some((mix(seed, index) % NOISE_OFFSETS as u64) as usize)
    }
}

/// Adds `noise` (levels) to `line`, saturating at 0 and 255.
#[inline(always)]
fn add_noise(line: &mut [u8], noise: &[i16]) {
    for (s, &n) in line.iter_mut().zip(noise) {
        *s = (*s as i16 + n).clamp(0, 255) as u8;
    }
}

/// Encodes as JPEG at `quality` and decodes again, as a compressing camera or link does.
fn jpeg_round_trip(rgb: &mut Vec<u8>, width: u32, height: u32, quality: u8) {
    let mut bytes = Vec::new();
    let encoded = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality).encode(
        rgb,
        width,
        height,
        image::ColorType::Rgb8,
    );
    // Both steps work on a well-formed buffer of the right size; on the impossible
    // failure the frame stays uncompressed rather than lost.
    if encoded.is_ok()
        && let Ok(img) = image::load_from_memory_with_format(&bytes, image::ImageFormat::Jpeg)
    {
        *rgb = img.to_rgb8().into_raw();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(w: u32, h: u32, level: u8) -> RenderedFrame {
        RenderedFrame {
            width: w,
            height: h,
            rgb: vec![level; (w * h * 3) as usize],
            robots: vec![],
            discs: vec![],
        }
    }

    fn mean_sd(v: &[u8]) -> (f64, f64) {
        let n = v.len() as f64;
        let m = v.iter().map(|&x| x as f64).sum::<f64>() / n;
        (m, (v.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>() / n).sqrt())
    }

    #[test]
    fn noise_has_the_asked_sigma_and_no_bias() {
        let mut d = FrameDegrader::new(
            Degradations {
                noise_sigma: 5.0,
                ..Default::default()
            },
            320,
            240,
        );
        let mut f = grey(320, 240, 128);
        d.degrade(&mut f, 1, 0);
        let (m, sd) = mean_sd(&f.rgb);
        assert!((m - 128.0).abs() < 0.05 && (sd - 5.0).abs() < 0.1, "mean {m} sd {sd}");
        let mut g = grey(320, 240, 128);
        d.degrade(&mut g, 1, 1);
        assert_ne!(f.rgb, g.rgb, "each frame its own noise");
        let mut h = grey(320, 240, 128);
        d.degrade(&mut h, 1, 0);
        assert_eq!(f.rgb, h.rgb, "same seed and frame, same noise");
    }

    #[test]
    fn blur_keeps_brightness_and_spreads_an_edge() {
        let w = blur_weights(1.0);
        assert_eq!(w[0] + 2 * w[1..].iter().sum::<u16>(), 256);
        let mut d = FrameDegrader::new(
            Degradations {
                blur_sigma: 1.0,
                ..Default::default()
            },
            64,
            8,
        );
        let mut f = grey(64, 8, 0);
        for y in 0..8 {
            for x in 32..64 {
                f.rgb[(y * 64 + x) * 3..(y * 64 + x) * 3 + 3].fill(200);
            }
        }
        let before: u32 = f.rgb.iter().map(|&v| v as u32).sum();
        d.degrade(&mut f, 0, 0);
        let after: u32 = f.rgb.iter().map(|&v| v as u32).sum();
        assert!(before.abs_diff(after) < before / 200, "{before} vs {after}");
        let at = |x: usize| f.rgb[(4 * 64 + x) * 3];
        assert!(
            at(31) > 10 && at(31) < 100 && at(32) > 100 && at(32) < 190,
            "{} {}",
            at(31),
            at(32)
        );
        assert_eq!((at(0), at(63)), (0, 200));
    }

    #[test]
    fn vignetting_darkens_corners_not_the_centre() {
        let mut d = FrameDegrader::new(
            Degradations {
                vignetting: 0.3,
                ..Default::default()
            },
            101,
            81,
        );
        let mut f = grey(101, 81, 200);
        d.degrade(&mut f, 0, 0);
        assert_eq!(f.rgb[(40 * 101 + 50) * 3], 200);
        assert_eq!(f.rgb[0], 140);
    }

    #[test]
    fn jpeg_round_trip_stays_close() {
        let mut d = FrameDegrader::new(
            Degradations {
                jpeg_quality: Some(50),
                ..Default::default()
            },
            64,
            48,
        );
        let mut f = grey(64, 48, 90);
        d.degrade(&mut f, 0, 0);
        assert_eq!(f.rgb.len(), 64 * 48 * 3);
        assert!(f.rgb.iter().all(|&v| v.abs_diff(90) <= 3));
    }
}
