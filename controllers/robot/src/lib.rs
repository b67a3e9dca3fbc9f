//! One robot of the lab as an OS process (`omnitwin-robot`): any registered controller on
//! the wall clock, fed over the lab protocol, its body behind the [`drive::Drive`] trait (the
//! twin over the protocol, or the thesis' servos on Linux PWM); no bevy, rapier or OpenCV.

pub mod drive;
pub mod pwm_servo_drive;
pub mod robot_config;
pub mod robot_main;
pub mod robot_process;
pub mod robot_report;
pub mod servo_pulse;
pub mod twin_drive;
