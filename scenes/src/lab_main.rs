//! `omnitwin-lab`: `omnitwin` with OpenCV's video input and output (a camera or a video
//! for the lab PC, a rendered run as a video), which `omnitwin` hands those commands to.

fn main() -> std::process::ExitCode {
    omni_scenes::lab::video::register();
    omni_scenes::cli::main()
}
