//! `omnitwin-robot`: one robot of the lab as its own process (docs/robot.md).

fn main() -> std::process::ExitCode {
    omni_robot::robot_main::main()
}
