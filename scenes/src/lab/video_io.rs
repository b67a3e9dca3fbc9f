//! The lab's video input and output as a small trait, registered by the program that
//! links a video library: OpenCV's videoio (`video`) is registered by `omnitwin-lab`, so
//! that `omnitwin` itself never loads OpenCV's video and image-file libraries (GDAL,
//! FFmpeg, GStreamer: a fifth of a second at every start), and hands the commands that
//! need them to `omnitwin-lab` unchanged.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::OnceLock;

/// Where frames come from, as the user names it.
#[derive(Clone, Debug, PartialEq)]
pub enum SourceSpec {
    /// A camera by its index (`0`) or device (`/dev/video0`), through V4L2.
    Camera(String),
    /// A video file, or an image sequence by a `printf` pattern (`frame_%05d.png`).
    File(String),
}

impl SourceSpec {
    /// `0`, `/dev/video2`: a camera; anything else a file or pattern.
    pub fn parse(spec: &str) -> Self {
        if spec.parse::<u32>().is_ok() || spec.starts_with("/dev/video") {
            Self::Camera(spec.to_string())
        } else {
            Self::File(spec.to_string())
        }
    }
}

/// A frame of a [`FrameSource`]: tightly packed BGR bytes, width and height (px).
pub type BgrFrame<'a> = (&'a [u8], u32, u32);

/// An open source of frames: a camera, a video file, an image sequence.
pub trait FrameSource {
    /// The next frame, `None` at the end of a file.
    fn next_frame(&mut self) -> Result<Option<BgrFrame<'_>>, String>;
    /// Frames per second the source declares (0 when it declares none).
    fn declared_rate(&self) -> f64;
    /// Whether frames arrive on their own clock (a camera) rather than on demand (a file).
    fn live(&self) -> bool;
}

/// Video in and out.
pub trait VideoIo: Send + Sync {
    /// Opens `spec`; the error names it and says why.
    fn open(&self, spec: &SourceSpec) -> Result<Box<dyn FrameSource>, String>;
    /// Writes RGB frames (each `width` x `height`) as a video at `rate` frames a second.
    fn write_video(&self, path: &Path, frames: &[Vec<u8>], width: u32, height: u32, rate: f64) -> Result<(), String>;
}

static VIDEO: OnceLock<Box<dyn VideoIo>> = OnceLock::new();

/// Makes `io` this program's video input and output (the first registration stays).
pub fn register(io: Box<dyn VideoIo>) {
    let _ = VIDEO.set(io);
}

/// This program's video input and output, if it links one.
pub fn registered() -> Option<&'static dyn VideoIo> {
    VIDEO.get().map(|b| b.as_ref())
}

/// The program that has the video libraries: `omnitwin-lab` beside this one, else on the
/// `PATH`.
pub const LAB_PROGRAM: &str = "omnitwin-lab";

/// Runs this very command line in [`LAB_PROGRAM`] (on success it replaces this process);
/// `what` names the command for the error when it cannot be found.
pub fn hand_over(what: &str) -> ExitCode {
    use std::os::unix::process::CommandExt;
    let beside = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(|d| d.join(LAB_PROGRAM)))
        .filter(|p| p.is_file());
    let program: PathBuf = beside.unwrap_or_else(|| PathBuf::from(LAB_PROGRAM));
    let args: Vec<OsString> = std::env::args_os().skip(1).collect();
    let e = std::process::Command::new(&program).args(&args).exec();
    eprintln!(
        "error: {what} reads or writes video through OpenCV, which `{LAB_PROGRAM}` links and this program does not; `{}` did not start ({e}): build it (`cargo build --bin {LAB_PROGRAM}`) beside this program or put it on the PATH",
        program.display()
    );
    ExitCode::from(2)
}
