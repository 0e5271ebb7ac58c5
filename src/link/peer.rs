//! Peer discipline (pure): after the autopilot's first HEARTBEAT the link talks only to the
//! address it came from — or, for `udpout:`, to the configured address — and datagrams from
//! anywhere else are counted and ignored. A flood or a ground station on another port then
//! neither steers the link nor receives its stream.

use std::net::SocketAddr;

/// Which address the link answers, and what it ignored.
#[derive(Debug, Clone, Default)]
pub struct PeerLock {
    /// `udpout:`: the only address; `udpin:`: None until locked.
    fixed: Option<SocketAddr>,
    locked: Option<SocketAddr>,
    /// Datagrams from another address than the locked (or fixed) one.
    pub foreign_datagrams: u64,
}

impl PeerLock {
    /// `udpin:` (lock on the autopilot's first HEARTBEAT) or a serial line (no addresses).
    pub fn learning() -> Self {
        Self::default()
    }

    /// `udpout:`: only `addr`, from the start.
    pub fn fixed(addr: SocketAddr) -> Self {
        Self {
            fixed: Some(addr),
            locked: Some(addr),
            foreign_datagrams: 0,
        }
    }

    /// Whether a datagram from `from` may be read (counted when not). Before the lock every
    /// sender is read, so the autopilot can be found.
    pub fn admits(&mut self, from: SocketAddr) -> bool {
        let ok = self.locked.is_none_or(|a| a == from);
        if !ok {
            self.foreign_datagrams += 1;
        }
        ok
    }

    /// Locks to `from` (the sender of the autopilot's HEARTBEAT); a second call does nothing.
    pub fn lock(&mut self, from: SocketAddr) {
        if self.locked.is_none() {
            self.locked = Some(from);
        }
    }

    /// Where to send: the locked or fixed address; None before the autopilot was heard.
    pub fn destination(&self) -> Option<SocketAddr> {
        self.locked.or(self.fixed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_learning_lock_answers_only_the_first_autopilot_address() {
        // GIVEN udpin WHEN a flood and the autopilot send THEN all are read until the lock,
        // afterwards only the autopilot's address, and the rest is counted.
        let (ap, flood): (SocketAddr, SocketAddr) = (
            "127.0.0.1:14580".parse().unwrap(),
            "127.0.0.1:9999".parse().unwrap(),
        );
        let mut p = PeerLock::learning();
        assert!(p.admits(flood) && p.admits(ap));
        assert_eq!(p.destination(), None);
        p.lock(ap);
        p.lock(flood);
        assert_eq!(p.destination(), Some(ap));
        assert!(!p.admits(flood) && p.admits(ap) && !p.admits(flood));
        assert_eq!(p.foreign_datagrams, 2);
    }

    #[test]
    fn a_fixed_peer_ignores_everyone_else_from_the_start() {
        let ap: SocketAddr = "127.0.0.1:14580".parse().unwrap();
        let mut p = PeerLock::fixed(ap);
        assert!(!p.admits("127.0.0.1:1".parse().unwrap()));
        assert_eq!((p.destination(), p.foreign_datagrams), (Some(ap), 1));
    }
}
