//! The daemon's MAVLink transport on tokio: a UDP socket (`udpin:`, `udpout:`) or a serial
//! line (`serial:`). UDP is tokio's own socket; the UART is read and written by two plain
//! threads (serialport is blocking) that hand bytes to the runtime over channels, so the
//! link's task never blocks on the device.

use crate::link::endpoint::Endpoint;
use crate::link::peer::PeerLock;
use crate::link::udp::{bind_error, resolve_udpout, transient, UdpError};
use std::io::{ErrorKind, Read, Write};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::net::UdpSocket;
use tokio::sync::mpsc;

/// Why the transport could not be opened or used.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The UDP endpoint could not be bound or resolved.
    #[error(transparent)]
    Udp(#[from] UdpError),
    /// The serial device could not be opened.
    #[error("cannot open {path} at {baud} bit/s: {source}")]
    SerialOpen {
        /// The device.
        path: String,
        /// The line rate asked for, bit/s.
        baud: u32,
        /// What serialport said.
        #[source]
        source: serialport::Error,
    },
    /// Reading or writing the open serial line failed, or its reader thread ended.
    #[error("MAVLink serial line {path}: {source}")]
    SerialIo {
        /// The device.
        path: String,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// A UDP socket error that is not transient.
    #[error("MAVLink UDP: {0}")]
    Io(#[from] std::io::Error),
}

/// What arrived.
pub enum Incoming {
    /// A datagram and its sender.
    Datagram(Vec<u8>, SocketAddr),
    /// Bytes of the serial stream, in any split.
    Bytes(Vec<u8>),
}

/// An open transport.
pub enum Transport {
    /// `udpin:` or `udpout:`: one tokio socket.
    Udp {
        /// The socket.
        socket: UdpSocket,
        /// Receive buffer, one datagram's worth (64 KiB).
        buf: Vec<u8>,
    },
    /// `serial:`: the device served by a reader and a writer thread.
    Serial {
        /// The device, for messages.
        path: String,
        /// Bytes (or the error that ended reading) from the reader thread.
        rx: mpsc::Receiver<std::io::Result<Vec<u8>>>,
        /// Frames to the writer thread.
        tx: std::sync::mpsc::Sender<Vec<u8>>,
        /// Set to stop both threads.
        stop: Arc<AtomicBool>,
    },
}

impl Transport {
    /// Opens `ep`; also returns the peer discipline that goes with it.
    ///
    /// # Errors
    /// A port in use, an unresolvable host, a serial device that cannot be opened.
    pub async fn open(ep: &Endpoint) -> Result<(Self, PeerLock), TransportError> {
        match ep {
            Endpoint::UdpIn(addr) => {
                let socket = UdpSocket::bind(addr)
                    .await
                    .map_err(|e| bind_error(*addr, e))?;
                Ok((Self::udp(socket), PeerLock::learning()))
            }
            Endpoint::UdpOut(hp) => {
                let (peer, any) = resolve_udpout(hp)?;
                let socket = UdpSocket::bind(any).await.map_err(|e| bind_error(any, e))?;
                Ok((Self::udp(socket), PeerLock::fixed(peer)))
            }
            Endpoint::Serial { path, baud } => {
                Ok((open_serial(path, *baud)?, PeerLock::learning()))
            }
        }
    }

    fn udp(socket: UdpSocket) -> Self {
        Self::Udp {
            socket,
            buf: vec![0; 65_536],
        }
    }

    /// Where the transport is, for the log.
    pub fn describe(&self) -> String {
        match self {
            Transport::Udp { socket, .. } => socket
                .local_addr()
                .map_or_else(|_| "UDP".into(), |a| format!("UDP {a}")),
            Transport::Serial { path, .. } => format!("serial {path}"),
        }
    }

    /// The next arrival (cancel-safe: usable in `select!`).
    ///
    /// # Errors
    /// A socket or serial error other than a transient one; the serial line closing.
    pub async fn recv(&mut self) -> Result<Incoming, TransportError> {
        match self {
            Transport::Udp { socket, buf } => loop {
                let r = socket.recv_from(buf).await;
                if let Some(arrival) = received(r, buf) {
                    return arrival;
                }
            },
            Transport::Serial { path, rx, .. } => match rx.recv().await {
                Some(Ok(b)) => Ok(Incoming::Bytes(b)),
                Some(Err(source)) => Err(TransportError::SerialIo {
                    path: path.clone(),
                    source,
                }),
                None => Err(TransportError::SerialIo {
                    path: path.clone(),
                    source: ErrorKind::BrokenPipe.into(),
                }),
            },
        }
    }

    /// Sends one frame (to `to` on UDP; a serial line has one peer). A full buffer drops it.
    ///
    /// # Errors
    /// Socket errors other than a transient one; the serial writer gone.
    pub async fn send(&self, frame: &[u8], to: Option<SocketAddr>) -> Result<(), TransportError> {
        match self {
            Transport::Udp { socket, .. } => {
                let Some(to) = to else { return Ok(()) };
                sent(socket.send_to(frame, to).await)
            }
            Transport::Serial { path, tx, .. } => {
                tx.send(frame.to_vec())
                    .map_err(|_| TransportError::SerialIo {
                        path: path.clone(),
                        source: ErrorKind::BrokenPipe.into(),
                    })
            }
        }
    }
}

impl Drop for Transport {
    fn drop(&mut self) {
        if let Transport::Serial { stop, .. } = self {
            stop.store(true, Ordering::Relaxed);
        }
    }
}

/// What one UDP receive comes to: the datagram, an error that ends the transport, or `None`
/// to receive again after a transient error (see [`transient`]).
fn received(
    r: std::io::Result<(usize, SocketAddr)>,
    buf: &[u8],
) -> Option<Result<Incoming, TransportError>> {
    match r {
        Ok((n, from)) => Some(Ok(Incoming::Datagram(buf[..n].to_vec(), from))),
        Err(e) if transient(&e) => None,
        Err(e) => Some(Err(e.into())),
    }
}

/// What one UDP send comes to: a transient error drops the datagram, as UDP may.
fn sent(r: std::io::Result<usize>) -> Result<(), TransportError> {
    match r {
        Ok(_) => Ok(()),
        Err(e) if transient(&e) => Ok(()),
        Err(e) => Err(e.into()),
    }
}

/// What one read of the serial line comes to.
#[derive(Debug)]
enum SerialRead {
    /// Nothing within the read timeout, or a read cut short by a signal: read again.
    Again,
    /// Bytes of the stream.
    Bytes(Vec<u8>),
    /// The line is gone (end of file, or an error): reading stops.
    End(std::io::Error),
}

fn serial_read(r: std::io::Result<usize>, buf: &[u8]) -> SerialRead {
    match r {
        Ok(0) => SerialRead::End(ErrorKind::UnexpectedEof.into()),
        Ok(n) => SerialRead::Bytes(buf[..n].to_vec()),
        Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::Interrupted) => {
            SerialRead::Again
        }
        Err(e) => SerialRead::End(e),
    }
}

/// Opens the UART and starts its reader and writer threads.
fn open_serial(path: &str, baud: u32) -> Result<Transport, TransportError> {
    let open_err = |source| TransportError::SerialOpen {
        path: path.to_string(),
        baud,
        source,
    };
    let mut reader = serialport::new(path, baud)
        .timeout(Duration::from_millis(50))
        .open()
        .map_err(open_err)?;
    let mut writer = reader.try_clone().map_err(open_err)?;
    let stop = Arc::new(AtomicBool::new(false));
    let (in_tx, in_rx) = mpsc::channel(256);
    let flag = stop.clone();
    std::thread::Builder::new()
        .name("mavlink-serial-rx".into())
        .spawn(move || {
            let mut buf = vec![0u8; 4096];
            while !flag.load(Ordering::Relaxed) {
                match serial_read(reader.read(&mut buf), &buf) {
                    SerialRead::Again => {}
                    SerialRead::Bytes(b) => {
                        if in_tx.blocking_send(Ok(b)).is_err() {
                            break;
                        }
                    }
                    // The error is the line's end: sent once, then the thread is done.
                    SerialRead::End(e) => {
                        let _ = in_tx.blocking_send(Err(e));
                        break;
                    }
                }
            }
        })?;
    let (out_tx, out_rx) = std::sync::mpsc::channel::<Vec<u8>>();
    std::thread::Builder::new()
        .name("mavlink-serial-tx".into())
        .spawn(move || {
            for frame in out_rx {
                if writer.write_all(&frame).is_err() {
                    break;
                }
            }
        })?;
    Ok(Transport::Serial {
        path: path.to_string(),
        rx: in_rx,
        tx: out_tx,
        stop,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Error;

    const FROM: &str = "127.0.0.1:14550";

    #[test]
    fn a_datagram_is_delivered_with_its_sender_and_only_its_bytes() {
        let from: SocketAddr = FROM.parse().unwrap();
        match received(Ok((3, from)), &[1, 2, 3, 4, 5]) {
            Some(Ok(Incoming::Datagram(b, f))) => assert_eq!((b, f), (vec![1, 2, 3], from)),
            _ => panic!("not the datagram"),
        }
    }

    #[test]
    fn transient_udp_errors_are_received_again_and_dropped_on_send() {
        for kind in [
            ErrorKind::WouldBlock,
            ErrorKind::ConnectionRefused,
            ErrorKind::Interrupted,
        ] {
            assert!(received(Err(kind.into()), &[]).is_none(), "{kind:?}");
            assert!(sent(Err(kind.into())).is_ok(), "{kind:?}");
        }
        assert!(sent(Ok(12)).is_ok());
    }

    #[test]
    fn other_udp_errors_end_the_transport_with_the_os_error() {
        for kind in [ErrorKind::PermissionDenied, ErrorKind::AddrNotAvailable] {
            match received(Err(kind.into()), &[]) {
                Some(Err(TransportError::Io(e))) => assert_eq!(e.kind(), kind),
                _ => panic!("{kind:?} received again"),
            }
            match sent(Err(kind.into())) {
                Err(TransportError::Io(e)) => assert_eq!(e.kind(), kind),
                r => panic!("{kind:?} sent: {r:?}"),
            }
        }
    }

    #[test]
    fn a_quiet_or_interrupted_serial_read_is_read_again() {
        for kind in [ErrorKind::TimedOut, ErrorKind::Interrupted] {
            let r = serial_read(Err(kind.into()), &[]);
            assert!(matches!(r, SerialRead::Again), "{kind:?}: {r:?}");
        }
    }

    #[test]
    fn serial_bytes_are_delivered_and_the_end_of_the_line_is_an_error() {
        match serial_read(Ok(2), &[7, 8, 9]) {
            SerialRead::Bytes(b) => assert_eq!(b, [7, 8]),
            r => panic!("{r:?}"),
        }
        match serial_read(Ok(0), &[7, 8, 9]) {
            SerialRead::End(e) => assert_eq!(e.kind(), ErrorKind::UnexpectedEof),
            r => panic!("{r:?}"),
        }
        match serial_read(Err(Error::from_raw_os_error(5)), &[]) {
            SerialRead::End(e) => assert_eq!(e.raw_os_error(), Some(5)),
            r => panic!("{r:?}"),
        }
    }
}
