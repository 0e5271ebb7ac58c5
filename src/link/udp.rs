//! The MAVLink transport: datagrams over one std UDP socket (no async runtime). Endpoint
//! strings:
//!
//! * `udp-listen:ADDR:PORT` — bind there and answer whoever last sent us a datagram (PX4 SITL
//!   sends its onboard link to UDP 14540, from port 14580);
//! * `udp:HOST:PORT` — bind an ephemeral port and send to HOST:PORT.

use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::str::FromStr;
use std::time::Duration;

/// Why an endpoint could not be opened or used.
#[derive(Debug, thiserror::Error)]
pub enum UdpError {
    #[error("bad MAVLink endpoint {input:?}: {reason} (expected udp-listen:ADDR:PORT, e.g. udp-listen:0.0.0.0:14540, or udp:HOST:PORT)")]
    Parse { input: String, reason: String },
    #[error("UDP address {addr} is already in use (another morphoplan, MAVSDK or QGroundControl on that port?)")]
    InUse { addr: SocketAddr },
    #[error("cannot bind UDP {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot resolve {input:?}: {reason}")]
    Resolve { input: String, reason: String },
    #[error("UDP I/O: {0}")]
    Io(#[from] std::io::Error),
}

/// A parsed endpoint string.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// Bind this address; the peer is whoever sends.
    Listen(SocketAddr),
    /// Send to this `host:port` from an ephemeral port.
    Connect(String),
}

impl FromStr for Endpoint {
    type Err = UdpError;

    fn from_str(s: &str) -> Result<Self, UdpError> {
        let bad = |reason: &str| UdpError::Parse {
            input: s.to_string(),
            reason: reason.to_string(),
        };
        let (scheme, rest) = s.split_once(':').ok_or_else(|| bad("no scheme"))?;
        match scheme {
            "udp-listen" => rest
                .parse::<SocketAddr>()
                .map(Endpoint::Listen)
                .map_err(|_| bad(&format!("{rest:?} is not an IP address and port"))),
            "udp" => match rest.rsplit_once(':') {
                Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => {
                    Ok(Endpoint::Connect(rest.to_string()))
                }
                _ => Err(bad(&format!("{rest:?} is not HOST:PORT"))),
            },
            other => Err(bad(&format!("unknown scheme {other:?}"))),
        }
    }
}

/// One UDP socket and the peer it talks to.
#[derive(Debug)]
pub struct UdpLink {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    /// `udp:` endpoints keep their peer; `udp-listen:` follows the last sender.
    fixed_peer: bool,
    buf: Vec<u8>,
}

fn bind(addr: SocketAddr) -> Result<UdpSocket, UdpError> {
    UdpSocket::bind(addr).map_err(|source| match source.kind() {
        ErrorKind::AddrInUse => UdpError::InUse { addr },
        _ => UdpError::Bind { addr, source },
    })
}

/// A full socket buffer, an ICMP "refused" from a peer that is not up yet, or a call cut short
/// by a signal (SIGINT/SIGTERM, which the daemon answers with a clean shutdown; a socket with a
/// receive timeout is not restarted after a signal): UDP may drop the datagram, and the link
/// carries on.
fn transient(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::WouldBlock | ErrorKind::ConnectionRefused | ErrorKind::Interrupted
    )
}

impl UdpLink {
    /// Binds the endpoint (non-blocking).
    ///
    /// # Errors
    /// [`UdpError`]: the port is in use, the address is not local, the host does not resolve.
    pub fn open(ep: &Endpoint) -> Result<Self, UdpError> {
        let (socket, peer, fixed_peer) = match ep {
            Endpoint::Listen(addr) => (bind(*addr)?, None, false),
            Endpoint::Connect(hp) => {
                let resolve = |reason: String| UdpError::Resolve {
                    input: hp.clone(),
                    reason,
                };
                let peer = hp
                    .to_socket_addrs()
                    .map_err(|e| resolve(e.to_string()))?
                    .next()
                    .ok_or_else(|| resolve("no address".into()))?;
                let any: SocketAddr = if peer.is_ipv4() {
                    ([0, 0, 0, 0], 0).into()
                } else {
                    (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
                };
                (bind(any)?, Some(peer), true)
            }
        };
        socket.set_nonblocking(true)?;
        Ok(Self {
            socket,
            peer,
            fixed_peer,
            buf: vec![0; 65_536],
        })
    }

    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// The address datagrams go to (None until a listener has heard someone).
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }

    /// Sends one datagram to the peer; false (nothing sent) while there is none.
    ///
    /// # Errors
    /// Socket errors other than a full buffer (which drops the datagram, as UDP may).
    pub fn send(&self, bytes: &[u8]) -> std::io::Result<bool> {
        let Some(peer) = self.peer else {
            return Ok(false);
        };
        match self.socket.send_to(bytes, peer) {
            Ok(_) => Ok(true),
            Err(e) if transient(&e) => Ok(false),
            Err(e) => Err(e),
        }
    }

    /// One waiting datagram, without blocking.
    ///
    /// # Errors
    /// Socket errors (an ICMP "refused" from a peer not yet up is not one).
    pub fn try_recv(&mut self) -> std::io::Result<Option<&[u8]>> {
        match self.socket.recv_from(&mut self.buf) {
            Ok((n, from)) => {
                if !self.fixed_peer {
                    self.peer = Some(from);
                }
                Ok(Some(&self.buf[..n]))
            }
            Err(e) if transient(&e) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// Waits up to `timeout` for a datagram.
    ///
    /// # Errors
    /// As [`Self::try_recv`].
    pub fn recv_timeout(&mut self, timeout: Duration) -> std::io::Result<Option<&[u8]>> {
        if timeout.is_zero() {
            return self.try_recv();
        }
        self.socket.set_nonblocking(false)?;
        self.socket.set_read_timeout(Some(timeout))?;
        let r = self.socket.recv_from(&mut self.buf);
        self.socket.set_nonblocking(true)?;
        match r {
            Ok((n, from)) => {
                if !self.fixed_peer {
                    self.peer = Some(from);
                }
                Ok(Some(&self.buf[..n]))
            }
            Err(e) if transient(&e) || e.kind() == ErrorKind::TimedOut => Ok(None),
            Err(e) => Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signal_or_a_full_buffer_is_not_a_link_error() {
        // GIVEN the errors a daemon meets when SIGTERM lands in a recv, or the buffer is full
        for kind in [
            ErrorKind::Interrupted,
            ErrorKind::WouldBlock,
            ErrorKind::ConnectionRefused,
        ] {
            assert!(transient(&std::io::Error::from(kind)), "{kind:?}");
        }
        // THEN a real failure still is one
        assert!(!transient(&std::io::Error::from(
            ErrorKind::PermissionDenied
        )));
    }

    #[test]
    fn endpoint_strings_parse_or_say_what_is_wrong() {
        assert_eq!(
            "udp-listen:0.0.0.0:14540".parse::<Endpoint>().unwrap(),
            Endpoint::Listen(([0, 0, 0, 0], 14540).into())
        );
        assert_eq!(
            "udp:localhost:14580".parse::<Endpoint>().unwrap(),
            Endpoint::Connect("localhost:14580".into())
        );
        for bad in [
            "udp-listen:0.0.0.0",
            "udp:host",
            "tcp:1.2.3.4:5",
            "14540",
            "udp::5",
        ] {
            let e = bad.parse::<Endpoint>().unwrap_err().to_string();
            assert!(e.contains(bad), "{e}");
        }
    }

    #[test]
    fn a_port_in_use_is_named() {
        let a = UdpLink::open(&Endpoint::Listen(([127, 0, 0, 1], 0).into())).unwrap();
        let addr = a.local_addr().unwrap();
        let e = UdpLink::open(&Endpoint::Listen(addr)).unwrap_err();
        assert!(matches!(e, UdpError::InUse { .. }), "{e}");
        assert!(e.to_string().contains(&addr.to_string()));
    }

    #[test]
    fn a_listener_answers_the_last_sender() {
        let mut l = UdpLink::open(&Endpoint::Listen(([127, 0, 0, 1], 0).into())).unwrap();
        let to = l.local_addr().unwrap().to_string();
        let mut c = UdpLink::open(&Endpoint::Connect(to)).unwrap();
        assert!(!l.send(b"x").unwrap(), "no peer yet");
        assert!(c.send(b"hello").unwrap());
        let got = l
            .recv_timeout(Duration::from_secs(5))
            .unwrap()
            .map(<[u8]>::to_vec);
        assert_eq!(got.as_deref(), Some(&b"hello"[..]));
        assert!(l.send(b"back").unwrap());
        let back = c
            .recv_timeout(Duration::from_secs(5))
            .unwrap()
            .map(<[u8]>::to_vec);
        assert_eq!(back.as_deref(), Some(&b"back"[..]));
    }
}
