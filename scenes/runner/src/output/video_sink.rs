//! Where a rendered run's frames go as they come: `video.gif` encoded frame by frame on a
//! thread of its own (the GIF encoder is the slowest part of a rendered run), `video.mp4`
//! (with FFmpeg, in its own process), and the last frame kept for `last_frame.png`; at
//! most a few frames are held, so memory does not grow with the run.

use super::WrittenVideos;
use super::mp4::Mp4Stream;
use super::video::{GifStream, write_last_frame};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::Instant;

/// The GIF's encoder thread: frames in; the file and its encoding time (s) back.
type GifThread = (SyncSender<Vec<u8>>, JoinHandle<io::Result<(PathBuf, f64)>>);

/// Frames waiting for the GIF encoder at most: the render waits beyond that.
const QUEUED_FRAMES: usize = 4;

/// The encoders of one run's frames.
pub struct VideoSink {
    dir: PathBuf,
    size: (u32, u32),
    gif: Option<GifThread>,
    mp4: Option<Mp4Stream>,
    last: Option<Vec<u8>>,
    /// Wall time spent handing FFmpeg its frames and waiting for it to finish (s).
    mp4_s: f64,
}

impl VideoSink {
    /// Encoders for frames of `w x h` every `every` s of simulated time into `dir`; without
    /// FFmpeg there is no MP4, and it says so.
    pub fn open(dir: &Path, w: u32, h: u32, every: f64) -> io::Result<Self> {
        let mut gif = GifStream::create(dir, w, h, (every * 1000.0).round() as u32)?;
        let (send, frames) = sync_channel::<Vec<u8>>(QUEUED_FRAMES);
        let encoder = std::thread::Builder::new().name("gif-encoder".into()).spawn(move || {
            let mut busy = 0.0;
            for f in frames {
                let t = Instant::now();
                gif.push(f)?;
                busy += t.elapsed().as_secs_f64();
            }
            let t = Instant::now();
            let path = gif.finish()?;
            Ok((path, busy + t.elapsed().as_secs_f64()))
        })?;
        let mp4 = Mp4Stream::create(dir, w, h, 1.0 / every)?;
        if mp4.is_none() {
            eprintln!("video.mp4 not written: no ffmpeg on the PATH (`make setup` installs it)");
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            size: (w, h),
            gif: Some((send, encoder)),
            mp4,
            last: None,
            mp4_s: 0.0,
        })
    }

    /// The next frame (RGBA8), on its way to the encoders.
    pub fn take(&mut self, rgba: Vec<u8>) -> io::Result<()> {
        let t = Instant::now();
        if let Some(m) = self.mp4.as_mut() {
            m.push(&rgba);
        }
        self.mp4_s += t.elapsed().as_secs_f64();
        self.last = Some(rgba.clone());
        let Some((send, _)) = &self.gif else { return Ok(()) };
        if send.send(rgba).is_err() {
            // The encoder stopped on an error: it is reported at the end.
            self.gif.take().map(|(_, thread)| thread.join());
            return Err(io::Error::other("the GIF encoder stopped"));
        }
        Ok(())
    }

    /// Closes the videos and writes `last_frame.png`. An error when no frame came.
    pub fn finish(mut self) -> io::Result<WrittenVideos> {
        let gif = self.gif.take().map(|(send, thread)| {
            drop(send);
            thread
                .join()
                .unwrap_or_else(|_| Err(io::Error::other("the GIF encoder panicked")))
        });
        let Some(last) = self.last.take() else {
            return Err(io::Error::other("no frame came back from the renderer"));
        };
        let mut files = vec![write_last_frame(&self.dir, &last, self.size.0, self.size.1)?];
        let mut encoded = Vec::new();
        if let Some(g) = gif {
            let (path, seconds) = g?;
            encoded.push((path.clone(), seconds));
            files.push(path);
        }
        if let Some(m) = self.mp4.take() {
            let t = Instant::now();
            let path = m.finish()?;
            encoded.push((path.clone(), self.mp4_s + t.elapsed().as_secs_f64()));
            files.push(path);
        }
        Ok(WrittenVideos { files, encoded })
    }
}
