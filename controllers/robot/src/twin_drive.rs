//! The twin as a robot's body: wheel commands go to the twin over the lab protocol, and
//! the wheel states it sends back are what the wheels did.

use super::drive::{Drive, DriveError};
use omni_protocol::{Inbox, InboxLimits, LAB, LabKey, Origin, Outgoing, Packet, SourceRule, WheelCommand, WheelState};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, UdpSocket};

/// A body played by the twin at `address`.
#[derive(Debug)]
pub struct TwinDrive {
    socket: UdpSocket,
    address: SocketAddr,
    out: Outgoing,
    inbox: Inbox,
    last: Option<WheelState>,
    /// The robot's run time (s), for the inbox's age checks.
    now: f64,
}

impl TwinDrive {
    /// A drive of robot `robot` of run `limits.run`, sending to the twin's body socket at
    /// `address` from a socket of its own on the same interface, its packets tagged under
    /// the lab's `key` and only the twin's wheel states from `address` taken.
    pub fn connect(address: SocketAddr, robot: u16, limits: InboxLimits, key: LabKey) -> Result<Self, DriveError> {
        // Loopback to a twin on this machine; any interface to one elsewhere.
        let ip: IpAddr = match (address.is_ipv4(), address.ip().is_loopback()) {
            (true, true) => Ipv4Addr::LOCALHOST.into(),
            (true, false) => Ipv4Addr::UNSPECIFIED.into(),
            (false, true) => Ipv6Addr::LOCALHOST.into(),
            (false, false) => Ipv6Addr::UNSPECIFIED.into(),
        };
        let local = SocketAddr::new(ip, 0);
        let link = |e: std::io::Error| DriveError::Link(format!("{address}: {e}"));
        let socket = UdpSocket::bind(local).map_err(link)?;
        socket.set_nonblocking(true).map_err(link)?;
        Ok(Self {
            socket,
            address,
            out: Outgoing::new(limits.run, robot, key.clone()),
            inbox: Inbox::new(limits, key).with_sources(vec![SourceRule {
                sender: LAB,
                kinds: Vec::new(),
                from: vec![Origin::Socket(address)],
            }]),
            last: None,
            now: 0.0,
        })
    }

    /// Packets from the body so far, by what became of them.
    pub fn counts(&self) -> omni_protocol::DropCounts {
        self.inbox.counts
    }

    fn send(&mut self, command: WheelCommand) -> Result<(), DriveError> {
        let bytes = self.out.frame(Packet::WheelCommand(Default::default(), command));
        self.socket
            .send_to(&bytes, self.address)
            .map(|_| ())
            .map_err(|e| DriveError::Link(format!("{}: {e}", self.address)))
    }
}

impl Drive for TwinDrive {
    fn command(&mut self, command: &WheelCommand) -> Result<(), DriveError> {
        self.send(*command)
    }

    /// The newest wheel state the twin has sent (by its stamp).
    fn state(&mut self) -> Option<WheelState> {
        let mut buf = [0u8; 512];
        while let Ok((n, from)) = self.socket.recv_from(&mut buf) {
            if let Some(Packet::WheelState(h, s)) = self.inbox.accept(&buf[..n], from, self.now)
                && h.sender == LAB
                && self.last.is_none_or(|l| s.stamp >= l.stamp)
            {
                self.last = Some(s);
            }
        }
        self.last
    }

    fn new_episode(&mut self) {
        self.out.next_epoch();
    }

    fn set_run_time(&mut self, now: f64) {
        self.now = now;
    }

    fn stop(&mut self) -> Result<(), DriveError> {
        self.send(WheelCommand {
            stamp: self.now,
            wheel_speeds: [0.0; 3],
            servo_commands: [0.0; 3],
        })
    }
}
