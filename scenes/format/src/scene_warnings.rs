//! What a scene allows that a user probably does not mean: settings under which part of
//! the command bypasses the avoidance. `check` and `run` print them; the scene still runs.

use crate::Scene;
use omni_controllers::agent_config::AvoidanceMode;
use omni_controllers::mission::MissionPlan;

/// The warnings for `scene`, each naming its file and fields and the fix.
pub fn warnings(scene: &Scene) -> Vec<String> {
    let mut out = Vec::new();
    let Some(a) = scene.agents.first() else { return out };
    let moves = !matches!(scene.mission, MissionPlan::Hold);
    let after_chain = a.formation.as_ref().is_some_and(|f| !f.mission_velocity_in_chain);
    let group_obstacle = matches!(&scene.mission, MissionPlan::SearchRescue(p) if p.group_obstacle.is_some());
    let avoids = a.obstacle.is_some() || a.collision.is_some();
    if a.avoidance == AvoidanceMode::Thesis && moves && after_chain && avoids && !group_obstacle {
        out.push(format!(
            "{}: fields `controller.avoidance` (\"thesis\") and `formation.mission_velocity` (\"after-chain\"): the mission \
             velocity v(t) is added after the avoidance tasks, so nothing keeps it from driving a robot into an obstacle \
             or another; give `formation.mission_velocity = \"in-chain\"`, a `[mission] group_obstacle`, or leave \
             `controller.avoidance` at its default \"repel\", which checks the whole command",
            scene.file.display()
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const FIRST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/first-scene.toml");

    #[test]
    fn the_thesis_avoidance_with_the_mission_velocity_after_the_chain_is_warned_of() {
        let text = std::fs::read_to_string(FIRST).unwrap();
        let scene = Scene::parse(&text, Path::new("first.toml")).unwrap();
        assert_eq!(warnings(&scene), Vec::<String>::new(), "the defaults are safe");
        let thesis = text.replace("[controller]\n", "[controller]\navoidance = \"thesis\"\n");
        let scene = Scene::parse(&thesis, Path::new("first.toml")).unwrap();
        let w = warnings(&scene);
        assert_eq!(w.len(), 1);
        assert!(
            w[0].starts_with("first.toml: fields `controller.avoidance`") && w[0].contains("in-chain"),
            "{w:?}"
        );
        let in_chain = thesis.replace("[formation]\n", "[formation]\nmission_velocity = \"in-chain\"\n");
        assert!(warnings(&Scene::parse(&in_chain, Path::new("first.toml")).unwrap()).is_empty());
    }
}
