//! The overhead camera from the command line: `omnitwin render`, `omnitwin track` and
//! `omnitwin vision-check`.

pub mod render_command;
pub mod track_frames;
pub mod vision_check_command;
