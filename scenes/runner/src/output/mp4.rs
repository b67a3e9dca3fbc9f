//! The captured frames as `video.mp4`: H.264 through the system's `ffmpeg` (installed by
//! `make setup`), encoded on one thread with FFmpeg's bit-exact flags so that the same
//! run gives the same bytes.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

/// The encoder program: `ffmpeg` on the `PATH`, or `OMNI_FFMPEG`.
fn program() -> String {
    std::env::var("OMNI_FFMPEG").unwrap_or_else(|_| "ffmpeg".into())
}

/// `video.mp4` being encoded by FFmpeg as the frames come (RGBA8 on its standard input).
pub struct Mp4Stream {
    child: Child,
    stdin: Option<ChildStdin>,
    partial: omni_logs::files::PartialFile,
    path: PathBuf,
    /// The first write that failed (FFmpeg gone): its stderr says why at the end.
    broken: bool,
}

impl Mp4Stream {
    /// Starts `dir/video.mp4` for frames of `w x h` at `fps` frames per second; `Ok(None)`
    /// when no `ffmpeg` is installed (the GIF stands alone then).
    pub fn create(dir: &Path, w: u32, h: u32, fps: f64) -> io::Result<Option<Self>> {
        let path = dir.join("video.mp4");
        let partial = omni_logs::files::PartialFile::new(&path);
        let spawned = Command::new(program())
            .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgba", "-s", &format!("{w}x{h}")])
            .args(["-framerate", &format!("{fps}"), "-i", "-"])
            // yuv420p wants even sides; one thread and bit-exact flags keep the bytes the same.
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-an", "-c:v", "libx264"])
            .args([
                "-preset", "medium", "-crf", "23", "-pix_fmt", "yuv420p", "-threads", "1",
            ])
            .args(["-fflags", "+bitexact", "-flags", "+bitexact", "-map_metadata", "-1"])
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(partial.partial())
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn();
        let mut child = match spawned {
            Ok(c) => c,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e),
        };
        let stdin = child.stdin.take();
        Ok(Some(Self {
            child,
            stdin,
            partial,
            path,
            broken: false,
        }))
    }

    /// Hands FFmpeg the next frame (RGBA8).
    pub fn push(&mut self, rgba: &[u8]) {
        if let Some(stdin) = self.stdin.as_mut()
            && stdin.write_all(rgba).is_err()
        {
            // FFmpeg stopped reading; its exit status and stderr say why at the end.
            self.broken = true;
            self.stdin = None;
        }
    }

    /// Waits for FFmpeg to finish the file and moves it to its name; the error holds
    /// FFmpeg's own words.
    pub fn finish(mut self) -> io::Result<PathBuf> {
        drop(self.stdin.take());
        let out = self.child.wait_with_output()?;
        // Dropped uncommitted, the partial file goes with the error.
        if !out.status.success() || self.broken {
            return Err(io::Error::other(format!(
                "{}: ffmpeg failed ({}): {}",
                self.path.display(),
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        self.partial.commit()
    }
}
