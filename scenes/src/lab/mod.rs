//! The lab's own programs fed from a scene: each robot's configuration for
//! `omnitwin-robot`, the lab PC on a camera or a video, and the twin as the world those
//! robots run in.

pub mod controller_processes;
pub mod lab_key_arg;
pub mod lab_pc;
pub mod lab_pc_command;
pub mod lab_ports;
pub mod outside_controllers;
pub mod robot_config_command;
pub mod video;
pub mod video_io;
pub mod world_command;
