//! The lab's wire protocol (`docs/protocol.md`): every packet the lab sends, fixed-size and
//! little-endian so that a robot written in C or Python can speak it.
//!
//! A packet is a 16-byte [`Header`] and the fixed-size body of its [`Kind`]. [`encode`]
//! writes one; [`decode`] reads one or says exactly what is wrong with it; an [`Inbox`]
//! drops (and counts) what a process must not act on: another run's packets, unknown
//! robots, stale or future times, duplicates.

pub mod codec;
pub mod inbox;
pub mod message;

pub use codec::{DecodeError, HEADER_LEN, MAGIC, VERSION, decode, encode};
pub use inbox::{DropCounts, Inbox, InboxLimits};
pub use message::{
    Broadcast, CameraPose, Header, Kind, LAB, MissionFields, Packet, RunCommand, RunControl, WheelCommand, WheelState,
};
