//! `--render window`: the same top-down view in a window on an X11 display, the run paced
//! at real time; closing the window ends the run early with its logs complete.

use super::status_line::{self, StatusLine};
use super::top_view::{self, ViewMapping, ViewState};
use crate::runner::clock::SimClock;
use crate::runner::{Fidelity, RunError, RunOptions, RunReport, RunScene, finish_run, populate, recorder::Recorder};
use bevy::prelude::*;
use bevy::render::view::window::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::{ExitCondition, WindowCloseRequested, WindowResolution};
use omni_scene::Scene;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The window's size (px).
pub const WINDOW_SIZE: [u32; 2] = [800, 640];

/// Why no window can be opened here, or `None` when an X11 display answers.
pub fn display_problem() -> Option<String> {
    super::x11_display::open().err()
}

/// Builds the app that shows `scene` in a window while it runs.
pub fn build_window_app(scene: &Scene, fidelity: Fidelity, recorder: Option<Recorder>) -> Result<App, RunError> {
    let [w, h] = WINDOW_SIZE;
    // Held until winit's event loop has its own connection (see `DisplayHold`).
    let hold = super::x11_display::open().map_err(|why| RunError::Render(format!("--render window: {why}")))?;
    let mut app = App::new();
    let plugins = DefaultPlugins
        // Library callers (tests, notebooks) may not be on the main thread.
        .set(bevy::winit::WinitPlugin {
            run_on_any_thread: true,
        })
        .set(WindowPlugin {
            primary_window: Some(Window {
                title: format!("omnitwin: {}", scene.name),
                resolution: WindowResolution::new(w, h).with_scale_factor_override(1.0),
                resizable: false,
                ..default()
            }),
            exit_condition: ExitCondition::DontExit,
            // Closing ends the run through `finish`, so the logs are closed properly.
            close_when_requested: false,
            ..default()
        });
    // winit panics when Xlib cannot open the display: report it as an error.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| app.add_plugins(plugins))).map_err(|_| {
        RunError::Render("--render window: the display could not be opened (see the message above)".into())
    })?;
    drop(hold);
    app.insert_resource(ViewMapping::fit(scene, w, h))
        .insert_resource(ViewState::new(scene))
        .init_resource::<StatusLine>()
        .add_systems(Startup, move |mut commands: Commands| {
            top_view::setup(&mut commands, None)
        })
        .add_systems(Update, (top_view::draw, show_status.after(top_view::draw), note_close))
        .add_systems(Last, finish);
    let mut app = populate(app, scene, fidelity, recorder)?;
    // Paced at real time; a slow frame slows the run rather than making it jump.
    app.world_mut()
        .resource_mut::<Time<Virtual>>()
        .set_max_delta(Duration::from_millis(250));
    Ok(app)
}

/// A windowed run in progress and where its result goes.
#[derive(Resource)]
struct WindowRun {
    opts: RunOptions,
    started: Instant,
    closing: bool,
    /// The run's report, once its logs are closed.
    result: Arc<Mutex<Option<Result<RunReport, RunError>>>>,
    /// The last frame has been asked for; exit once it is saved or after a few updates.
    waiting: Option<(Arc<Mutex<bool>>, u32)>,
}

/// The status line as the window's title, set when it changes.
fn show_status(status: Res<StatusLine>, mut windows: Query<&mut Window>) {
    if !status.is_changed() {
        return;
    }
    for mut window in &mut windows {
        window.title = format!("omnitwin: {}", status.0);
    }
}

fn note_close(mut requests: MessageReader<WindowCloseRequested>, mut run: ResMut<WindowRun>) {
    if requests.read().next().is_some() {
        run.closing = true;
    }
}

fn finish(world: &mut World) {
    let clock = *world.resource::<SimClock>();
    let mut run = world.resource_mut::<WindowRun>();
    if let Some((saved, updates)) = &mut run.waiting {
        *updates += 1;
        if *saved.lock().expect("frame flag") || *updates > 30 {
            world.write_message(AppExit::Success);
        }
        return;
    }
    if clock.tick <= clock.end && !run.closing {
        return;
    }
    let wall = run.started.elapsed().as_secs_f64();
    let opts = run.opts.clone();
    let mut scene = (*world.resource::<RunScene>().0).clone();
    // Closed early: the summary describes the part that ran.
    scene.duration = scene.duration.min(clock.time());
    let result = finish_run(world, &scene, &opts, wall, None);
    let saved = Arc::new(Mutex::new(false));
    let path = opts.out_dir.join("last_frame.png");
    let flag = saved.clone();
    let line = world.resource::<StatusLine>().0.clone();
    world
        .spawn(Screenshot::primary_window())
        .observe(move |captured: On<ScreenshotCaptured>| {
            let ok = captured.image.clone().try_into_dynamic().is_ok_and(|img| {
                let mut rgb = img.to_rgb8();
                let (w, h) = rgb.dimensions();
                status_line::stamp(&mut rgb, w, h, 3, &line);
                rgb.save(&path).is_ok()
            });
            *flag.lock().expect("frame flag") = ok;
        });
    let mut run = world.resource_mut::<WindowRun>();
    *run.result.lock().expect("window result") = Some(result.map(|mut r| {
        r.files.push(opts.out_dir.join("last_frame.png"));
        r
    }));
    run.waiting = Some((saved, 0));
}

/// Runs `app` (from [`build_window_app`]) in its window until the scene ends or the window
/// is closed, and returns the run's report.
pub fn run_in_window(mut app: App, opts: &RunOptions) -> Result<RunReport, RunError> {
    let result = Arc::new(Mutex::new(None));
    app.insert_resource(WindowRun {
        opts: opts.clone(),
        started: Instant::now(),
        closing: false,
        result: result.clone(),
        waiting: None,
    });
    // winit panics when it cannot open the display or a surface: report it as an error.
    let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || app.run()));
    let outcome = result.lock().expect("window result").take();
    match (ran, outcome) {
        (_, Some(report)) => report,
        (Err(_), None) => Err(RunError::Render(
            "the window could not be opened (see the message above); use --render offscreen".into(),
        )),
        (Ok(_), None) => Err(RunError::Render("the window closed before the run ended".into())),
    }
}
