//! `rendezvous-robot`: `omnitwin-robot`, knowing the rendezvous law.

fn main() -> std::process::ExitCode {
    omnitwin_rendezvous::register();
    omni_robot::robot_main::main()
}
