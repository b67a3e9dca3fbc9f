//! The overhead camera from the command line: `omnitwin track` and `omnitwin vision-check`.

pub mod track_frames;
pub mod vision_check_command;
