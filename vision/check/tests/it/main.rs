//! The tracker against the renderer's ground truth, one binary that compiles no bevy:
//! clean, degraded and broken frames, marker patterns, and a frame drawn like a real one.

mod tracker_bad_frames;
mod tracker_clean_frames;
mod tracker_degraded_frames;
mod tracker_real_frame;
