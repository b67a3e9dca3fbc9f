//! The cost of the lab key's tag: one wheel command and one camera pose framed (encoded
//! and tagged) and then verified and decoded, as a robot and the world do for every
//! packet; and, beside them, the same packets through an inbox (tag, run, ranges,
//! window).

use criterion::{Criterion, criterion_group, criterion_main};
use omni_protocol::{CameraPose, Inbox, InboxLimits, LAB, LabKey, Outgoing, Packet, ValueRanges, WheelCommand, decode};
use std::hint::black_box;
use std::net::SocketAddr;

fn packets() -> [Packet; 2] {
    let h = omni_protocol::Header {
        run: 7,
        sender: 0,
        epoch: 0,
        seq: 0,
    };
    [
        Packet::WheelCommand(
            h,
            WheelCommand {
                stamp: 1.0,
                wheel_speeds: [2.0, -2.0, 0.5],
                servo_commands: [10.0, -10.0, 5.0],
            },
        ),
        Packet::CameraPose(
            omni_protocol::Header { sender: LAB, ..h },
            CameraPose {
                robot: 0,
                frame: 1,
                exposed_at: 1.0,
                x: 0.1,
                y: 0.2,
                psi: 0.3,
                sent_at: 1.01,
            },
        ),
    ]
}

fn codec(c: &mut Criterion) {
    let key = LabKey::new([0x5a; 32]);
    for (name, packet) in ["wheel_command", "camera_pose"].into_iter().zip(packets()) {
        let mut out = Outgoing::in_epoch(7, packet.header().sender, key.clone(), 1);
        c.bench_function(&format!("packet/{name}/encode_and_verify"), |b| {
            b.iter(|| {
                let bytes = out.frame(black_box(packet));
                black_box(decode(&bytes, &key).unwrap());
            })
        });
        let mut inbox = Inbox::new(
            InboxLimits {
                run: 7,
                robots: 4,
                max_age_s: 5.0,
                max_ahead_s: 0.5,
                ranges: ValueRanges::LOOSE,
            },
            key.clone(),
        );
        let from: SocketAddr = "127.0.0.1:9".parse().unwrap();
        c.bench_function(&format!("packet/{name}/encode_and_inbox"), |b| {
            b.iter(|| {
                let bytes = out.frame(black_box(packet));
                black_box(inbox.accept(&bytes, from, 1.0).unwrap());
            })
        });
    }
}

criterion_group!(benches, codec);
criterion_main!(benches);
