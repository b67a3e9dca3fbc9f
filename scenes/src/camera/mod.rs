//! The overhead camera in a run: what it sees of a scene, and `omnitwin render`.

pub mod frame_writer;
pub mod track_frames;
pub mod view;
pub mod vision_check;
pub mod vision_check_command;
