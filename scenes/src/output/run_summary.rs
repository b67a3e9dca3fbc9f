//! The short end-of-run report a run prints: timing, mission, formation, closest
//! approaches, contacts, tracker and network.

use omni_runner::output::summary::Summary;

/// The short end-of-run report.
pub fn print_report(s: &Summary) {
    let factor = s.performance.real_time_factor;
    let factor = if factor >= 10.0 {
        format!("{factor:.0}")
    } else {
        format!("{factor:.2}")
    };
    crate::outln!(
        "{}: {:.1} s simulated in {:.3} s ({factor}x real time), {} fidelity",
        s.scene,
        s.duration_s,
        s.performance.wall_time_s,
        s.fidelity
    );
    let states: Vec<String> = s
        .mission_states
        .iter()
        .map(|e| format!("{} @ {:.2} s", e.state, e.entered_s))
        .collect();
    crate::outln!("  mission: {}", states.join(" -> "));
    if let Some(f) = &s.final_formation {
        crate::outln!(
            "  formation '{}': final link error {:.4} m; over the last tenth (from {:.1} s) mean {:.4} m, max {:.4} m",
            f.shape,
            f.error_m,
            f.tail_from_s,
            f.tail_mean_error_m,
            f.tail_max_error_m
        );
    }
    let approach = |name: &str, a: &omni_runner::output::summary::ClosestApproach, what: &str| {
        let safety = a
            .safety_distance_m
            .map(|d| format!(", {what} {d:.2} m, margin {:+.3} m", a.distance_m - d))
            .unwrap_or_default();
        crate::outln!(
            "  closest {name}: {:.3} m between {} and {} at {:.2} s{safety}",
            a.distance_m,
            a.between[0],
            a.between[1],
            a.time_s
        );
    };
    if let Some(a) = &s.min_robot_distance {
        approach("robots", a, "d_c");
    }
    if let Some(a) = &s.min_obstacle_distance {
        approach("robot-obstacle (robot, obstacle)", a, "d_o");
    }
    if let Some(c) = &s.contacts {
        crate::outln!(
            "  contacts: {} robot-robot, {} robot-obstacle, {} robot-wall{}",
            c.robot_robot,
            c.robot_obstacle,
            c.robot_wall,
            c.first.as_ref().map(|f| format!(" (first: {f})")).unwrap_or_default()
        );
    }
    match &s.tracker {
        Some(t) if t.frames_exposed == 0 => crate::outln!(
            "  tracker: the twin's camera exposed no frame (a lab PC outside it sent {} poses)",
            s.external.as_ref().map_or(0, |x| x.lab_pc_poses)
        ),
        Some(t) => crate::outln!(
            "  tracker: {} of {} frames tracked ({} dropped), {:.1} % of robots found, error median {:.1} mm, max {:.1} mm, heading median {:.2} deg",
            t.frames_tracked,
            t.frames_exposed,
            t.frames_dropped,
            t.detection_rate * 100.0,
            t.position_error_m[0] * 1e3,
            t.position_error_m[1] * 1e3,
            t.heading_error_rad[0].to_degrees()
        ),
        None => {}
    }
    if let Some(n) = &s.network {
        crate::outln!(
            "  network: {} packets, {} lost, {} reordered, mean delay {:.1} ms",
            n.sent,
            n.lost,
            n.reordered,
            n.mean_delay_s * 1e3
        );
    }
    if let Some(t) = &s.target {
        crate::outln!(
            "  target {}: {:.4} m from {} (tolerance {:.3} m)",
            if t.reached { "reached" } else { "NOT reached" },
            t.final_distance_m,
            t.measured_from,
            t.tolerance_m
        );
    }
}
