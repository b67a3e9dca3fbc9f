//! The robot process against a lab played by the test on loopback: real UDP sockets, the
//! real wall clock.

mod robot_process;
