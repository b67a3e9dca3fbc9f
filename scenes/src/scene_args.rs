//! A scene as a command names it: the file, `--set` and `--fault` overrides, and
//! `--duration`, with the message a user needs when one of them is wrong.

use omni_scene::{Scene, SceneOverride};
use std::path::Path;

/// The scene at `path` with the `--set` fields `sets` and the `--fault`s `faults` applied
/// and, if given, `duration` simulated seconds; the error names the file, flag or field.
pub fn load_scene(path: &Path, sets: &[String], faults: &[String], duration: Option<f64>) -> Result<Scene, String> {
    let overrides = sets
        .iter()
        .map(|a| SceneOverride::parse(a))
        .chain(faults.iter().map(|f| SceneOverride::fault(f)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let mut scene = Scene::load_with(path, &overrides).map_err(|e| e.to_string())?;
    if let Some(d) = duration {
        scene.set_duration(d).map_err(|why| format!("--duration: {why}"))?;
    }
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/thesis/3.7-single-robot-obstacle-lab.toml");

    #[test]
    fn overrides_and_duration_apply_and_a_bad_one_is_named() {
        let s = load_scene(Path::new(SCENE), &["seed=7".into()], &[], Some(2.5)).unwrap();
        assert_eq!((s.seed, s.duration), (7, 2.5));
        let e = load_scene(Path::new(SCENE), &[], &[], Some(-1.0)).unwrap_err();
        assert!(e.starts_with("--duration: "), "{e}");
        let e = load_scene(Path::new(SCENE), &["no_such_field=1".into()], &[], None).unwrap_err();
        assert!(e.contains("no_such_field"), "{e}");
        let e = load_scene(Path::new("nowhere.toml"), &[], &[], None).unwrap_err();
        assert!(e.contains("nowhere.toml"), "{e}");
    }
}
