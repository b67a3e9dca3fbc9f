//! The robot process against a lab played by the test on loopback: real UDP sockets, the
//! real wall clock, and the `omnitwin-robot` program driving servos on a PWM tree under a
//! temporary folder until a signal stops it.

mod bad_config;
mod fail_safe;
mod robot_process;
