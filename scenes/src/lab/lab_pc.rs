//! The lab PC at work: frames in, the tracker, poses out at the camera's rate, on its own
//! clock or (serving the twin as the world) on the world's, from its start to its stop.

use super::video_io::{FrameSource, SourceSpec, VideoIo};
use omni_logs::csv_writer::CsvWriter;
use omni_protocol::{CameraPose, RunCommand};
use omni_runner::external::{Arrival, WorldSocket};
use omni_runner::runner::lab_tracker::LabTracker;
use omni_vision::tracker::PixelFormat;
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Header of the lab PC's `tracker.csv`: one row per robot per frame tracked.
pub const LAB_TRACKER_HEADER: &str = "frame,exposed_at,sent_at,robot,x,y,psi";

/// What `omnitwin lab` reports at its end (`lab.json`, and printed).
#[derive(Clone, Debug, Default, Serialize)]
pub struct LabReport {
    /// Frames read.
    pub frames: u64,
    /// Frames the tracker refused.
    pub refused: u64,
    /// Frames read too late for their exposure time on the world's clock (`--world`),
    /// skipped to keep up.
    pub skipped: u64,
    /// Starts of the world that this lab PC tracked for (`--world`; a reset makes more).
    pub episodes: u64,
    /// Poses sent, per robot (from 1).
    pub poses_sent: Vec<u64>,
    /// The frame rate used (Hz).
    pub rate_hz: f64,
    /// Mean wall time of tracking one frame (ms).
    pub track_ms_mean: f64,
}

/// How a pass over the source ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PassEnd {
    /// The source (or `--frames`) ended.
    Source,
    /// The world's stop.
    Stopped,
    /// The world's reset: the source starts over at the next start.
    Reset,
}

/// What the lab PC is to do, from its command line.
#[derive(Clone, Debug)]
pub struct LabPcPlan {
    /// Serve `omnitwin world --camera outside`: run time from its start, to its stop.
    pub world: bool,
    /// Send the robots the run's start first and its stop at the end.
    pub start: bool,
    /// Stop after this many frames.
    pub frames: Option<u64>,
    /// With `world`: how long to wait for its start (s).
    pub wait_s: f64,
    /// Where `tracker.csv` goes.
    pub log: PathBuf,
}

/// The lab PC at work: its tracker, its socket and what it counted.
pub struct LabPc {
    tracker: LabTracker,
    socket: WorldSocket,
    rate: f64,
    pace: bool,
    report: LabReport,
    tracking_s: f64,
}

impl LabPc {
    /// A lab PC of `robots` robots that tracks with `tracker` and sends on `socket`,
    /// `rate` frames per second, waiting for each frame's time if `pace`.
    pub fn new(tracker: LabTracker, socket: WorldSocket, rate: f64, pace: bool, robots: usize) -> Self {
        Self {
            tracker,
            socket,
            rate,
            pace,
            report: LabReport {
                poses_sent: vec![0; robots],
                rate_hz: rate,
                ..Default::default()
            },
            tracking_s: 0.0,
        }
    }

    /// Passes over the source until it ends or (`--world`) the world stops; each reset
    /// of the world rewinds the source for its next start.
    pub fn run(
        &mut self,
        (io, source): (&dyn VideoIo, &mut Box<dyn FrameSource>),
        spec: &SourceSpec,
        args: &LabPcPlan,
    ) -> Result<LabReport, String> {
        let path = &args.log;
        let named = |e: std::io::Error| format!("{}: {e}", path.display());
        let mut log = CsvWriter::create(path, LAB_TRACKER_HEADER).map_err(named)?;
        let robots = self.report.poses_sent.len();
        loop {
            let started = if args.world {
                self.wait_for_start(args.wait_s)?
            } else {
                Instant::now()
            };
            if args.start {
                (0..robots).for_each(|r| self.socket.send_run(r, RunCommand::Start, 0.0));
            }
            let end = self
                .pass(source.as_mut(), &mut log, args, started)
                .map_err(|e| e.to_string())?;
            if args.start {
                let at = started.elapsed().as_secs_f64();
                (0..robots).for_each(|r| self.socket.send_run(r, RunCommand::Stop, at));
            }
            if end != PassEnd::Reset {
                break;
            }
            *source = io.open(spec).map_err(|e| format!("--video {e}"))?;
        }
        log.finish().map_err(named)?;
        self.report.track_ms_mean = 1000.0 * self.tracking_s / self.report.frames.max(1) as f64;
        Ok(std::mem::take(&mut self.report))
    }

    /// Waits up to `wait` s for the world's start; returns the run's epoch, from the
    /// start's own run time (so a lab PC that joins late takes the world's clock).
    fn wait_for_start(&mut self, wait: f64) -> Result<Instant, String> {
        let give_up = Instant::now() + Duration::from_secs_f64(wait);
        let listen = self.socket.local_addr().map_or_else(|_| "?".into(), |a| a.to_string());
        while Instant::now() < give_up {
            let mut start = None;
            let poll = (Instant::now() + Duration::from_millis(20)).min(give_up);
            self.socket
                .receive_until(poll, |a, _| {
                    if let Arrival::Run { control } = a
                        && control.command == RunCommand::Start
                    {
                        start.get_or_insert(control.run_time_zero(Instant::now()));
                    }
                })
                .map_err(|e| format!("{listen}: {e}"))?;
            if let Some(epoch) = start {
                self.socket.restart_clock(epoch);
                self.report.episodes += 1;
                return Ok(epoch);
            }
        }
        Err(format!(
            "no start from the world on {listen} within {wait} s: is `omnitwin world --camera outside` running with the same --base-port and --run?"
        ))
    }

    /// Reads, tracks and sends until the source ends (or `args.frames`), or the world's
    /// stop or reset; frame k of a file is exposed at k over the rate (run time), a
    /// camera's when it was read.
    fn pass(
        &mut self,
        source: &mut dyn FrameSource,
        log: &mut CsvWriter,
        args: &LabPcPlan,
        started: Instant,
    ) -> std::io::Result<PassEnd> {
        let now = || started.elapsed().as_secs_f64();
        let mut k = 0u64;
        while args.frames.is_none_or(|max| self.report.frames < max) {
            let due = k as f64 / self.rate;
            // A file waits for its frame's time; a camera's frames come on their own.
            let deadline = if self.pace {
                started + Duration::from_secs_f64(due)
            } else {
                Instant::now()
            };
            if let Some(end) = self.listen_until(deadline)? {
                return Ok(end);
            }
            let live = source.live();
            let Some((bgr, w, h)) = source.next_frame().map_err(std::io::Error::other)? else {
                return Ok(PassEnd::Source);
            };
            k += 1;
            // On the world's clock a frame read a period late is one the robots are
            // past: skipped, so that the poses keep up with the run.
            if args.world && !live && now() - due > 1.0 / self.rate {
                self.report.skipped += 1;
                continue;
            }
            let exposed_at = if live { now() } else { due };
            self.report.frames += 1;
            let began = Instant::now();
            let seen = self.tracker.poses(bgr, w, h, PixelFormat::Bgr8);
            self.tracking_s += began.elapsed().as_secs_f64();
            let Ok(seen) = seen else {
                self.report.refused += 1;
                continue;
            };
            for (i, pose) in seen.iter().enumerate() {
                let Some(p) = pose else { continue };
                let sent_at = now();
                self.socket.send_pose(CameraPose {
                    robot: i as u16,
                    frame: (k - 1).min(u32::MAX as u64) as u32,
                    exposed_at,
                    x: p.x,
                    y: p.y,
                    psi: p.psi,
                    sent_at,
                });
                self.report.poses_sent[i] += 1;
                log_pose(log, k - 1, exposed_at, sent_at, i, p)?;
            }
        }
        Ok(PassEnd::Source)
    }

    /// Waits until `deadline` for run control; the world's stop or reset ends the pass.
    fn listen_until(&mut self, deadline: Instant) -> std::io::Result<Option<PassEnd>> {
        let mut end = None;
        self.socket.receive_until(deadline, |a, _| match a {
            Arrival::Run { control } if control.command == RunCommand::Stop => {
                end.get_or_insert(PassEnd::Stopped);
            }
            Arrival::Run { control } if control.command == RunCommand::Reset => {
                end.get_or_insert(PassEnd::Reset);
            }
            _ => {}
        })?;
        Ok(end)
    }
}

fn log_pose(
    log: &mut CsvWriter,
    frame: u64,
    exposed_at: f64,
    sent_at: f64,
    robot: usize,
    p: &omni_controllers::Pose2,
) -> std::io::Result<()> {
    log.u(frame);
    log.f(exposed_at);
    log.f(sent_at);
    log.u(robot as u64 + 1);
    log.f(p.x);
    log.f(p.y);
    log.f(p.psi);
    log.end()
}
