//! `omnitwin-rendezvous`: every `omnitwin` command, knowing the rendezvous law.

fn main() -> std::process::ExitCode {
    omnitwin_rendezvous::register();
    omni_scenes::cli::main()
}
