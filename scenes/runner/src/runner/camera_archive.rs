//! JPEG copies of the camera frames that reached the lab PC, kept when the run is to be
//! written as `run.mcap` (the CSV logs hold no pixels).

use super::lab_camera::ArrivedFrames;
use super::lab_network::LabPcSet;
use bevy::prelude::*;

/// JPEG quality of the kept frames: the markers' edges stay sharp at about 40 KB a frame.
pub const JPEG_QUALITY: u8 = 85;

pub use omni_logs::camera_image::CameraImage;

/// A frame on its way to the encoder.
struct Pending {
    index: u64,
    exposed_at: f64,
    delivered_at: f64,
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

/// The frames kept so far, encoded on a thread of their own so that the run does not wait
/// for JPEG (about 0.9 ms a frame here); insert it to keep them, [`CameraArchive::finish`] for
/// the images in arrival order.
#[derive(Resource, Debug)]
pub struct CameraArchive {
    to_encoder: Option<std::sync::mpsc::SyncSender<Pending>>,
    encoder: Option<std::thread::JoinHandle<Result<Vec<CameraImage>, String>>>,
}

impl std::fmt::Debug for Pending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "frame {}", self.index)
    }
}

impl Default for CameraArchive {
    fn default() -> Self {
        // The run waits rather than holding more than this many frames (about 28 MB).
        let (to_encoder, frames) = std::sync::mpsc::sync_channel::<Pending>(IN_FLIGHT);
        let encoder = std::thread::Builder::new()
            .name("camera-jpeg".into())
            .spawn(move || {
                lowest_priority();
                frames.into_iter().map(|p| encode(&p)).collect()
            })
            .ok();
        Self {
            to_encoder: encoder.as_ref().map(|_| to_encoder),
            encoder,
        }
    }
}

impl CameraArchive {
    /// Every frame kept, in arrival order, or the first that could not be encoded.
    pub fn finish(mut self) -> Result<Vec<CameraImage>, String> {
        drop(self.to_encoder.take());
        match self.encoder.take() {
            Some(worker) => worker
                .join()
                .map_err(|_| "the camera frames' encoder panicked".to_string())?,
            None => Err("the camera frames' encoder thread could not be started".into()),
        }
    }
}

/// Frames handed to the encoder and not yet encoded, at most.
const IN_FLIGHT: usize = 32;

/// The encoder thread yields to the run's own threads (the tracker's OpenCV workers) and
/// encodes in their gaps, so that keeping frames costs the run little wall time on 2 cores.
fn lowest_priority() {
    // SAFETY: gettid and setpriority only read their arguments; a failure leaves the
    // thread at normal priority, which is correct, only slower for the run.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, 19);
    }
}

fn encode(p: &Pending) -> Result<CameraImage, String> {
    let jpeg = omni_vision::jpeg::encode_jpeg(&p.rgb, p.width, p.height, JPEG_QUALITY)
        .map_err(|e| format!("camera frame {}: {e}", p.index))?;
    Ok(CameraImage {
        index: p.index,
        exposed_at: p.exposed_at,
        delivered_at: p.delivered_at,
        jpeg,
    })
}

/// Hands each arrived frame's pixels to the encoder, once the lab PC has tracked them
/// (nothing reads them after), so that no frame is copied.
fn keep(mut arrived: ResMut<ArrivedFrames>, archive: Option<Res<CameraArchive>>) {
    let Some(to_encoder) = archive.as_ref().and_then(|a| a.to_encoder.as_ref()) else {
        return;
    };
    for shot in &mut arrived.0 {
        let f = &mut shot.frame;
        // A closed channel means the encoder stopped on an error, which finish() reports.
        let _ = to_encoder.send(Pending {
            index: shot.index,
            exposed_at: shot.exposed_at,
            delivered_at: shot.delivered_at,
            width: f.width,
            height: f.height,
            rgb: std::mem::take(&mut f.rgb),
        });
    }
}

/// Moves each arrived frame into the [`CameraArchive`], when there is one, after the lab
/// PC has tracked it.
pub struct CameraArchivePlugin;

impl Plugin for CameraArchivePlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, keep.in_set(LabPcSet::Deliver).after(LabPcSet::Track));
    }
}

#[cfg(test)]
mod tests {
    use super::super::lab_camera::LabCameraPlugin;
    use super::super::plugin_test_app::{app_for, at, steps, thesis_scene};
    use super::super::robot::{RobotIndex, TrueState};
    use super::*;

    #[test]
    fn every_arrived_frame_is_kept_as_a_jpeg_of_the_camera_size_and_nothing_without_the_archive() {
        let scene = thesis_scene("4.7-four-robot-square-lab", &[]);
        let mut app = app_for(&scene);
        app.add_plugins((LabCameraPlugin, CameraArchivePlugin));
        for (i, r) in scene.robots.iter().enumerate() {
            app.world_mut()
                .spawn((RobotIndex(i), TrueState(at(r.pose.x, r.pose.y, r.pose.psi))));
        }
        steps(&mut app, 50); // no archive: nothing kept, nothing fails
        app.insert_resource(CameraArchive::default());
        let mut arrived = 0;
        for _ in 0..150 {
            steps(&mut app, 1);
            let frames = &app.world().resource::<ArrivedFrames>().0;
            assert!(
                frames.iter().all(|f| f.frame.rgb.is_empty()),
                "the pixels moved to the archive"
            );
            arrived += frames.len();
        }
        let images = app
            .world_mut()
            .remove_resource::<CameraArchive>()
            .unwrap()
            .finish()
            .unwrap();
        assert!(arrived >= 4, "{arrived} frames in 1.5 s at 4 Hz");
        assert_eq!(images.len(), arrived);
        let [w, h] = scene.camera.calibration.image_size;
        for (a, b) in images.iter().zip(images.iter().skip(1)) {
            assert!(b.index > a.index && b.exposed_at > a.exposed_at && a.delivered_at >= a.exposed_at);
        }
        let first = &images[0];
        assert!(
            first.delivered_at >= 0.5,
            "arrived {} s, before the archive was inserted",
            first.delivered_at
        );
        let decoded = image::load_from_memory_with_format(&first.jpeg, image::ImageFormat::Jpeg).unwrap();
        assert_eq!([decoded.width(), decoded.height()], [w, h]);
    }
}
