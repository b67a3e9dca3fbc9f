//! The overhead camera as a stream: expose a scene at a time, degrade the frame, drop it
//! or deliver it after the latency, like the lab's camera and its link to the lab PC.

use crate::camera_calibration::CameraCalibration;
use crate::degradation::Degradations;
use crate::frame_degrader::FrameDegrader;
use crate::frame_renderer::{FrameScene, RenderedFrame, render_exposure};
use std::collections::VecDeque;

/// A frame on its way to the tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct CapturedFrame {
    /// Frame number from 0, counting dropped frames.
    pub index: u64,
    /// Centre of the exposure (s, simulated time).
    pub exposed_at: f64,
    /// When it reaches the tracker (s): `exposed_at + latency`.
    pub delivered_at: f64,
    /// The degraded pixels with ground truth at `exposed_at`.
    pub frame: RenderedFrame,
}

/// What became of one exposure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exposure {
    /// On its way; delivered after the latency.
    Queued,
    /// Lost (`drop_probability`).
    Dropped,
}

/// A camera with its calibration, degradations and seed.
#[derive(Debug, Clone)]
pub struct CameraStream {
    calib: CameraCalibration,
    degrader: FrameDegrader,
    seed: u64,
    next_index: u64,
    in_flight: VecDeque<CapturedFrame>,
}

impl CameraStream {
    /// A camera; `params` must be valid ([`Degradations::validate`]).
    pub fn new(calib: CameraCalibration, params: Degradations, seed: u64) -> Self {
        let [w, h] = calib.image_size;
        Self {
            degrader: FrameDegrader::new(params, w, h),
            calib,
            seed,
            next_index: 0,
            in_flight: VecDeque::new(),
        }
    }

    /// The calibration.
    pub fn calibration(&self) -> &CameraCalibration {
        &self.calib
    }

    /// The degradations.
    pub fn degradations(&self) -> &Degradations {
        self.degrader.params()
    }

    /// Exposes `scene` at time `t` (s). A dropped frame is never rendered.
    pub fn expose(&mut self, t: f64, scene: &FrameScene) -> Exposure {
        self.expose_lit(t, scene, 1.0)
    }

    /// Loses the next frame before it is taken (a camera or link outage): its number is
    /// used up, nothing is rendered or delivered.
    pub fn lose_next(&mut self) {
        self.next_index += 1;
    }

    /// Exposes `scene` under `light` times the scene's lighting (a drift of the room's
    /// light: applied before the sensor's degradations, clamped at white).
    pub fn expose_lit(&mut self, t: f64, scene: &FrameScene, light: f64) -> Exposure {
        let index = self.next_index;
        self.next_index += 1;
        let p = self.degrader.params().clone();
        if p.dropped(self.seed, index) {
            return Exposure::Dropped;
        }
        let mut frame = render_exposure(&self.calib, scene, p.exposure, p.exposure_samples);
        if light != 1.0 {
            for v in &mut frame.rgb {
                *v = (f64::from(*v) * light).round().clamp(0.0, 255.0) as u8;
            }
        }
        self.degrader.degrade(&mut frame, self.seed, index);
        self.in_flight.push_back(CapturedFrame {
            index,
            exposed_at: t,
            delivered_at: t + p.latency,
            frame,
        });
        Exposure::Queued
    }

    /// The oldest frame that has arrived by `now` (s), if any.
    pub fn deliver(&mut self, now: f64) -> Option<CapturedFrame> {
        // A small tolerance so that a latency of whole ticks is not missed by rounding.
        if self.in_flight.front()?.delivered_at <= now + 1e-9 {
            self.in_flight.pop_front()
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_arrive_after_the_latency_in_order() {
        let params = Degradations {
            latency: 0.1,
            ..Default::default()
        };
        let mut cam = CameraStream::new(CameraCalibration::default_lab(), params, 3);
        let scene = FrameScene::default();
        assert_eq!(cam.expose(0.0, &scene), Exposure::Queued);
        assert_eq!(cam.expose(0.05, &scene), Exposure::Queued);
        assert!(cam.deliver(0.09).is_none());
        let f = cam.deliver(0.1).unwrap();
        assert_eq!((f.index, f.exposed_at), (0, 0.0));
        assert!(cam.deliver(0.12).is_none());
        assert_eq!(cam.deliver(0.15).unwrap().index, 1);
    }

    #[test]
    fn dropped_frames_keep_their_numbers() {
        let params = Degradations {
            drop_probability: 0.5,
            ..Default::default()
        };
        let mut cam = CameraStream::new(CameraCalibration::default_lab(), params.clone(), 9);
        let scene = FrameScene::default();
        let mut delivered = Vec::new();
        for k in 0..20 {
            if cam.expose(k as f64, &scene) == Exposure::Queued {
                delivered.push(cam.deliver(k as f64).unwrap().index);
            } else {
                assert!(params.dropped(9, k));
            }
        }
        assert!(delivered.len() > 3 && delivered.len() < 17, "{delivered:?}");
        assert!(delivered.iter().all(|&k| !params.dropped(9, k)));
    }
}
