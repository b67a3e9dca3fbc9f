//! Fault injection end to end: the thesis lab experiments under three times the ER-Force
//! SSL simulator's "Realistic" faults, camera blackouts, a robot whose drives die, each
//! fault showing in the logs, and determinism under faults.

use omni_runner::runner::Fidelity;
use omni_scene::Scene;
use omni_scene::SceneOverride;
use omni_tests::{MarginTable, RunArtifacts, assert_at_most, assert_margins, figure, margins_in, repo_root, run_with};

/// A thesis scene with faults given as `[[faults]]` tables written inline.
fn faulted(stem: &str, faults: &[&str]) -> Scene {
    let path = repo_root().join("scenes/thesis").join(format!("{stem}.toml"));
    let overrides: Vec<SceneOverride> = faults.iter().map(|f| SceneOverride::fault(f).unwrap()).collect();
    Scene::load_with(&path, &overrides).unwrap_or_else(|e| panic!("{e}"))
}

/// ER-Force's "Realistic" preset (position noise 3.9 mm, vision delay 105 ms, 6 % missed
/// detections, 9 % message loss), each tripled; the delay is put on every packet, vision
/// and broadcasts alike, which is harsher than a vision-only delay.
const THREE_TIMES_REALISTIC: [&str; 4] = [
    r#"{kind = "position-noise", sigma = 0.0117}"#,
    r#"{kind = "network-delay", delay = 0.315}"#,
    r#"{kind = "missed-detections", probability = 0.18}"#,
    r#"{kind = "network-loss", probability = 0.27}"#,
];

/// 4.7 (four robots in a square) with `faults`, at `fidelity`.
fn square(faults: &[&str], fidelity: Fidelity) -> RunArtifacts {
    run_with(&faulted("4.7-four-robot-square-lab", faults), fidelity, false)
}

fn contacts(run: &RunArtifacts) -> (u64, u64) {
    let c = &run.summary["contacts"];
    (
        c["robot_robot"].as_u64().unwrap(),
        c["robot_obstacle"].as_u64().unwrap(),
    )
}

/// The final formation error (m); a run without one fails (use it on formation scenes).
fn formation_error(run: &RunArtifacts) -> f64 {
    figure(&run.summary, "final_formation.error_m")
}

/// Under three times "Realistic": the formation within 2.5 cm (measured 5.9-9.6 mm), and
/// the margins: a robot may sit up to 1 cm inside `d_o` (measured -6.7 mm in 3.7, -6.9 mm
/// in 5.8: position noise and the 315 ms delay carry it past the circle before the task
/// pushes back; no contact), `d_c` kept by half what is measured (+8.5 mm in 5.4,
/// +39.5 mm in 5.8).
const FAULTED_FORMATION: f64 = 0.025;

const FAULTED_MARGINS: MarginTable = [
    ("3.7-single-robot-obstacle-lab", None, Some(-0.01)),
    ("4.7-four-robot-square-lab", None, None),
    ("5.4-two-robot-collision-lab", Some(0.004), None),
    ("5.8-two-robots-obstacle-target-lab", Some(0.02), Some(-0.01)),
];

#[test]
fn lab_experiments_stay_safe_under_three_times_er_force_realistic_faults() {
    for stem in [
        "3.7-single-robot-obstacle-lab",
        "4.7-four-robot-square-lab",
        "5.4-two-robot-collision-lab",
        "5.8-two-robots-obstacle-target-lab",
    ] {
        let scene = faulted(stem, &THREE_TIMES_REALISTIC);
        let run = run_with(&scene, Fidelity::Full, false);
        let s = &run.summary;
        eprintln!(
            "{stem} under 3x Realistic: formation {} target {} robots {} obstacles {}",
            s["final_formation"], s["target"], s["min_robot_distance"], s["min_obstacle_distance"]
        );
        assert!(
            (run.last_time() - figure(s, "duration_s")).abs() < 1e-9,
            "{stem} completes"
        );
        assert_eq!(contacts(&run), (0, 0), "{stem}: {}", run.summary["contacts"]);
        let formation = scene.final_shape().map(|_| FAULTED_FORMATION);
        assert_at_most(s, "final_formation", "error_m", formation, stem);
        assert_margins(
            s,
            margins_in(&FAULTED_MARGINS, stem),
            &format!("{stem} under 3x Realistic"),
        );
        // The faults acted: a fifth of the robots missed, a quarter of the packets lost.
        let found = figure(s, "tracker.detection_rate");
        assert!((0.75..0.88).contains(&found), "{stem}: detection rate {found}");
        let lost = figure(s, "network.lost") / figure(s, "network.sent");
        assert!((0.2..0.34).contains(&lost), "{stem}: lost {lost}");
        assert!(figure(s, "network.mean_delay_s") > 0.315);
        assert_eq!(
            scene.target.is_some(),
            stem.starts_with("3.7") || stem.starts_with("5.8")
        );
        if scene.target.is_some() {
            assert!(s["target"]["reached"].as_bool().unwrap(), "{stem}: {}", s["target"]);
        }
    }
}

/// A robot's agents.csv rows as (t, got a camera pose, estimated x, estimated y).
fn estimates(run: &RunArtifacts, of: usize) -> Vec<(f64, bool, f64, f64)> {
    let text = std::fs::read_to_string(run.file("agents.csv")).unwrap();
    let mut lines = text.lines();
    let h: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| h.iter().position(|c| *c == n).unwrap();
    let (t, cam, x, y, robot) = (col("t"), col("camera"), col("est_x"), col("est_y"), col("robot"));
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[robot] == of.to_string())
        .map(|f| {
            (
                f[t].parse().unwrap(),
                f[cam] == "1",
                f[x].parse().unwrap(),
                f[y].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn camera_blackouts_are_dead_reckoned_and_the_group_recovers() {
    let blackouts = [(3.0, 4.0), (8.0, 9.0), (15.0, 16.0)];
    let faults: Vec<String> = blackouts
        .iter()
        .map(|(a, b)| format!(r#"{{kind = "camera-blackout", start = {a}, end = {b}}}"#))
        .collect();
    let refs: Vec<&str> = faults.iter().map(String::as_str).collect();
    let run = square(&refs, Fidelity::Full);
    assert_eq!(
        run.summary["tracker"]["frames_dropped"].as_u64(),
        Some(12),
        "4 frames a second lost"
    );
    for robot in 1..=4 {
        let rows = estimates(&run, robot);
        assert!(rows.len() > 250, "robot {robot} ticked at 10 Hz: {} rows", rows.len());
        for (a, b) in blackouts {
            // No pose arrives for a whole second (the last ones in flight land early on) ...
            let blind: Vec<_> = rows.iter().filter(|r| r.0 > a + 0.2 && r.0 < b).collect();
            assert!(
                !blind.is_empty() && blind.iter().all(|r| !r.1),
                "robot {robot}, blackout {a}-{b}"
            );
            // ... yet the estimate follows the robot on the commands alone (the observer
            // predicts): at the end of the blackout it is within 2 cm of the truth.
            let (first, last) = (blind.first().unwrap(), blind.last().unwrap());
            let truth = run.positions_at((last.0 * 100.0_f64).round() / 100.0)[robot - 1];
            let off = (last.2 - truth[0]).hypot(last.3 - truth[1]);
            assert!(
                off < 0.02,
                "robot {robot}'s estimate {off} m off after blackout {a}-{b}"
            );
            if a < 5.0 {
                // The first comes while the robots still move into the square.
                let moved = (last.2 - first.2).hypot(last.3 - first.3);
                assert!(
                    moved > 0.002,
                    "robot {robot}'s estimate moved {moved} m in blackout {a}-{b}"
                );
            }
        }
    }
    assert_eq!(contacts(&run), (0, 0));
    assert!(formation_error(&run) <= 0.05, "recovered: {}", formation_error(&run));
    let log = std::fs::read_to_string(run.file("faults.csv")).unwrap();
    assert_eq!(
        log.lines().collect::<Vec<_>>(),
        [
            "t,event,fault,index,detail",
            "3,start,camera-blackout,1,",
            "4,end,camera-blackout,1,",
            "8,start,camera-blackout,2,",
            "9,end,camera-blackout,2,",
            "15,start,camera-blackout,3,",
            "16,end,camera-blackout,3,",
        ]
    );
}

#[test]
fn a_robot_whose_drives_die_stops_and_the_other_keeps_its_safety_distance() {
    for dead in [1, 2] {
        let fault = format!(r#"{{kind = "servo-dead", robot = {dead}, start = 2.0}}"#);
        let run = run_with(
            &faulted("5.8-two-robots-obstacle-target-lab", &[&fault]),
            Fidelity::Full,
            false,
        );
        let at = |t: f64| run.positions_at(t)[dead - 1];
        let (a, b) = (at(3.0), at(run.last_time()));
        assert!(
            (a[0] - b[0]).hypot(a[1] - b[1]) < 0.005,
            "robot {dead} stays put: {a:?} -> {b:?}"
        );
        let margin = figure(&run.summary, "min_robot_distance.margin_m");
        assert!(margin >= 0.0, "robot {dead} dead: margin to d_c {margin}");
        assert_eq!(contacts(&run), (0, 0));
    }
}

#[test]
fn faults_show_in_the_logs_where_they_act() {
    let base = square(&[], Fidelity::Full);
    // A colour swap: the tracker reports robots 1 and 2 at each other's place.
    let swap = square(
        &[r#"{kind = "colour-swap", robots = [1, 2], start = 10, end = 11}"#],
        Fidelity::Full,
    );
    let max_err = |r: &RunArtifacts| r.summary["tracker"]["position_error_m"][1].as_f64().unwrap();
    assert!(
        max_err(&swap) > 0.2 && max_err(&base) < 0.01,
        "{} vs {}",
        max_err(&swap),
        max_err(&base)
    );
    // A partition cuts robots 1 and 2 off from 3 and 4: their broadcasts to each other are lost.
    let cut = square(
        &[r#"{kind = "network-partition", robots = [1, 2], end = 10}"#],
        Fidelity::Full,
    );
    let lost = |r: &RunArtifacts| r.summary["network"]["lost"].as_u64().unwrap();
    // 10 s of 10 Hz broadcasts over the 8 cut directed links.
    assert!((700..=800).contains(&lost(&cut)) && lost(&base) == 0, "{}", lost(&cut));
    assert!(
        formation_error(&cut) <= 0.05,
        "the group re-forms: {}",
        formation_error(&cut)
    );
    // Ghosts near the robots and bursts of dropped frames.
    let noisy = square(
        &[
            r#"{kind = "tracker-ghosts", probability = 0.2, offset = 0.1}"#,
            r#"{kind = "frame-drops", probability = 0.3, burst = 3}"#,
        ],
        Fidelity::Full,
    );
    let dropped = noisy.summary["tracker"]["frames_dropped"].as_f64().unwrap();
    assert!((15.0..60.0).contains(&dropped), "{dropped} of 120 dropped");
    assert!(max_err(&noisy) > 0.03 && max_err(&noisy) <= 0.11, "{}", max_err(&noisy));
    // The light fades to 2 % over 5-10 s: the tracker copes down to about 40 %, loses the
    // robots in the last second, and finds them all again once the light is back.
    let dark = square(
        &[r#"{kind = "lighting-drift", gain = 0.02, start = 5, end = 10}"#],
        Fidelity::Full,
    );
    let tracked = std::fs::read_to_string(dark.file("tracker.csv")).unwrap();
    let found_in = |a: f64, b: f64| {
        let rows: Vec<Vec<&str>> = tracked
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|f| (a..b).contains(&f[1].parse::<f64>().unwrap()))
            .collect();
        rows.iter().filter(|f| !f[4].is_empty()).count() as f64 / rows.len() as f64
    };
    assert_eq!(found_in(0.0, 6.0), 1.0);
    assert_eq!(found_in(9.0, 10.0), 0.0);
    assert_eq!(found_in(10.0, 30.0), 1.0);
    // A low-friction patch over the whole floor from 1 s: the wheels slip a hundred times
    // more while the robots still accelerate into the square.
    let ice = square(
        &[r#"{kind = "low-friction", area = [-5, -5, 5, 5], mu = 0.005, start = 1}"#],
        Fidelity::Dynamic,
    );
    let dynamic = square(&[], Fidelity::Dynamic);
    let mean_slip = |r: &RunArtifacts| {
        let text = std::fs::read_to_string(r.file("wheels.csv")).unwrap();
        let slips: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let number = |i: usize| {
                    f[i].parse::<f64>()
                        .unwrap_or_else(|_| panic!("wheels.csv: column {i} of {l:?} is not a number"))
                };
                (number(0), number(5))
            })
            .filter(|(t, _)| (1.0..5.0).contains(t))
            .map(|(_, slip)| slip.abs())
            .collect();
        slips.iter().sum::<f64>() / slips.len() as f64
    };
    assert!(
        mean_slip(&ice) > 30.0 * mean_slip(&dynamic),
        "{} vs {}",
        mean_slip(&ice),
        mean_slip(&dynamic)
    );
    // A stuck wheel: robot 1 cannot hold its place in the square.
    let stuck = square(
        &[r#"{kind = "servo-stuck", robot = 1, wheel = 2, start = 1}"#],
        Fidelity::Dynamic,
    );
    assert!(formation_error(&stuck) > 0.05, "{}", formation_error(&stuck));
}

#[test]
fn a_removed_robot_stops_ticking_and_leaves_the_camera_and_the_floor() {
    let run = square(&[r#"{kind = "robot-removed", robot = 2, start = 10}"#], Fidelity::Full);
    let agents = std::fs::read_to_string(run.file("agents.csv")).unwrap();
    let last_tick = agents
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[1] == "2")
        .map(|f| f[0].parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(last_tick < 10.0, "robot 2 ticked at {last_tick} s");
    assert_eq!(
        run.positions_at(10.0)[1],
        run.positions_at(run.last_time())[1],
        "it stays where it was lifted"
    );
    let found = run.summary["tracker"]["detection_rate"].as_f64().unwrap();
    assert!(
        (0.8..0.86).contains(&found),
        "a third of the frames without robot 2: {found}"
    );
    assert_eq!(contacts(&run), (0, 0));
}

#[test]
fn same_seed_same_logs_under_faults() {
    let faults = [
        r#"{kind = "frame-drops", probability = 0.2, burst = 2}"#,
        r#"{kind = "tracker-ghosts", probability = 0.05}"#,
        r#"{kind = "position-noise", sigma = 0.01, heading_sigma = 0.02}"#,
        r#"{kind = "network-delay", delay = 0.05, jitter = 0.1}"#,
        r#"{kind = "network-loss", probability = 0.2}"#,
        r#"{kind = "servo-stuck", robot = 3, start = 20, end = 25}"#,
    ];
    let mut scene = faulted("4.7-four-robot-square-lab", &faults);
    scene.duration = 25.0;
    let (a, b) = (
        run_with(&scene, Fidelity::Full, false),
        run_with(&scene, Fidelity::Full, false),
    );
    for f in [
        "poses.csv",
        "agents.csv",
        "tracker.csv",
        "faults.csv",
        "contacts.csv",
        "wheels.csv",
    ] {
        assert_eq!(
            std::fs::read(a.file(f)).unwrap(),
            std::fs::read(b.file(f)).unwrap(),
            "{f}"
        );
    }
    scene.seed += 1;
    let c = run_with(&scene, Fidelity::Full, false);
    assert_ne!(
        std::fs::read(a.file("tracker.csv")).unwrap(),
        std::fs::read(c.file("tracker.csv")).unwrap()
    );
}
