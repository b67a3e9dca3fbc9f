//! The captured frames as `video.mp4`: H.264 through the system's `ffmpeg` (installed by
//! `make setup`), encoded on one thread with FFmpeg's bit-exact flags so that the same
//! run gives the same bytes.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The encoder program: `ffmpeg` on the `PATH`, or `OMNI_FFMPEG`.
fn program() -> String {
    std::env::var("OMNI_FFMPEG").unwrap_or_else(|_| "ffmpeg".into())
}

/// Encodes `frames` (RGBA8, `w x h`, in order) at `fps` frames per second into
/// `dir/video.mp4`; `Ok(None)` when no `ffmpeg` is installed (the GIF stands alone then).
/// The file appears whole or not at all.
pub fn write(dir: &Path, frames: &[Vec<u8>], w: u32, h: u32, fps: f64) -> io::Result<Option<PathBuf>> {
    if frames.is_empty() {
        return Ok(None);
    }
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
    let fed = {
        let mut stdin = child.stdin.take().expect("piped");
        frames.iter().try_for_each(|f| stdin.write_all(f))
    };
    let out = child.wait_with_output()?;
    // Dropped uncommitted, the partial file goes with the error.
    if !out.status.success() || fed.is_err() {
        return Err(io::Error::other(format!(
            "{}: ffmpeg failed ({}): {}",
            path.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    partial.commit().map(Some)
}
