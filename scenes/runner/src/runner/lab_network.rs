//! The lab network of the `full` fidelity: the lab PC's pose packets and the robots'
//! broadcasts travel with a delay, a jitter (so packets may overtake each other) and a
//! loss per packet and receiver, all drawn from the scene's seed.

use super::clock::{SimClock, SimSet};
use super::robot::{CameraInbox, ReceivedPose, RobotIndex};
pub use crate::output::lab_stats::NetworkStats;
use bevy::prelude::*;
use omni_controllers::{AgentMessage, Pose2};
use omni_scene::SceneNetwork;
use omni_twin::seed::SplitMix64;

/// What travels.
#[derive(Clone, Copy, Debug)]
pub enum Packet {
    /// The lab PC's pose of robot `to`, from a frame exposed at `exposed_at` (s).
    Pose {
        /// Receiver (0-based).
        to: usize,
        /// Tracked pose.
        pose: Pose2,
        /// When the frame was exposed (s).
        exposed_at: f64,
    },
    /// A robot's broadcast, on its way to robot `to`.
    Message {
        /// Receiver (0-based).
        to: usize,
        /// The broadcast.
        message: AgentMessage,
    },
}

impl Packet {
    /// Its receiver (robot index from 0).
    pub fn to(&self) -> usize {
        match *self {
            Packet::Pose { to, .. } | Packet::Message { to, .. } => to,
        }
    }
}

/// The packets in flight.
#[derive(Resource, Debug)]
pub struct LabNetwork {
    params: SceneNetwork,
    rng: SplitMix64,
    /// (due tick, send order, sent at tick, packet).
    in_flight: Vec<(u64, u64, u64, Packet)>,
    next_seq: u64,
    /// Per receiver: the send order of the newest packet delivered.
    newest: Vec<u64>,
    delay_sum: f64,
    /// Counts so far.
    pub stats: NetworkStats,
}

impl LabNetwork {
    /// A network for `robots` receivers.
    pub fn new(params: SceneNetwork, robots: usize, seed: u64) -> Self {
        Self {
            params,
            rng: SplitMix64::new(seed ^ 0x6e65_7477_6f72_6b21),
            in_flight: Vec::new(),
            next_seq: 0,
            newest: vec![0; robots],
            delay_sum: 0.0,
            stats: NetworkStats::default(),
        }
    }

    /// Sends `packet` at `clock`'s time: lost, or due after the delay and jitter.
    pub fn send(&mut self, clock: &SimClock, packet: Packet) {
        self.send_faulted(clock, packet, 0.0, false);
    }

    /// [`LabNetwork::send`] under faults: `extra_delay` (s) more, or lost anyway when
    /// `fault_lost` (the network's own draws are made either way, so that a fault does not
    /// shift them).
    pub fn send_faulted(&mut self, clock: &SimClock, packet: Packet, extra_delay: f64, fault_lost: bool) {
        self.stats.sent += 1;
        self.next_seq += 1;
        let lost = self.params.loss > 0.0 && self.rng.uniform(0.0, 1.0) < self.params.loss;
        let jitter = if self.params.jitter > 0.0 {
            self.rng.uniform(0.0, self.params.jitter)
        } else {
            0.0
        };
        if lost || fault_lost {
            self.stats.lost += 1;
            return;
        }
        let ticks = ((self.params.delay + jitter + extra_delay) / clock.step - 1e-9)
            .ceil()
            .max(0.0) as u64;
        self.in_flight
            .push((clock.tick + ticks, self.next_seq, clock.tick, packet));
    }

    /// Takes the packets due by `clock`'s tick, in order of arrival.
    fn due(&mut self, clock: &SimClock) -> Vec<Packet> {
        let mut due: Vec<_> = Vec::new();
        self.in_flight.retain(|p| {
            if p.0 <= clock.tick {
                due.push(*p);
                false
            } else {
                true
            }
        });
        due.sort_by_key(|p| (p.0, p.1));
        due.into_iter()
            .map(|(_, seq, sent, packet)| {
                if let Some(n) = self.newest.get_mut(packet.to()) {
                    if seq < *n {
                        self.stats.reordered += 1;
                    }
                    *n = (*n).max(seq);
                }
                self.stats.delivered += 1;
                self.delay_sum += (clock.tick - sent) as f64 * clock.step;
                self.stats.mean_delay_s = self.delay_sum / self.stats.delivered as f64;
                packet
            })
            .collect()
    }
}

/// Robot broadcasts of the current step, for the network to carry.
#[derive(Resource, Debug, Default)]
pub struct AgentOutbox(pub Vec<AgentMessage>);

/// What a robot has heard from each of the others: the newest broadcast per sender.
#[derive(Component, Debug, Clone, Default)]
pub struct NeighbourInbox(pub Vec<AgentMessage>);

/// The freshest camera pose a robot has received, with its exposure time.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct PoseStamp(pub Option<f64>);

/// Packets due for robots whose controllers run outside the twin
/// ([`super::robot::ExternalBody`]): the bridge to their processes takes them each step
/// and sends them on over the lab protocol.
#[derive(Resource, Debug, Default)]
pub struct ExternalMail {
    /// Per robot (from 0): whether its controller is outside.
    pub external: Vec<bool>,
    /// Packets delivered to those robots, in order of arrival, until taken.
    pub packets: Vec<Packet>,
}

impl ExternalMail {
    /// Whether `packet` is for a robot outside the twin.
    fn wants(&self, packet: &Packet) -> bool {
        self.external.get(packet.to()).copied().unwrap_or(false)
    }
}

fn deliver(
    clock: Res<SimClock>,
    mut network: ResMut<LabNetwork>,
    mut robots: Query<(&RobotIndex, &mut CameraInbox, &mut PoseStamp, &mut NeighbourInbox)>,
    mail: Option<ResMut<ExternalMail>>,
) {
    let mut packets = network.due(&clock);
    if let Some(mut mail) = mail {
        let (outside, inside): (Vec<Packet>, Vec<Packet>) = packets.into_iter().partition(|p| mail.wants(p));
        mail.packets.extend(outside);
        packets = inside;
    }
    if packets.is_empty() {
        return;
    }
    for (index, mut inbox, mut stamp, mut heard) in &mut robots {
        for p in &packets {
            match *p {
                // A robot keeps the freshest pose by its exposure time: a late packet
                // that an earlier-exposed frame overtook is ignored.
                Packet::Pose { to, pose, exposed_at } if to == index.0 && stamp.0.is_none_or(|t| exposed_at > t) => {
                    inbox.0 = Some(ReceivedPose { pose, exposed_at });
                    stamp.0 = Some(exposed_at);
                }
                Packet::Message { to, message } if to == index.0 => {
                    if let Some(slot) = heard.0.get_mut(message.robot)
                        && message.stamp >= slot.stamp
                    {
                        *slot = message;
                    }
                }
                _ => {}
            }
        }
    }
}

fn broadcast(
    clock: Res<SimClock>,
    mut outbox: ResMut<AgentOutbox>,
    mut network: ResMut<LabNetwork>,
    mut faults: Option<ResMut<super::fault_injector::FaultInjector>>,
) {
    let robots = network.newest.len();
    for m in outbox.0.drain(..) {
        for to in (0..robots).filter(|&to| to != m.robot) {
            let (delay, lost) = faults.as_mut().map_or((0.0, false), |f| f.packet(Some(m.robot), to));
            network.send_faulted(&clock, Packet::Message { to, message: m }, delay, lost);
        }
    }
}

/// Carries poses and broadcasts; install [`LabNetwork`] with it.
pub struct LabNetworkPlugin;

impl Plugin for LabNetworkPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<AgentOutbox>()
            .add_systems(FixedUpdate, deliver.in_set(SimSet::Sense).in_set(LabPcSet::Deliver))
            .add_systems(FixedUpdate, broadcast.in_set(SimSet::Physics));
    }
}

/// Order inside [`SimSet::Sense`] at `full` fidelity: the camera exposes, the lab PC
/// tracks and sends, then the network delivers what is due.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LabPcSet {
    /// Frames exposed and delivered to the lab PC.
    Expose,
    /// Frames tracked, poses sent.
    Track,
    /// Packets due handed to the robots.
    Deliver,
}

#[cfg(test)]
mod tests {
    use super::super::plugin_test_app::{app_for, thesis_scene};
    use super::*;
    use bevy::time::TimeUpdateStrategy;
    use omni_controllers::Agent;

    #[test]
    fn poses_and_broadcasts_arrive_after_the_delay_and_a_stale_pose_is_ignored() {
        let scene = thesis_scene("4.7-four-robot-square-lab", &[]);
        let n = scene.robots.len();
        let params = SceneNetwork {
            delay: 0.05,
            jitter: 0.0,
            loss: 0.0,
        };
        let mut app = app_for(&scene);
        app.add_plugins(LabNetworkPlugin)
            .insert_resource(LabNetwork::new(params, n, scene.seed));
        let first: Vec<AgentMessage> = (0..n)
            .map(|i| {
                Agent::new(scene.agents[i].clone(), scene.robots[i].pose, 0.0)
                    .unwrap()
                    .last_message()
            })
            .collect();
        let robots: Vec<Entity> = (0..n)
            .map(|i| {
                let inbox = (
                    CameraInbox::default(),
                    PoseStamp::default(),
                    NeighbourInbox(first.clone()),
                );
                app.world_mut().spawn((RobotIndex(i), inbox)).id()
            })
            .collect();
        let clock = *app.world().resource::<SimClock>();
        let pose = Pose2::new(0.1, 0.2, 0.3);
        let mut network = app.world_mut().resource_mut::<LabNetwork>();
        network.send(
            &clock,
            Packet::Pose {
                to: 1,
                pose,
                exposed_at: 0.0,
            },
        );
        // Sent later but from an earlier frame: must not replace the fresher pose.
        let stale = Pose2::new(9.0, 9.0, 0.0);
        network.send(
            &clock,
            Packet::Pose {
                to: 1,
                pose: stale,
                exposed_at: -0.25,
            },
        );
        let mut said = first[0];
        said.stamp = 0.1;
        said.position = [0.7, -0.1];
        app.world_mut().resource_mut::<AgentOutbox>().0.push(said);

        let step = |app: &mut App, n| {
            app.insert_resource(TimeUpdateStrategy::FixedTimesteps(n));
            app.update();
        };
        let inbox = |app: &App, i: usize| app.world().get::<CameraInbox>(robots[i]).unwrap().0;
        let heard = |app: &App, i: usize| app.world().get::<NeighbourInbox>(robots[i]).unwrap().0[0];
        step(&mut app, 5); // ticks 0 to 4: 0.05 s is due at tick 5
        assert!(inbox(&app, 1).is_none() && heard(&app, 1) == first[0]);
        step(&mut app, 1);
        assert_eq!(inbox(&app, 1), Some(ReceivedPose { pose, exposed_at: 0.0 }));
        assert!([0, 2, 3].iter().all(|&i| inbox(&app, i).is_none()));
        assert!(
            [1, 2, 3].iter().all(|&i| heard(&app, i) == said),
            "the others hear robot 1"
        );
        assert_eq!(heard(&app, 0), first[0], "a robot does not hear itself");
        let stats = app.world().resource::<LabNetwork>().stats;
        assert_eq!((stats.sent, stats.lost, stats.delivered), (2 + 3, 0, 5));
        assert!((stats.mean_delay_s - 0.05).abs() < 1e-12, "{stats:?}");
    }
}
