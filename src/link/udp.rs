//! The std UDP transport of `sitl` (both sides) and the tests: datagrams over one socket, no
//! async runtime (the daemon's own transport is tokio's, in `daemon::transport`). Endpoints
//! are [`Endpoint::UdpIn`] and [`Endpoint::UdpOut`]; which peer the daemon talks to is decided
//! above the transport ([`super::peer::PeerLock`]).

use super::endpoint::Endpoint;
use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::Duration;

/// Why an endpoint could not be opened or used.
#[derive(Debug, thiserror::Error)]
pub enum UdpError {
    /// The endpoint string does not parse.
    #[error(transparent)]
    Endpoint(#[from] super::endpoint::EndpointError),
    /// The endpoint is not `udpin:` or `udpout:`.
    #[error("{0}: not a UDP endpoint here (udpin:HOST:PORT or udpout:HOST:PORT)")]
    NotUdp(String),
    /// Another program holds the port.
    #[error("UDP address {addr} is already in use (another morphoplan, MAVSDK or QGroundControl on that port?)")]
    InUse {
        /// The address.
        addr: SocketAddr,
    },
    /// Binding failed for another reason.
    #[error("cannot bind UDP {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// `udpout:`'s host does not resolve.
    #[error("cannot resolve {input:?}: {reason}")]
    Resolve {
        /// The HOST:PORT given.
        input: String,
        /// Why it does not resolve.
        reason: String,
    },
    /// A socket error that is not transient.
    #[error("UDP I/O: {0}")]
    Io(#[from] std::io::Error),
}

/// The address of a `udpout:` HOST:PORT, and the wildcard address of its family to bind.
///
/// # Errors
/// [`UdpError::Resolve`] when the host does not resolve.
pub fn resolve_udpout(host_port: &str) -> Result<(SocketAddr, SocketAddr), UdpError> {
    let resolve = |reason: String| UdpError::Resolve {
        input: host_port.to_string(),
        reason,
    };
    let peer = host_port
        .to_socket_addrs()
        .map_err(|e| resolve(e.to_string()))?
        .next()
        .ok_or_else(|| resolve("no address".into()))?;
    let any: SocketAddr = if peer.is_ipv4() {
        ([0, 0, 0, 0], 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    Ok((peer, any))
}

/// A bind error, with "in use" named.
pub fn bind_error(addr: SocketAddr, source: std::io::Error) -> UdpError {
    match source.kind() {
        ErrorKind::AddrInUse => UdpError::InUse { addr },
        _ => UdpError::Bind { addr, source },
    }
}

/// A full socket buffer, an ICMP "refused" from a peer that is not up yet, or a call cut short
/// by a signal: UDP may drop the datagram, and the link carries on.
pub fn transient(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::WouldBlock | ErrorKind::ConnectionRefused | ErrorKind::Interrupted
    )
}

/// One UDP socket and its default peer.
#[derive(Debug)]
pub struct UdpLink {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    /// `udpout:` keeps its peer; `udpin:` answers the last sender (the std link serves the
    /// simulated autopilot and test peers, which have one counterpart).
    fixed_peer: bool,
    buf: Vec<u8>,
}

impl UdpLink {
    /// Binds the endpoint (non-blocking).
    ///
    /// # Errors
    /// [`UdpError`]: a serial endpoint, the port is in use, the host does not resolve.
    pub fn open(ep: &Endpoint) -> Result<Self, UdpError> {
        let (socket, peer, fixed_peer) = match ep {
            Endpoint::UdpIn(addr) => (
                UdpSocket::bind(addr).map_err(|e| bind_error(*addr, e))?,
                None,
                false,
            ),
            Endpoint::UdpOut(hp) => {
                let (peer, any) = resolve_udpout(hp)?;
                let s = UdpSocket::bind(any).map_err(|e| bind_error(any, e))?;
                (s, Some(peer), true)
            }
            Endpoint::Serial { path, .. } => return Err(UdpError::NotUdp(path.clone())),
        };
        socket.set_nonblocking(true)?;
        Ok(Self {
            socket,
            peer,
            fixed_peer,
            buf: vec![0; 65_536],
        })
    }

    /// The address the socket is bound to.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// The default peer: the `udpout:` address, or the last sender.
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }

    /// Sends one datagram to the default peer; false (nothing sent) while there is none.
    ///
    /// # Errors
    /// Socket errors other than a full buffer (which drops the datagram, as UDP may).
    pub fn send(&self, bytes: &[u8]) -> std::io::Result<bool> {
        match self.peer {
            Some(p) => self.send_to(bytes, p),
            None => Ok(false),
        }
    }

    /// Sends one datagram to `to`.
    ///
    /// # Errors
    /// As [`Self::send`].
    pub fn send_to(&self, bytes: &[u8], to: SocketAddr) -> std::io::Result<bool> {
        match self.socket.send_to(bytes, to) {
            Ok(_) => Ok(true),
            Err(e) if transient(&e) => Ok(false),
            Err(e) => Err(e),
        }
    }

    /// One waiting datagram and its sender, without blocking.
    ///
    /// # Errors
    /// Socket errors (an ICMP "refused" from a peer not yet up is not one).
    pub fn try_recv(&mut self) -> std::io::Result<Option<(&[u8], SocketAddr)>> {
        match self.socket.recv_from(&mut self.buf) {
            Ok((n, from)) => Ok(Some(self.got(n, from))),
            Err(e) if transient(&e) => Ok(None),
            Err(e) => Err(e),
        }
    }

    fn got(&mut self, n: usize, from: SocketAddr) -> (&[u8], SocketAddr) {
        if !self.fixed_peer {
            self.peer = Some(from);
        }
        (&self.buf[..n], from)
    }

    /// Waits up to `timeout` for a datagram.
    ///
    /// # Errors
    /// As [`Self::try_recv`].
    pub fn recv_timeout(
        &mut self,
        timeout: Duration,
    ) -> std::io::Result<Option<(&[u8], SocketAddr)>> {
        if timeout.is_zero() {
            return self.try_recv();
        }
        self.socket.set_nonblocking(false)?;
        self.socket.set_read_timeout(Some(timeout))?;
        let r = self.socket.recv_from(&mut self.buf);
        self.socket.set_nonblocking(true)?;
        match r {
            Ok((n, from)) => Ok(Some(self.got(n, from))),
            Err(e) if transient(&e) || e.kind() == ErrorKind::TimedOut => Ok(None),
            Err(e) => Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn local() -> Endpoint {
        Endpoint::UdpIn(([127, 0, 0, 1], 0).into())
    }

    #[test]
    fn a_signal_or_a_full_buffer_is_not_a_link_error() {
        for kind in [
            ErrorKind::Interrupted,
            ErrorKind::WouldBlock,
            ErrorKind::ConnectionRefused,
        ] {
            assert!(transient(&std::io::Error::from(kind)), "{kind:?}");
        }
        assert!(!transient(&std::io::Error::from(
            ErrorKind::PermissionDenied
        )));
    }

    #[test]
    fn a_port_in_use_is_named() {
        let a = UdpLink::open(&local()).unwrap();
        let addr = a.local_addr().unwrap();
        let e = UdpLink::open(&Endpoint::UdpIn(addr)).unwrap_err();
        assert!(matches!(e, UdpError::InUse { .. }), "{e}");
        assert!(e.to_string().contains(&addr.to_string()));
    }

    #[test]
    fn udpout_sends_to_its_address_and_udpin_hears_the_sender() {
        let mut l = UdpLink::open(&local()).unwrap();
        let to = l.local_addr().unwrap().to_string();
        let mut c = UdpLink::open(&Endpoint::UdpOut(to)).unwrap();
        assert!(!l.send(b"x").unwrap(), "no peer yet");
        assert!(c.send(b"hello").unwrap());
        let got = l.recv_timeout(Duration::from_secs(5)).unwrap();
        let (bytes, from) = got.map(|(b, f)| (b.to_vec(), f)).unwrap();
        assert_eq!(bytes, b"hello");
        assert_eq!(from.port(), c.local_addr().unwrap().port());
        assert!(l.send_to(b"back", from).unwrap());
        let back = c.recv_timeout(Duration::from_secs(5)).unwrap();
        assert_eq!(back.map(|(b, _)| b.to_vec()).as_deref(), Some(&b"back"[..]));
    }
}
