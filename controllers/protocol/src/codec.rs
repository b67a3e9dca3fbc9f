//! Bytes on the wire: a 20-byte header, the fixed-size body of its kind, little-endian, and
//! a 16-byte tag that authenticates both (the layout table is `docs/protocol.md`).

use super::lab_key::{LabKey, TAG_LEN};
use super::message::*;

/// The first two bytes of every packet: `OT`.
pub const MAGIC: [u8; 2] = *b"OT";

/// The protocol version this crate speaks (header byte 2).
pub const VERSION: u8 = 2;

/// Header size (bytes).
pub const HEADER_LEN: usize = 20;

/// Why bytes are not a packet.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// Fewer bytes than a header and a tag.
    #[error("{0} bytes: shorter than the 20-byte header and the 16-byte tag")]
    Short(usize),
    /// The first two bytes are not `OT`.
    #[error("does not start with `OT`: not an omnitwin packet")]
    Magic,
    /// Another version of the protocol.
    #[error("protocol version {0}; this program speaks version {VERSION}")]
    Version(u8),
    /// The tag is not the lab key's for these bytes: a stranger's packet, another lab's
    /// key, or bytes changed on the way. Nothing of it is read.
    #[error("the tag does not match the lab's key: not from this lab, or changed on the way")]
    Unauthenticated,
    /// An unknown kind code.
    #[error("unknown packet kind {0}")]
    UnknownKind(u8),
    /// The length field or the datagram's size is not the kind's.
    #[error("{kind:?} is {want} bytes of body; the packet has {got}")]
    Length {
        /// The kind in the header.
        kind: Kind,
        /// Body bytes there (or claimed by the length field).
        got: usize,
        /// Body bytes of the kind.
        want: usize,
    },
    /// A number that is NaN or infinite.
    #[error("{0} is not a finite number")]
    NotFinite(&'static str),
    /// A field outside its codes (a run command, a flag) or reserved bytes not zero.
    #[error("{0} holds a value the protocol does not define")]
    Undefined(&'static str),
}

/// The kind, header and claimed body length of a datagram at least a header long.
fn read_header(bytes: &[u8]) -> Result<(Kind, Header, usize), DecodeError> {
    let kind = Kind::from_code(bytes[3]).ok_or(DecodeError::UnknownKind(bytes[3]))?;
    let mut r = Reader { bytes, at: 4 };
    let (run, sender, claimed, epoch, seq) = (r.u32(), r.u16(), r.u16() as usize, r.u32(), r.u32());
    let header = Header {
        run,
        sender,
        epoch,
        seq,
    };
    Ok((kind, header, claimed))
}

/// The kind and header of a datagram that [`decode`] refused after checking its tag (its
/// numbers not finite): the sender's own, to be told why.
pub fn header_of(datagram: &[u8]) -> Option<(Kind, Header)> {
    (datagram.len() >= HEADER_LEN + TAG_LEN)
        .then(|| read_header(datagram).ok())
        .flatten()
        .map(|(kind, header, _)| (kind, header))
}

/// The bytes of `packet`: 20 bytes of header, its body and the tag under `key`.
pub fn encode(packet: &Packet, key: &LabKey) -> Vec<u8> {
    seal(key, encode_unsealed(packet))
}

/// `unsealed` (a header and a body) with its tag under `key` appended.
pub fn seal(key: &LabKey, mut unsealed: Vec<u8>) -> Vec<u8> {
    let tag = key.tag(&unsealed);
    unsealed.extend_from_slice(&tag);
    unsealed
}

/// The header and body of `packet`, without the tag.
fn encode_unsealed(packet: &Packet) -> Vec<u8> {
    let kind = packet.kind();
    let h = packet.header();
    let mut w = Writer(Vec::with_capacity(HEADER_LEN + kind.body_len() + TAG_LEN));
    w.0.extend_from_slice(&MAGIC);
    w.u8(VERSION);
    w.u8(kind as u8);
    w.u32(h.run);
    w.u16(h.sender);
    w.u16(kind.body_len() as u16);
    w.u32(h.epoch);
    w.u32(h.seq);
    match packet {
        Packet::CameraPose(_, p) => {
            w.u16(p.robot);
            w.u16(0);
            w.u32(p.frame);
            for v in [p.exposed_at, p.x, p.y, p.psi, p.sent_at] {
                w.f64(v);
            }
        }
        Packet::Broadcast(_, b) => {
            for v in [
                b.stamp,
                b.position[0],
                b.position[1],
                b.heading,
                b.velocity[0],
                b.velocity[1],
                b.yaw_rate,
            ] {
                w.f64(v);
            }
            let m = b.mission.unwrap_or(MissionFields {
                state: 0,
                formation: 0,
                velocity: [0.0; 2],
            });
            w.u8(b.mission.is_some() as u8);
            w.u8(m.state);
            w.u16(m.formation);
            w.u32(0);
            w.f64(m.velocity[0]);
            w.f64(m.velocity[1]);
        }
        Packet::WheelCommand(_, c) => {
            w.f64(c.stamp);
            c.wheel_speeds.iter().chain(&c.servo_commands).for_each(|&v| w.f64(v));
        }
        Packet::WheelState(_, s) => {
            w.f64(s.stamp);
            s.shaft_speeds.iter().chain(&s.angles).for_each(|&v| w.f64(v));
        }
        Packet::RunControl(_, r) => {
            w.u8(r.command as u8);
            w.0.extend_from_slice(&[0; 7]);
            w.f64(r.at);
        }
    }
    debug_assert_eq!(w.0.len(), HEADER_LEN + kind.body_len());
    w.0
}

/// The packet in `datagram`, authenticated under `key`, or what is wrong with it. Only
/// the size, the magic and the version are looked at before the tag is checked, so that
/// an old program's packets are told apart from a stranger's.
pub fn decode(datagram: &[u8], key: &LabKey) -> Result<Packet, DecodeError> {
    let n = datagram.len();
    if n < HEADER_LEN + TAG_LEN {
        return Err(DecodeError::Short(n));
    }
    if datagram[..2] != MAGIC {
        return Err(DecodeError::Magic);
    }
    if datagram[2] != VERSION {
        return Err(DecodeError::Version(datagram[2]));
    }
    let (bytes, tag) = datagram.split_at(n - TAG_LEN);
    if !key.verify(bytes, tag) {
        return Err(DecodeError::Unauthenticated);
    }
    let (kind, header, claimed) = read_header(bytes)?;
    let mut r = Reader { bytes, at: HEADER_LEN };
    let want = kind.body_len();
    let got = bytes.len() - HEADER_LEN;
    if claimed != want || got != want {
        let got = if claimed != want { claimed } else { got };
        return Err(DecodeError::Length { kind, got, want });
    }
    Ok(match kind {
        Kind::CameraPose => {
            let robot = r.u16();
            r.zero(2, "camera pose reserved bytes")?;
            Packet::CameraPose(
                header,
                CameraPose {
                    robot,
                    frame: r.u32(),
                    exposed_at: r.f64("exposed_at")?,
                    x: r.f64("x")?,
                    y: r.f64("y")?,
                    psi: r.f64("psi")?,
                    sent_at: r.f64("sent_at")?,
                },
            )
        }
        Kind::Broadcast => {
            let stamp = r.f64("stamp")?;
            let position = [r.f64("x")?, r.f64("y")?];
            let heading = r.f64("heading")?;
            let velocity = [r.f64("vx")?, r.f64("vy")?];
            let yaw_rate = r.f64("yaw_rate")?;
            let (flag, state, formation) = (r.u8(), r.u8(), r.u16());
            r.zero(4, "broadcast reserved bytes")?;
            let mission_velocity = [r.f64("mission vx")?, r.f64("mission vy")?];
            let mission = match flag {
                1 => Some(MissionFields {
                    state,
                    formation,
                    velocity: mission_velocity,
                }),
                0 if state == 0 && formation == 0 && mission_velocity == [0.0; 2] => None,
                _ => return Err(DecodeError::Undefined("the mission flag")),
            };
            Packet::Broadcast(
                header,
                Broadcast {
                    stamp,
                    position,
                    heading,
                    velocity,
                    yaw_rate,
                    mission,
                },
            )
        }
        Kind::WheelCommand => Packet::WheelCommand(
            header,
            WheelCommand {
                stamp: r.f64("stamp")?,
                wheel_speeds: r.three("wheel speed")?,
                servo_commands: r.three("servo command")?,
            },
        ),
        Kind::WheelState => Packet::WheelState(
            header,
            WheelState {
                stamp: r.f64("stamp")?,
                shaft_speeds: r.three("shaft speed")?,
                angles: r.three("wheel angle")?,
            },
        ),
        Kind::RunControl => {
            let command = match r.u8() {
                1 => RunCommand::Start,
                2 => RunCommand::Stop,
                3 => RunCommand::Reset,
                4 => RunCommand::Step,
                5 => RunCommand::Listening,
                _ => return Err(DecodeError::Undefined("the run command")),
            };
            r.zero(7, "run control reserved bytes")?;
            Packet::RunControl(
                header,
                RunControl {
                    command,
                    at: r.f64("at")?,
                },
            )
        }
    })
}

struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
}

/// Reads fields in order; the length was checked, so every read is in bounds.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let out: [u8; N] = self.bytes[self.at..self.at + N].try_into().expect("length checked");
        self.at += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn f64(&mut self, field: &'static str) -> Result<f64, DecodeError> {
        let v = f64::from_le_bytes(self.take());
        if v.is_finite() {
            Ok(v)
        } else {
            Err(DecodeError::NotFinite(field))
        }
    }
    fn three(&mut self, field: &'static str) -> Result<[f64; 3], DecodeError> {
        Ok([self.f64(field)?, self.f64(field)?, self.f64(field)?])
    }
    fn zero(&mut self, n: usize, field: &'static str) -> Result<(), DecodeError> {
        let all_zero = self.bytes[self.at..self.at + n].iter().all(|&b| b == 0);
        self.at += n;
        if all_zero {
            Ok(())
        } else {
            Err(DecodeError::Undefined(field))
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The key of the golden packets and of `docs/protocol.md`'s test vectors: the bytes
    /// 0x00 to 0x1f.
    pub fn test_key() -> LabKey {
        LabKey::new(std::array::from_fn(|k| k as u8))
    }

    fn header() -> Header {
        Header {
            run: 0x0102_0304,
            sender: 2,
            epoch: 0x6500_0000,
            seq: 7,
        }
    }

    /// One packet of each kind, with values whose bytes are easy to read (1.0 is
    /// `000000000000f03f`, -0.5 is `000000000000e0bf`).
    pub fn one_of_each() -> Vec<Packet> {
        let h = header();
        vec![
            Packet::CameraPose(
                Header { sender: LAB, ..h },
                CameraPose {
                    robot: 3,
                    frame: 42,
                    exposed_at: 1.0,
                    x: -0.5,
                    y: 0.25,
                    psi: 2.0,
                    sent_at: 1.5,
                },
            ),
            Packet::Broadcast(
                h,
                Broadcast {
                    stamp: 1.0,
                    position: [-0.5, 0.25],
                    heading: 2.0,
                    velocity: [0.5, -0.25],
                    yaw_rate: 0.0,
                    mission: Some(MissionFields {
                        state: 2,
                        formation: 1,
                        velocity: [0.125, 0.0],
                    }),
                },
            ),
            Packet::WheelCommand(
                h,
                WheelCommand {
                    stamp: 1.0,
                    wheel_speeds: [2.0, -2.0, 0.5],
                    servo_commands: [10.0, -10.0, 5.0],
                },
            ),
            Packet::WheelState(
                Header { sender: LAB, ..h },
                WheelState {
                    stamp: 1.0,
                    shaft_speeds: [2.0, -2.0, 0.5],
                    angles: [0.25, -0.25, 4.0],
                },
            ),
            Packet::RunControl(
                Header { sender: LAB, ..h },
                RunControl {
                    command: RunCommand::Start,
                    at: 0.0,
                },
            ),
        ]
    }

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    /// The header of the golden packets: `OT`, version 2, the kind, run 0x01020304, the
    /// sender, the body length, epoch 0x65000000 and sequence number 7.
    fn golden_header(kind: u8, sender: &str, len: u16) -> String {
        format!(
            "4f5402{kind:02x}04030201{sender}{}0000006507000000",
            hex(&len.to_le_bytes())
        )
    }

    #[test]
    fn every_message_has_its_pinned_bytes_and_tag() {
        let (one, half_neg, quarter, two) = (
            "000000000000f03f",
            "000000000000e0bf",
            "000000000000d03f",
            "0000000000000040",
        );
        let zero = "0000000000000000";
        // The tags are Python's `hmac.new(bytes(range(32)), data, hashlib.sha256)
        // .digest()[:16]` of the bytes before them (docs/protocol.md).
        let expected = [
            // robot 3, reserved, frame 42, exposed 1.0, x -0.5, y 0.25, psi 2.0, sent 1.5
            format!(
                "{}03000000{}{one}{half_neg}{quarter}{two}000000000000f83f{}",
                golden_header(1, "ffff", 48),
                "2a000000",
                "c115808e036dbc98a7df58952875d938"
            ),
            // stamp, x, y, heading, vx 0.5, vy -0.25, yaw rate 0; mission: flag 1, state 2,
            // formation 1, reserved, v = (0.125, 0)
            format!(
                "{}{one}{half_neg}{quarter}{two}000000000000e03f000000000000d0bf{zero}0102010000000000000000000000c03f{zero}{}",
                golden_header(2, "0200", 80),
                "969e327d4fc2b112e314ead8bf2981c0"
            ),
            // stamp, wheel speeds 2, -2, 0.5, servo commands 10, -10, 5
            format!(
                "{}{one}{two}00000000000000c0000000000000e03f000000000000244000000000000024c00000000000001440{}",
                golden_header(3, "0200", 56),
                "c2992ec7b6accdbdd63c1bf05e4a9995"
            ),
            // stamp, shaft speeds 2, -2, 0.5, angles 0.25, -0.25, 4
            format!(
                "{}{one}{two}00000000000000c0000000000000e03f{quarter}000000000000d0bf0000000000001040{}",
                golden_header(4, "ffff", 56),
                "feda0abad35abd42da5c9465f000fa23"
            ),
            // start, seven reserved bytes, at 0
            format!(
                "{}0100000000000000{zero}{}",
                golden_header(5, "ffff", 16),
                "8c56582cd815fe7cea1a972ed5ab6f3b"
            ),
        ];
        let key = test_key();
        for (p, want) in one_of_each().iter().zip(expected) {
            let bytes = encode(p, &key);
            assert_eq!(hex(&bytes), want, "{:?}", p.kind());
            assert_eq!(bytes.len(), HEADER_LEN + p.kind().body_len() + TAG_LEN);
            assert_eq!(decode(&bytes, &key).as_ref(), Ok(p));
        }
    }

    #[test]
    fn a_lockstep_step_has_its_pinned_bytes_and_tag() {
        // A step at run time 0.5 s of the golden header (docs/protocol.md).
        let Packet::RunControl(h, _) = one_of_each()[4] else {
            unreachable!("the fifth golden packet is run control")
        };
        let step = Packet::RunControl(
            h,
            RunControl {
                command: RunCommand::Step,
                at: 0.5,
            },
        );
        let want = format!(
            "{}0400000000000000000000000000e03f{}",
            golden_header(5, "ffff", 16),
            "1f690bf962eb33d98a304b117c7e0128"
        );
        assert_eq!(hex(&encode(&step, &test_key())), want);
    }

    /// `bytes` with one byte changed and the tag made anew, as a sender with the key but
    /// a bug would send it.
    fn resealed(bytes: &[u8], at: usize, value: u8) -> Vec<u8> {
        let mut b = bytes[..bytes.len() - TAG_LEN].to_vec();
        b[at] = value;
        seal(&test_key(), b)
    }

    #[test]
    fn each_defect_is_named() {
        let key = test_key();
        let good = encode(&one_of_each()[0], &key);
        assert_eq!(decode(&good[..30], &key), Err(DecodeError::Short(30)));
        let mut b = good.clone();
        b[0] = b'X';
        assert_eq!(decode(&b, &key), Err(DecodeError::Magic));
        let mut b = good.clone();
        b[2] = 1;
        assert_eq!(decode(&b, &key), Err(DecodeError::Version(1)));
        assert_eq!(decode(&resealed(&good, 3, 9), &key), Err(DecodeError::UnknownKind(9)));
        let cut = seal(&key, good[..good.len() - TAG_LEN - 1].to_vec());
        assert!(matches!(
            decode(&cut, &key),
            Err(DecodeError::Length { got: 47, want: 48, .. })
        ));
        assert!(matches!(
            decode(&resealed(&good, 10, 47), &key),
            Err(DecodeError::Length { got: 47, want: 48, .. })
        ));
        let mut b = good[..good.len() - TAG_LEN].to_vec();
        b[HEADER_LEN + 16..HEADER_LEN + 24].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(decode(&seal(&key, b), &key), Err(DecodeError::NotFinite("x")));
        assert_eq!(
            decode(&resealed(&good, HEADER_LEN + 2, 1), &key),
            Err(DecodeError::Undefined("camera pose reserved bytes"))
        );
        let run = encode(&one_of_each()[4], &key);
        assert_eq!(
            decode(&resealed(&run, HEADER_LEN, 6), &key),
            Err(DecodeError::Undefined("the run command"))
        );
        // A broadcast without a mission carries zeros there.
        let quiet = encode(&one_of_each()[1], &key);
        assert_eq!(
            decode(&resealed(&quiet, HEADER_LEN + 56, 0), &key),
            Err(DecodeError::Undefined("the mission flag"))
        );
    }

    #[test]
    fn every_run_command_and_a_broadcast_without_a_mission_read_back() {
        let key = test_key();
        let h = header();
        let mut packets: Vec<Packet> = [
            RunCommand::Start,
            RunCommand::Stop,
            RunCommand::Reset,
            RunCommand::Step,
            RunCommand::Listening,
        ]
        .map(|command| Packet::RunControl(h, RunControl { command, at: 2.0 }))
        .to_vec();
        if let Packet::Broadcast(h, mut b) = one_of_each()[1] {
            b.mission = None;
            packets.push(Packet::Broadcast(h, b));
        }
        for p in &packets {
            assert_eq!(decode(&encode(p, &key), &key).as_ref(), Ok(p));
        }
        // Without a mission every mission field is zero: a formation index alone is refused.
        let quiet = encode(&packets[5], &key);
        assert_eq!(
            decode(&resealed(&quiet, HEADER_LEN + 58, 1), &key),
            Err(DecodeError::Undefined("the mission flag"))
        );
        // A header and a tag with no body at all: the length is wrong, not the size.
        let bare = seal(&key, encode(&packets[0], &key)[..HEADER_LEN].to_vec());
        assert!(matches!(decode(&bare, &key), Err(DecodeError::Length { got: 0, .. })));
    }

    #[test]
    fn a_packet_changed_anywhere_or_tagged_under_another_key_is_unauthenticated() {
        let key = test_key();
        let other = LabKey::new([7; 32]);
        for p in one_of_each() {
            let good = encode(&p, &key);
            assert_eq!(decode(&encode(&p, &other), &key), Err(DecodeError::Unauthenticated));
            // Every byte after the version, header, body or tag, flipped in one bit.
            for at in 3..good.len() {
                let mut b = good.clone();
                b[at] ^= 0x10;
                assert_eq!(decode(&b, &key), Err(DecodeError::Unauthenticated), "byte {at}");
            }
        }
    }
}
