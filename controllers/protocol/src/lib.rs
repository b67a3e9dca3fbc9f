//! The lab's wire protocol (`docs/protocol.md`): every packet the lab sends, fixed-size,
//! little-endian and authenticated, so that a robot written in C or Python can speak it
//! and a stranger on the network cannot.
//!
//! A packet is a 20-byte [`Header`], the fixed-size body of its [`Kind`] and a 16-byte
//! tag (HMAC-SHA-256 under the lab's [`LabKey`]). [`Outgoing`] frames what a process
//! sends; [`decode`] reads a packet or says exactly what is wrong with it; an [`Inbox`]
//! drops (and counts) what a process must not act on: strangers' packets, another run's,
//! unknown robots or addresses, values no robot takes, stale or future times, replays.

pub mod agent_wire;
pub mod codec;
pub mod inbox;
pub mod lab_key;
pub mod message;
pub mod outgoing;
pub mod seq_window;
pub mod value_ranges;

pub use codec::{DecodeError, HEADER_LEN, MAGIC, VERSION, decode, encode, seal};
pub use inbox::{DropCounts, Inbox, InboxLimits, Origin, SourceRule};
pub use lab_key::{KeyError, LabKey, TAG_LEN};
pub use message::{
    Broadcast, CameraPose, Header, Kind, LAB, MissionFields, Packet, RunCommand, RunControl, WheelCommand, WheelState,
};
pub use outgoing::{Outgoing, epoch_now};
pub use value_ranges::{Reach, ValueRanges};
