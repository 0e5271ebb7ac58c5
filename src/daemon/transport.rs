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
                match socket.recv_from(buf).await {
                    Ok((n, from)) => return Ok(Incoming::Datagram(buf[..n].to_vec(), from)),
                    Err(e) if transient(&e) => continue,
                    Err(e) => return Err(e.into()),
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
                match socket.send_to(frame, to).await {
                    Ok(_) => Ok(()),
                    Err(e) if transient(&e) => Ok(()),
                    Err(e) => Err(e.into()),
                }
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
                let r = match reader.read(&mut buf) {
                    Ok(0) => Err(ErrorKind::UnexpectedEof.into()),
                    Ok(n) => Ok(buf[..n].to_vec()),
                    Err(e) if e.kind() == ErrorKind::TimedOut => continue,
                    Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                    Err(e) => Err(e),
                };
                let failed = r.is_err();
                if in_tx.blocking_send(r).is_err() || failed {
                    break;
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
