//! A frame as JPEG (the `jpeg-encoder` crate: pure Rust, as fast as libjpeg-turbo here):
//! the lab PC's frames kept for the viewers. Not OpenCV's `imencode`, whose image-file
//! library loads GDAL and a hundred more at every start of a program that links it.

use jpeg_encoder::{ColorType, Encoder};

/// `rgb` (RGB8, row-major, `width x height`) as a baseline JPEG of `quality` (1 to 100).
pub fn encode_jpeg(rgb: &[u8], width: u32, height: u32, quality: u8) -> Result<Vec<u8>, String> {
    let (w, h) = (width as usize, height as usize);
    let too_big = |_| format!("a {width}x{height} frame is larger than a JPEG holds (65535 px a side)");
    let (w16, h16) = (
        u16::try_from(width).map_err(too_big)?,
        u16::try_from(height).map_err(too_big)?,
    );
    if w == 0 || h == 0 || rgb.len() != w * h * 3 {
        return Err(format!("{} bytes are not a {width}x{height} RGB8 frame", rgb.len()));
    }
    let mut out = Vec::with_capacity(rgb.len() / 8);
    Encoder::new(&mut out, quality.clamp(1, 100))
        .encode(rgb, w16, h16, ColorType::Rgb)
        .map_err(|e| format!("JPEG: {e}"))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_comes_back_as_jpeg_of_its_size_and_colours() {
        let (w, h) = (64u32, 48u32);
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        for px in rgb.chunks_exact_mut(3) {
            px.copy_from_slice(&[200, 30, 40]);
        }
        let jpeg = encode_jpeg(&rgb, w, h, 90).unwrap();
        assert_eq!(&jpeg[..2], &[0xFF, 0xD8]);
        let back = image::load_from_memory_with_format(&jpeg, image::ImageFormat::Jpeg)
            .unwrap()
            .to_rgb8();
        assert_eq!(back.dimensions(), (w, h));
        let px = back.get_pixel(30, 20).0;
        // The red frame stays red (not swapped to blue).
        assert!(
            (px[0] as i32 - 200).abs() < 8 && (px[2] as i32 - 40).abs() < 8,
            "{px:?}"
        );
        assert!(encode_jpeg(&rgb[1..], w, h, 90).unwrap_err().contains("not a 64x48"));
        assert!(encode_jpeg(&rgb, 70_000, 1, 90).unwrap_err().contains("65535"));
    }
}
