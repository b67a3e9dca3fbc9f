//! The captured frames as files: `last_frame.png` and an animated `video.gif` (the
//! `image` crate's GIF encoder, looping, one delay per frame).

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, RgbaImage};
use std::io;
use std::path::{Path, PathBuf};

fn other(e: impl std::fmt::Display) -> io::Error {
    io::Error::other(e.to_string())
}

/// Writes `frames` (RGBA8, `w x h`, in order) shown `delay_ms` each into `dir`; returns
/// the files written.
pub fn write(dir: &Path, frames: &[Vec<u8>], w: u32, h: u32, delay_ms: u32) -> io::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let Some(last) = frames.last() else {
        return Ok(written);
    };
    let png = dir.join("last_frame.png");
    let rgb: Vec<u8> = last.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    image::save_buffer(&png, &rgb, w, h, image::ColorType::Rgb8).map_err(other)?;
    written.push(png);
    let gif = dir.join("video.gif");
    let partial = omni_logs::files::PartialFile::new(&gif);
    {
        let file = std::io::BufWriter::new(std::fs::File::create(partial.partial())?);
        let mut encoder = GifEncoder::new_with_speed(file, 20);
        encoder.set_repeat(Repeat::Infinite).map_err(other)?;
        for f in frames {
            let img = RgbaImage::from_raw(w, h, f.clone()).ok_or_else(|| other("frame of the wrong size"))?;
            encoder
                .encode_frame(Frame::from_parts(img, 0, 0, Delay::from_numer_denom_ms(delay_ms, 1)))
                .map_err(other)?;
        }
    }
    written.push(partial.commit()?);
    Ok(written)
}
