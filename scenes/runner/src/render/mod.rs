//! `--render offscreen`: bevy's 2-D renderer draws the run into an image target (on Mesa's
//! software Vulkan when there is no GPU); frames are read back with bevy's screenshot and
//! written as `last_frame.png` and an animated `video.gif`. With the `window` feature the
//! same view is shown in a window (`--render window`).

pub mod status_line;
pub mod top_view;

#[cfg(feature = "window")]
pub mod window;
#[cfg(feature = "window")]
pub mod x11_display;

use crate::runner::VideoSettings;
use bevy::prelude::*;
use bevy::render::view::window::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::ExitCondition;
use status_line::StatusLine;
use std::sync::{Arc, Mutex};
use top_view::{ViewMapping, ViewState, ViewTarget};

/// A frame read back: its number and its RGBA8 pixels.
pub type NumberedFrame = (u64, Vec<u8>);

/// Frames read back so far, shared with the screenshot observers.
#[derive(Resource, Clone, Default)]
pub struct CapturedFrames(pub Arc<Mutex<Vec<NumberedFrame>>>);

/// Ask for the frame of this update.
#[derive(Resource, Default)]
pub struct CaptureRequest {
    /// Frames requested so far.
    pub requested: u64,
    /// Capture at the end of this update.
    pub now: bool,
}

/// The plugins of an app that renders: bevy's defaults without a window (and without
/// winit's event loop, which needs a display, when the `window` feature compiles it in).
pub fn base_plugins() -> impl PluginGroup {
    let plugins = DefaultPlugins.set(WindowPlugin {
        primary_window: None,
        exit_condition: ExitCondition::DontExit,
        close_when_requested: false,
        ..default()
    });
    #[cfg(feature = "window")]
    let plugins = plugins.disable::<bevy::winit::WinitPlugin>();
    plugins
}

/// Draws the run's [`crate::runner::RunScene`] and captures frames on request.
pub struct OffscreenPlugin {
    /// Frame size.
    pub settings: VideoSettings,
}

impl Plugin for OffscreenPlugin {
    fn build(&self, app: &mut App) {
        let [w, h] = self.settings.size;
        let handle = {
            let world = app.world_mut();
            let mut images = world.resource_mut::<Assets<Image>>();
            let mut target =
                Image::new_target_texture(w, h, bevy::render::render_resource::TextureFormat::Rgba8UnormSrgb, None);
            target.texture_descriptor.usage |= bevy::render::render_resource::TextureUsages::COPY_SRC;
            images.add(target)
        };
        let h2 = handle.clone();
        app.insert_resource(ViewTarget(handle))
            .init_resource::<CapturedFrames>()
            .init_resource::<CaptureRequest>()
            .init_resource::<StatusLine>()
            .add_systems(Startup, move |mut commands: Commands| {
                top_view::setup(&mut commands, Some(h2.clone()))
            })
            .add_systems(Update, top_view::draw)
            .add_systems(Last, capture);
    }

    /// The view is fitted to the scene once the run's plugins are in (the scene is
    /// installed after the renderer's plugins).
    fn finish(&self, app: &mut App) {
        let [w, h] = self.settings.size;
        let scene = crate::runner::RunScene::of(app);
        app.insert_resource(ViewMapping::fit(&scene, w, h))
            .insert_resource(ViewState::new(&scene));
    }
}

fn capture(
    mut commands: Commands,
    target: Res<ViewTarget>,
    frames: Res<CapturedFrames>,
    mut request: ResMut<CaptureRequest>,
    status: Res<StatusLine>,
) {
    if !request.now {
        return;
    }
    request.now = false;
    let n = request.requested;
    request.requested += 1;
    let store = frames.0.clone();
    // The line of the update the frame shows; the read-back arrives an update or two later.
    let line = status.0.clone();
    commands
        .spawn(Screenshot::image(target.0.clone()))
        .observe(move |captured: On<ScreenshotCaptured>| {
            if let Some(mut data) = captured.image.data.clone() {
                let (w, h) = (captured.image.width(), captured.image.height());
                status_line::stamp(&mut data, w, h, 4, &line);
                store.lock().expect("frame store").push((n, data));
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::plugin_test_app::thesis_scene;
    use crate::runner::{Fidelity, RunScene};
    use bevy::time::TimeUpdateStrategy;

    #[test]
    fn the_view_fits_the_run_scene_and_a_requested_frame_comes_back_in_full() {
        let scene = thesis_scene("4.7-four-robot-square-lab", &[]);
        let (w, h) = (160, 128);
        let video = VideoSettings {
            size: [w, h],
            every: 0.1,
        };
        let mut app = crate::run::build_render_app(&scene, Fidelity::Kinematic, None, video).unwrap();
        // What the plugin reads: the run's one scene; what it writes: the fitted view.
        assert!(app.world().contains_resource::<RunScene>());
        let map = *app.world().resource::<ViewMapping>();
        assert_eq!(map.scale, ViewMapping::fit(&scene, w, h).scale);
        app.insert_resource(TimeUpdateStrategy::FixedTimesteps(0));
        app.update();
        app.update();
        app.world_mut().resource_mut::<CaptureRequest>().now = true;
        for _ in 0..10 {
            app.update();
            if !app.world().resource::<CapturedFrames>().0.lock().unwrap().is_empty() {
                break;
            }
        }
        assert_eq!(app.world().resource::<CaptureRequest>().requested, 1);
        let frames = app.world().resource::<CapturedFrames>().0.lock().unwrap().clone();
        assert_eq!(frames.len(), 1, "one frame asked for, one back");
        let (n, rgba) = &frames[0];
        assert_eq!((*n, rgba.len()), (0, (w * h * 4) as usize));
        // The clear colour fills most of it; the robots and the arena outline do not.
        let clear = [245u8, 245, 240];
        let background = rgba
            .chunks_exact(4)
            .filter(|p| p.iter().zip(clear).all(|(a, b)| a.abs_diff(b) <= 2))
            .count();
        assert!(
            background > (w * h / 2) as usize && background < (w * h) as usize,
            "{background}"
        );
    }
}
