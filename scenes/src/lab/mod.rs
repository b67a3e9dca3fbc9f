//! The lab's own programs fed from a scene: each robot's configuration for
//! `omnitwin-robot`.

pub mod robot_config_command;
