//! Frames through OpenCV's video input and output: a V4L2 camera, a video file or an
//! image sequence in; rendered frames out as a Motion-JPEG AVI (OpenCV's own encoder, so
//! no codec library is needed to write or read it). Reached only through
//! [`super::video_io`], from the `omnitwin-lab` program that registers it.

use super::video_io::{BgrFrame, FrameSource, SourceSpec, VideoIo};
use opencv::core::{Mat, Size, Vec3b};
use opencv::prelude::*;
use opencv::{imgproc, videoio};
use std::path::Path;

/// An open source of frames.
pub struct VideoSource {
    capture: videoio::VideoCapture,
    frame: Mat,
    /// Frames per second the source declares (0 when it declares none).
    declared_rate: f64,
    /// Whether frames arrive on their own clock (a camera) rather than on demand (a file).
    live: bool,
}

/// OpenCV's videoio as the lab's video input and output.
pub struct OpenCvVideo;

/// Makes OpenCV's videoio this program's video input and output (`omnitwin-lab`'s main).
pub fn register() {
    super::video_io::register(Box::new(OpenCvVideo));
}

impl VideoIo for OpenCvVideo {
    fn open(&self, spec: &SourceSpec) -> Result<Box<dyn FrameSource>, String> {
        Ok(Box::new(VideoSource::open(spec)?))
    }

    fn write_video(&self, path: &Path, frames: &[Vec<u8>], width: u32, height: u32, rate: f64) -> Result<(), String> {
        write_video(path, frames, width, height, rate)
    }
}

impl FrameSource for VideoSource {
    fn next_frame(&mut self) -> Result<Option<BgrFrame<'_>>, String> {
        VideoSource::next_frame(self)
    }

    fn declared_rate(&self) -> f64 {
        self.declared_rate
    }

    fn live(&self) -> bool {
        self.live
    }
}

impl VideoSource {
    /// Opens `spec`; the error names it and says why.
    pub fn open(spec: &SourceSpec) -> Result<Self, String> {
        let (capture, name, live) = match spec {
            SourceSpec::Camera(s) => {
                let c = match s.parse::<i32>() {
                    Ok(i) => videoio::VideoCapture::new(i, videoio::CAP_V4L2),
                    Err(_) => videoio::VideoCapture::from_file(s, videoio::CAP_V4L2),
                };
                (c, s, true)
            }
            SourceSpec::File(s) => {
                if !s.contains('%') && Path::new(s).is_dir() {
                    return Err(format!(
                        "{s}: is a folder; give a video file in it, or its frames as an image sequence such as {}",
                        Path::new(s).join("frame_%05d.png").display()
                    ));
                }
                if !s.contains('%') && !Path::new(s).is_file() {
                    return Err(format!(
                        "{s}: no such file (a video file, or an image sequence as frame_%05d.png)"
                    ));
                }
                (videoio::VideoCapture::from_file(s, videoio::CAP_ANY), s, false)
            }
        };
        let capture = capture.map_err(|e| format!("{name}: {e}"))?;
        if !capture.is_opened().unwrap_or(false) {
            return Err(format!("{name}: OpenCV's video input could not open it"));
        }
        let declared_rate = capture.get(videoio::CAP_PROP_FPS).unwrap_or(0.0);
        Ok(Self {
            capture,
            frame: Mat::default(),
            declared_rate: if declared_rate.is_finite() && declared_rate > 0.0 {
                declared_rate
            } else {
                0.0
            },
            live,
        })
    }

    /// The next frame as tightly packed BGR bytes with its width and height, `None` at the
    /// end of a file.
    pub fn next_frame(&mut self) -> Result<Option<BgrFrame<'_>>, String> {
        match self.capture.read(&mut self.frame) {
            Ok(true) if !self.frame.empty() => {}
            Ok(_) => return Ok(None),
            Err(e) => return Err(e.to_string()),
        }
        if self.frame.typ() != opencv::core::CV_8UC3 || !self.frame.is_continuous() {
            return Err(format!(
                "a frame of type {} (8-bit, 3 channels expected)",
                self.frame.typ()
            ));
        }
        let (w, h) = (self.frame.cols() as u32, self.frame.rows() as u32);
        let bytes = self.frame.data_bytes().map_err(|e| e.to_string())?;
        Ok(Some((bytes, w, h)))
    }
}

/// Writes RGB frames (each `width` x `height`) as a Motion-JPEG AVI at `rate` frames a
/// second to `path`.
pub fn write_video(path: &Path, frames: &[Vec<u8>], width: u32, height: u32, rate: f64) -> Result<(), String> {
    let name = path.display().to_string();
    let fail = |e: opencv::Error| format!("{name}: {e}");
    let fourcc = videoio::VideoWriter::fourcc('M', 'J', 'P', 'G').map_err(fail)?;
    let size = Size::new(width as i32, height as i32);
    let mut writer = videoio::VideoWriter::new(&name, fourcc, rate, size, true).map_err(fail)?;
    if !writer.is_opened().map_err(fail)? {
        return Err(format!(
            "{name}: OpenCV's video output could not open it (an .avi name?)"
        ));
    }
    let _ = writer.set(videoio::VIDEOWRITER_PROP_QUALITY, 95.0);
    let mut bgr = Mat::default();
    for rgb in frames {
        let frame = Mat::new_rows_cols_with_bytes::<Vec3b>(height as i32, width as i32, rgb).map_err(fail)?;
        imgproc::cvt_color(&frame, &mut bgr, imgproc::COLOR_RGB2BGR, 0).map_err(fail)?;
        writer.write(&bgr).map_err(fail)?;
    }
    writer.release().map_err(fail)
}
