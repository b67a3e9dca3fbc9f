//! One agent tick with 5 neighbours, 2 obstacles in range and the full NSB chain
//! (obstacles, closest-robot collision, formation + mission velocity), as a follower and
//! as the leader running the mission; and a follower with 20 neighbours (all linked),
//! whose tick latency percentiles are printed from 10^5 ticks timed one by one.

use criterion::{Criterion, criterion_group, criterion_main};
use omni_controllers::agent_config::FormationConfig;
use omni_controllers::allocation::OmniGeometry;
use omni_controllers::formation::{FormationGraph, FormationShape};
use omni_controllers::messages::MissionBroadcast;
use omni_controllers::mission::{InitMovePlan, MissionPlan, MissionState};
use omni_controllers::nsb::AvoidanceParams;
use omni_controllers::observer::ObserverGains;
use omni_controllers::servo_curve::ServoCurve;
use omni_controllers::{Agent, AgentConfig, AgentInput, AgentMessage, Pose2, Vec2};
use std::hint::black_box;

fn config(robot: usize, robots: usize) -> AgentConfig {
    let graph = FormationGraph::complete(robots).unwrap();
    let xf: Vec<Vec2> = (0..robots)
        .map(|i| Vec2::new((i % 3) as f64 * 0.6, (i / 3) as f64 * 0.6))
        .collect();
    AgentConfig {
        robot,
        period: 0.1,
        geometry: OmniGeometry {
            wheel_angles: [0.0, 240f64.to_radians(), 120f64.to_radians()],
            centre_to_wheel: 0.1,
            wheel_radius: 0.0177,
        },
        servo: ServoCurve::new(vec![
            [0.0, 0.0],
            [4.0, 0.0],
            [5.0, 0.45],
            [6.0, 0.95],
            [8.0, 1.9],
            [10.0, 2.75],
            [12.0, 3.45],
            [14.0, 4.0],
            [16.0, 4.4],
            [18.0, 4.65],
            [20.0, 4.8],
        ])
        .unwrap(),
        max_shaft_speed: 4.8,
        speed_limit: 0.085,
        heading_gain: 5.0,
        observer: ObserverGains {
            k_pos: 5.0,
            k_heading: 5.0,
        },
        obstacle: Some(AvoidanceParams {
            distance: 0.3,
            gain: 1.0,
            sensing_factor: 1.5,
        }),
        collision: Some(AvoidanceParams {
            distance: 0.3,
            gain: 1.0,
            sensing_factor: 1.5,
        }),
        avoidance: omni_controllers::agent_config::AvoidanceMode::Thesis,
        target: None,
        formation: Some(std::sync::Arc::new(FormationConfig {
            graph: graph.clone(),
            shapes: vec![FormationShape::from_positions(&graph, &xf).unwrap()],
            mission_velocity_in_chain: true,
            leader_feedback: true,
        })),
        mission: MissionPlan::InitMove(InitMovePlan {
            target: [3.0, 0.0],
            gain: 0.5,
            speed_limit: 0.085,
            formation_tolerance: 0.02,
        }),
        leader: 0,
    }
}

fn neighbours(robots: usize) -> Vec<AgentMessage> {
    (0..robots)
        .map(|i| AgentMessage {
            robot: i,
            stamp: 0.0,
            position: [(i % 3) as f64 * 0.62, (i / 3) as f64 * 0.58 + 0.01],
            velocity: [0.05, 0.0],
            mission: (i == 0).then_some(MissionBroadcast {
                state: MissionState::Move,
                formation: 0,
                velocity: [0.08, 0.0],
            }),
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    // Two obstacles within sensing range of robot 1 at (0.62, 0.01), one on its course.
    let obstacles = [Vec2::new(0.95, 0.05), Vec2::new(0.7, -0.35)];
    for (name, robot, robots) in [
        ("agent_tick_follower", 1, 6),
        ("agent_tick_leader", 0, 6),
        ("agent_tick_follower_20_neighbours", 1, 21),
    ] {
        let neighbours = neighbours(robots);
        let p = neighbours[robot].position;
        let mut agent = Agent::new(config(robot, robots), Pose2::new(p[0], p[1], 0.05), 0.0).unwrap();
        let mut t = 0.0;
        let mut obstacle_active = false;
        c.bench_function(name, |b| {
            b.iter(|| {
                t += 0.1;
                let out = agent.tick(black_box(&AgentInput {
                    time: t,
                    camera: Some(Pose2::new(p[0], p[1], 0.05)),
                    neighbours: &neighbours,
                    obstacles: &obstacles,
                    target: None,
                }));
                obstacle_active |= out.record.obstacle_active.is_some();
                black_box(out)
            })
        });
        assert!(
            obstacle_active || robot == 0,
            "the benchmark exercises the obstacle task"
        );
        if robots > 6 {
            // Percentiles of single ticks, clock reads included (about 20 ns each).
            let mut ns: Vec<u128> = (0..100_000)
                .map(|_| {
                    t += 0.1;
                    let input = AgentInput {
                        time: t,
                        camera: Some(Pose2::new(p[0], p[1], 0.05)),
                        neighbours: &neighbours,
                        obstacles: &obstacles,
                        target: None,
                    };
                    let started = std::time::Instant::now();
                    black_box(agent.tick(black_box(&input)));
                    started.elapsed().as_nanos()
                })
                .collect();
            ns.sort_unstable();
            let at = |q: f64| ns[((ns.len() - 1) as f64 * q) as usize] as f64 / 1e3;
            println!(
                "{name}: tick latency over 10^5 ticks: median {:.2} us, p99 {:.2} us, max {:.1} us",
                at(0.5),
                at(0.99),
                at(1.0)
            );
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
