//! The captured frames as an animated `video.gif` (the `image` crate's GIF encoder,
//! looping, one delay per frame), encoded frame by frame as they come, so that a long run
//! never holds its frames.

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, RgbaImage};
use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

fn other(e: impl std::fmt::Display) -> io::Error {
    io::Error::other(e.to_string())
}

/// `video.gif` being written: under its temporary name until [`GifStream::finish`].
pub struct GifStream {
    encoder: GifEncoder<BufWriter<File>>,
    partial: omni_logs::files::PartialFile,
    size: (u32, u32),
    delay_ms: u32,
}

impl GifStream {
    /// Starts `dir/video.gif` for frames of `w x h` shown `delay_ms` each.
    pub fn create(dir: &Path, w: u32, h: u32, delay_ms: u32) -> io::Result<Self> {
        let partial = omni_logs::files::PartialFile::new(&dir.join("video.gif"));
        let file = BufWriter::new(File::create(partial.partial())?);
        let mut encoder = GifEncoder::new_with_speed(file, 20);
        encoder.set_repeat(Repeat::Infinite).map_err(other)?;
        Ok(Self {
            encoder,
            partial,
            size: (w, h),
            delay_ms,
        })
    }

    /// Encodes the next frame (RGBA8).
    pub fn push(&mut self, rgba: Vec<u8>) -> io::Result<()> {
        let img =
            RgbaImage::from_raw(self.size.0, self.size.1, rgba).ok_or_else(|| other("frame of the wrong size"))?;
        self.encoder
            .encode_frame(Frame::from_parts(
                img,
                0,
                0,
                Delay::from_numer_denom_ms(self.delay_ms, 1),
            ))
            .map_err(other)
    }

    /// Closes the file and moves it to its name.
    pub fn finish(self) -> io::Result<PathBuf> {
        let Self { encoder, partial, .. } = self;
        // Dropped, the encoder writes the GIF's trailer and its buffer flushes.
        drop(encoder);
        partial.commit()
    }
}

/// `last_frame.png` of `rgba` (`w x h`) in `dir`.
pub fn write_last_frame(dir: &Path, rgba: &[u8], w: u32, h: u32) -> io::Result<PathBuf> {
    let png = dir.join("last_frame.png");
    let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    image::save_buffer(&png, &rgb, w, h, image::ColorType::Rgb8).map_err(other)?;
    Ok(png)
}

/// Writes `frames` (RGBA8, `w x h`, in order) shown `delay_ms` each into `dir` as
/// `last_frame.png` and `video.gif`; returns the files written.
pub fn write(dir: &Path, frames: &[Vec<u8>], w: u32, h: u32, delay_ms: u32) -> io::Result<Vec<PathBuf>> {
    let Some(last) = frames.last() else {
        return Ok(Vec::new());
    };
    let mut gif = GifStream::create(dir, w, h, delay_ms)?;
    for f in frames {
        gif.push(f.clone())?;
    }
    Ok(vec![write_last_frame(dir, last, w, h)?, gif.finish()?])
}
