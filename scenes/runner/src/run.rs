//! Running a scene to its end: headless, rendered off-screen or shown in a window, its
//! logs, summary, figure and video written. The top of the runner: it chooses the app
//! (plain, rendering, windowed) and drives it; the plugins below know nothing of that.

use crate::runner::camera_archive::CameraArchive;
use crate::runner::dynamic_plant::DynamicLogs;
use crate::runner::recorder::Recorder;
use crate::runner::{
    Fidelity, RunError, RunOptions, RunReport, build_app, fault_injector, finish_run, lab_tracker, run_to_end,
};
#[cfg(feature = "render")]
use crate::runner::{VideoSettings, clock::SimClock, populate};
use bevy::prelude::*;
#[cfg(feature = "render")]
use bevy::time::TimeUpdateStrategy;
use omni_scene::Scene;
use std::path::Path;
use std::time::{Duration, Instant};

/// [`build_app`] with bevy's renderer drawing the run into an image (`render` feature).
#[cfg(feature = "render")]
pub fn build_render_app(
    scene: &Scene,
    fidelity: Fidelity,
    recorder: Option<Recorder>,
    video: VideoSettings,
) -> Result<App, RunError> {
    let mut app = App::new();
    app.add_plugins(crate::render::base_plugins())
        .add_plugins(crate::render::OffscreenPlugin { settings: video });
    populate(app, scene, fidelity, recorder)
}

/// Advances a rendering `app` to its end, `every` world steps per update, capturing the
/// frame of each update and handing each frame (RGBA8) to `take` in order as soon as it is
/// read back (the renderer returns them an update or two late, in any order); the first
/// error of `take` ends the run.
#[cfg(feature = "render")]
pub fn run_rendered(
    app: &mut App,
    every: u64,
    mut progress: impl FnMut(f64),
    mut take: impl FnMut(Vec<u8>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    use crate::render::{CaptureRequest, CapturedFrames};
    // The number of the next frame to hand on; those read back before it wait.
    let next = std::cell::Cell::new(0u64);
    let mut hand_on = |app: &App| -> std::io::Result<()> {
        let mut store = app.world().resource::<CapturedFrames>().0.lock().expect("frames");
        store.sort_by_key(|f| std::cmp::Reverse(f.0));
        while store.last().is_some_and(|f| f.0 == next.get()) {
            let (_, rgba) = store.pop().expect("just seen");
            next.set(next.get() + 1);
            take(rgba)?;
        }
        Ok(())
    };
    // Two updates without stepping first: the camera is spawned and its target prepared
    // on the GPU, so the first frame captured shows t = 0 rather than an empty texture.
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(0));
    app.update();
    app.update();
    let mut first = true;
    loop {
        let clock = *app.world().resource::<SimClock>();
        if clock.tick > clock.end {
            break;
        }
        // The first frame is the start; each later one follows `every` world steps.
        let n = if first {
            0
        } else {
            every.min(clock.end + 1 - clock.tick) as u32
        };
        first = false;
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(n));
        app.world_mut().resource_mut::<CaptureRequest>().now = true;
        app.update();
        hand_on(app)?;
        progress(clock.tick as f64 / (clock.end + 1) as f64);
    }
    // Read-back trails the render by an update or two.
    let wanted = app.world().resource::<CaptureRequest>().requested;
    app.insert_resource(TimeUpdateStrategy::FixedTimesteps(0));
    for _ in 0..10 {
        hand_on(app)?;
        if next.get() >= wanted {
            break;
        }
        app.update();
    }
    hand_on(app)
}

/// Runs `scene` at `opts.fidelity` and writes `poses.csv`, `agents.csv`,
/// `summary.json` and (optionally) `trajectories.png` into `opts.out_dir`.
pub fn run_scene(scene: &Scene, opts: &RunOptions) -> Result<RunReport, RunError> {
    let scene = prepare(scene, opts)?;
    let scene = scene.as_ref();
    let app = open_app(scene, opts)?;
    drive_to_end(app, scene, opts)
}

/// Checks `scene` can run at `opts.fidelity`, creates the output folder (clearing what an
/// interrupted run left half-written) and returns the scene as that fidelity runs it.
pub(crate) fn prepare<'a>(scene: &'a Scene, opts: &RunOptions) -> Result<std::borrow::Cow<'a, Scene>, RunError> {
    let dir = &opts.out_dir;
    if let Some(why) = scene.inert_fault(opts.fidelity) {
        return Err(RunError::InertFault(why));
    }
    std::fs::create_dir_all(dir).map_err(|source| RunError::Io {
        path: dir.clone(),
        source,
    })?;
    omni_logs::files::remove_orphaned_partials(dir);
    Ok(scene.as_run_at(opts.fidelity))
}

/// The app of a run of `scene` (as [`prepare`] returned it): plain, rendering or
/// windowed as `opts` asks, with every log open in `opts.out_dir`.
pub(crate) fn open_app(scene: &Scene, opts: &RunOptions) -> Result<App, RunError> {
    let dir = &opts.out_dir;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RunError::Io { path, source }
    };
    let recorder =
        Recorder::create(dir, scene.robots.len(), scene.log_every, scene.controller.columns()).map_err(io(dir))?;
    let mut app = match opts.video {
        #[cfg(feature = "window")]
        _ if opts.window => crate::render::window::build_window_app(scene, opts.fidelity, Some(recorder))?,
        #[cfg(not(feature = "window"))]
        _ if opts.window => {
            return Err(RunError::Render(
                "this omnitwin has no window support: build with `--features window`".into(),
            ));
        }
        None => build_app(scene, opts.fidelity, Some(recorder))?,
        #[cfg(feature = "render")]
        Some(v) => build_render_app(scene, opts.fidelity, Some(recorder), v)?,
        #[cfg(not(feature = "render"))]
        Some(_) => {
            return Err(RunError::Render(
                "this omnitwin was built without it: build with `--features render`".into(),
            ));
        }
    };
    if opts.fidelity != Fidelity::Kinematic {
        app.insert_resource(DynamicLogs::create(dir, scene.log_every).map_err(io(dir))?);
    }
    if let Some(mut t) = app.world_mut().get_resource_mut::<lab_tracker::LabTracker>() {
        t.open_log(dir).map_err(io(dir))?;
    }
    if let Some(mut f) = app.world_mut().get_resource_mut::<fault_injector::FaultInjector>() {
        f.open_log(dir).map_err(io(dir))?;
    }
    if opts.camera_images && opts.fidelity == Fidelity::Full {
        app.insert_resource(CameraArchive::default());
    }
    Ok(app)
}

/// Runs `app` to its end as fast as it goes (or in the window, in real time) and writes
/// what the run produced.
fn drive_to_end(mut app: App, scene: &Scene, opts: &RunOptions) -> Result<RunReport, RunError> {
    #[cfg(feature = "window")]
    if opts.window {
        return crate::render::window::run_in_window(app, opts);
    }

    let bar = indicatif::ProgressBar::with_draw_target(Some(1000), indicatif::ProgressDrawTarget::hidden());
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% ({elapsed} elapsed, ~{eta} left)")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} ({:.0} s simulated)", scene.name, scene.duration));
    let started = Instant::now();
    let mut shown = false;
    let progress = |f: f64| {
        if opts.progress && !shown && started.elapsed() > Duration::from_secs(1) {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            shown = true;
        }
        bar.set_position((f * 1000.0) as u64);
    };
    // With a video, the frames are encoded as they come: the wall time includes it.
    #[cfg(feature = "render")]
    let videos = match opts.video {
        Some(v) => {
            let io = |source| RunError::Io {
                path: opts.out_dir.clone(),
                source,
            };
            let mut sink =
                crate::output::video_sink::VideoSink::open(&opts.out_dir, v.size[0], v.size[1], v.every).map_err(io)?;
            let every = ((v.every / scene.step).round() as u64).max(1);
            run_rendered(&mut app, every, progress, |f| sink.take(f)).map_err(io)?;
            Some(sink.finish().map_err(io)?)
        }
        None => {
            run_to_end(&mut app, progress);
            None
        }
    };
    #[cfg(not(feature = "render"))]
    run_to_end(&mut app, progress);
    let wall = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    #[cfg(not(feature = "render"))]
    let videos = None;
    finish_run(app.world_mut(), scene, opts, wall, videos)
}
