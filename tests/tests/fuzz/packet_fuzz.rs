//! Mutation fuzzing of the lab protocol's decoder and inbox: valid packets of every kind
//! with bytes flipped, cut, extended, and numbers set to NaN, infinities and the edges of
//! a float; half of them tagged anew under the lab's key (a sender with the key and a
//! bug), so that the body's decoder behind the tag is fuzzed too, half left with the tag
//! they had (a stranger, or bytes changed on the way: never decoded). Nothing may panic;
//! whatever decodes must encode back to the very same bytes (one layout per packet), and
//! the inbox keeps no state for what it drops.
//! `OMNI_FUZZ_EXECS` sets the executions (default 3000; `make fuzz` runs 10^6).

use omni_protocol::{
    DecodeError, Header, Inbox, InboxLimits, LAB, LabKey, Packet, TAG_LEN, ValueRanges, decode, encode, seal,
};
use omni_twin::seed::SplitMix64;

/// Values that break number handling.
const EXTREMES: [f64; 9] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN_POSITIVE,
    4e-324,
    -0.0,
    1e300,
    -1e-300,
];

fn seeds() -> Vec<Vec<u8>> {
    let h = Header {
        run: 77,
        sender: 1,
        epoch: 3,
        seq: 5,
    };
    let lab = Header { sender: LAB, ..h };
    let packets = [
        Packet::CameraPose(
            lab,
            omni_protocol::CameraPose {
                robot: 1,
                frame: 3,
                exposed_at: 1.0,
                x: 0.1,
                y: -0.2,
                psi: 0.3,
                sent_at: 1.01,
            },
        ),
        Packet::Broadcast(
            h,
            omni_protocol::Broadcast {
                stamp: 1.0,
                position: [0.4, 0.5],
                heading: 0.0,
                velocity: [0.01, 0.0],
                yaw_rate: 0.0,
                mission: Some(omni_protocol::MissionFields {
                    state: 1,
                    formation: 0,
                    velocity: [0.02, 0.0],
                }),
            },
        ),
        Packet::WheelCommand(
            h,
            omni_protocol::WheelCommand {
                stamp: 1.0,
                wheel_speeds: [1.0, 2.0, 3.0],
                servo_commands: [4.0, 5.0, 6.0],
            },
        ),
        Packet::WheelState(
            lab,
            omni_protocol::WheelState {
                stamp: 1.0,
                shaft_speeds: [1.0, 2.0, 3.0],
                angles: [0.0; 3],
            },
        ),
        Packet::RunControl(
            lab,
            omni_protocol::RunControl {
                command: omni_protocol::RunCommand::Stop,
                at: 3.0,
            },
        ),
    ];
    packets.iter().map(|p| encode(p, &key())).collect()
}

fn key() -> LabKey {
    LabKey::new([0x3c; 32])
}

/// One to four random edits of `seed`.
fn mutate(seed: &[u8], rng: &mut SplitMix64) -> Vec<u8> {
    let mut b = seed.to_vec();
    let mut below = |n: usize| (rng.next_u64() % n.max(1) as u64) as usize;
    for _ in 0..1 + below(4) {
        let at = below(b.len() + 1);
        match below(6) {
            0 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] ^= 1 << below(8);
            }
            1 => b.truncate(at),
            2 => {
                let n = below(40);
                b.splice(at..at, (0..n).map(|_| below(256) as u8));
            }
            3 if b.len() >= 8 => {
                // A number field set to an extreme.
                let i = at.min(b.len() - 8);
                b[i..i + 8].copy_from_slice(&EXTREMES[below(EXTREMES.len())].to_le_bytes());
            }
            4 if b.len() >= 4 => {
                // A header byte (version, kind, length) set at random.
                let i = 2 + below(10).min(b.len() - 3);
                b[i] = below(256) as u8;
            }
            _ => {
                let end = (at + below(8)).min(b.len());
                b[at..end].iter_mut().for_each(|c| *c = below(256) as u8);
            }
        }
    }
    b
}

fn execs() -> usize {
    std::env::var("OMNI_FUZZ_EXECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000)
}

#[test]
fn packet_decoder_never_panics_and_what_decodes_encodes_back_byte_for_byte() {
    let seeds = seeds();
    let mut rng = SplitMix64::new(0x0f22_0a17);
    let mut inbox = Inbox::new(
        InboxLimits {
            run: 77,
            robots: 2,
            max_age_s: 5.0,
            max_ahead_s: 0.5,
            ranges: ValueRanges::LOOSE,
        },
        key(),
    );
    let from = "127.0.0.1:9".parse().unwrap();
    let (mut decoded, mut refused, mut strangers) = (0usize, 0usize, 0usize);
    for k in 0..execs() {
        let mutated = mutate(&seeds[k % seeds.len()], &mut rng);
        let resealed = k % 2 == 0 && mutated.len() >= TAG_LEN;
        let input = if resealed {
            seal(&key(), mutated[..mutated.len() - TAG_LEN].to_vec())
        } else {
            mutated
        };
        let outcome = std::panic::catch_unwind(|| decode(&input, &key()));
        match outcome {
            Ok(Ok(p)) => {
                assert_eq!(
                    encode(&p, &key()),
                    input,
                    "execution {k}: decodes but does not round-trip"
                );
                decoded += 1;
            }
            Ok(Err(e)) => {
                assert!(!e.to_string().is_empty());
                strangers += (e == DecodeError::Unauthenticated) as usize;
                refused += 1;
            }
            Err(_) => panic!("execution {k}: decode panicked on {input:02x?}"),
        }
        inbox.accept(&input, from, 1.0);
    }
    let c = inbox.counts;
    println!(
        "packets: {} executions, {decoded} decoded, {refused} refused ({strangers} unauthenticated); inbox {c:?}",
        execs()
    );
    assert_eq!(c.accepted + c.dropped(), execs() as u64);
    assert_eq!(c.unauthenticated, strangers as u64);
    assert!(
        refused > execs() / 2 && decoded > 0 && strangers > execs() / 4,
        "{decoded} decoded, {refused} refused, {strangers} unauthenticated"
    );
}
