//! `omnitwin`: run scenes, check scene files.

fn main() -> std::process::ExitCode {
    omni_scenes::cli::main()
}
