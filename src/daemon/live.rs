//! The live view: the flight record's channels and the link status served to Foxglove over
//! its WebSocket protocol while the vehicle flies. `run` serves on the daemon's runtime
//! ([`LiveView::serve`]); the synchronous `sim` and `sitl` on a small runtime of their own on
//! a side thread ([`LiveView::spawn`]).
//!
//! Nothing here can slow the planner or the link: a finished cycle is offered with a
//! non-blocking `try_send` to a bounded queue (and only while a client is connected), a
//! publisher thread encodes it with the recorder's [`CycleEncoder`] (the very messages of the
//! flight record), and a bounded broadcast bus hands the messages to the client tasks, where
//! a slow client loses the oldest. Both losses are counted ([`LiveStats`]).

use super::live_client::accept_loop;
use crate::config::Config;
use crate::live::protocol::log_time_ns;
use crate::live::{LinkStatus, LiveChannel};
use crate::pipeline::Cycle;
use crate::record::CycleEncoder;
use std::io;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use tokio::net::TcpListener;
use tokio::sync::{broadcast, oneshot};

/// Items waiting for the publisher thread: a few cycles and their status messages.
const QUEUE: usize = 8;
/// Encoded messages on the bus a slow client may fall behind by (about 13 cycles).
const BUS: usize = 256;

/// One encoded message, shared by every client task.
#[derive(Debug, Clone)]
pub(crate) struct Outgoing {
    pub channel: LiveChannel,
    pub log_time_ns: u64,
    pub data: Arc<[u8]>,
}

/// The bus from the publisher to the client tasks.
pub(crate) type Bus = broadcast::Sender<Outgoing>;

/// Counters shared by the handle, the publisher and the client tasks.
#[derive(Debug, Default)]
pub(crate) struct Shared {
    /// Clients connected now (past the handshake), and since the start.
    pub clients: AtomicUsize,
    pub served: AtomicU64,
    /// Cycles not published because the publisher was behind.
    pub dropped: AtomicU64,
    /// Messages clients missed because they read too slowly.
    pub lagged: AtomicU64,
    /// The `serverInfo` session id: a client that reconnects sees whether this is the same run.
    pub session_id: String,
}

/// The live view's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LiveStats {
    /// Clients connected now.
    pub clients: usize,
    /// Clients that completed the handshake since the start.
    pub served: u64,
    /// Cycles not published because the publisher was behind.
    pub dropped_cycles: u64,
    /// Messages clients missed because they read too slowly.
    pub lagged_messages: u64,
}

enum Item {
    Cycle(Box<Cycle>),
    Status(Box<LinkStatus>),
}

/// How the server is stopped.
enum Server {
    /// The accept loop on the daemon's runtime.
    Task(tokio::task::JoinHandle<()>),
    /// A side thread running its own runtime.
    Thread(oneshot::Sender<()>, JoinHandle<()>),
}

/// The running live view.
pub struct LiveView {
    tx: Option<SyncSender<Item>>,
    shared: Arc<Shared>,
    addr: SocketAddr,
    publisher: Option<JoinHandle<()>>,
    server: Option<Server>,
}

fn new_shared() -> Arc<Shared> {
    let ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis());
    Arc::new(Shared {
        session_id: ms.to_string(),
        ..Shared::default()
    })
}

impl LiveView {
    /// Serves on `addr` from the current tokio runtime (`run`'s).
    ///
    /// # Errors
    /// When the address cannot be bound, or the OS refuses the publisher thread.
    pub async fn serve(addr: SocketAddr, cfg: &Config) -> io::Result<Self> {
        let listener = TcpListener::bind(addr).await?;
        let addr = listener.local_addr()?;
        let (bus, shared) = (broadcast::channel(BUS).0, new_shared());
        let task = tokio::spawn(accept_loop(listener, bus.clone(), Arc::clone(&shared)));
        Self::start(cfg, bus, shared, addr, Server::Task(task))
    }

    /// Serves on `addr` from a current-thread runtime on a side thread (`sim`, `sitl`).
    ///
    /// # Errors
    /// When the address cannot be bound, or the OS refuses a thread or the runtime.
    pub fn spawn(addr: SocketAddr, cfg: &Config) -> io::Result<Self> {
        let (bus, shared) = (broadcast::channel(BUS).0, new_shared());
        let (ready_tx, ready_rx) = mpsc::channel::<io::Result<SocketAddr>>();
        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let (b, s) = (bus.clone(), Arc::clone(&shared));
        let thread = std::thread::Builder::new()
            .name("live-server".into())
            .spawn(move || side_runtime(addr, b, s, &ready_tx, stop_rx))?;
        let ready = ready_rx
            .recv()
            .unwrap_or_else(|_| Err(io::Error::other("the live-view thread ended")));
        let addr = match ready {
            Ok(a) => a,
            Err(e) => {
                let _ = thread.join();
                return Err(e);
            }
        };
        Self::start(cfg, bus, shared, addr, Server::Thread(stop_tx, thread))
    }

    fn start(
        cfg: &Config,
        bus: Bus,
        shared: Arc<Shared>,
        addr: SocketAddr,
        server: Server,
    ) -> io::Result<Self> {
        let (tx, rx) = mpsc::sync_channel::<Item>(QUEUE);
        let enc = CycleEncoder::new(cfg);
        let publisher = std::thread::Builder::new()
            .name("live-publisher".into())
            .spawn(move || {
                for item in rx {
                    publish(&enc, &bus, &item);
                }
            });
        let mut view = Self {
            tx: Some(tx),
            shared,
            addr,
            publisher: None,
            server: Some(server),
        };
        // On an error `view` drops here, which stops the server.
        view.publisher = Some(publisher?);
        Ok(view)
    }

    /// Where it listens (the port chosen when 0 was asked for).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Whether a client is connected (publishing is skipped otherwise).
    pub fn has_clients(&self) -> bool {
        self.shared.clients.load(Ordering::Relaxed) > 0
    }

    /// Offers a finished cycle without waiting: copied and queued only while a client is
    /// connected, dropped (and counted) when the publisher is behind.
    pub fn publish_cycle(&self, c: &Cycle) {
        if self.has_clients() {
            self.offer(Item::Cycle(Box::new(c.clone())));
        }
    }

    /// Offers a status message, as [`Self::publish_cycle`].
    pub fn publish_status(&self, s: LinkStatus) {
        if self.has_clients() {
            self.offer(Item::Status(Box::new(s)));
        }
    }

    fn offer(&self, item: Item) {
        let Some(tx) = &self.tx else { return };
        if let Err(TrySendError::Full(Item::Cycle(_))) = tx.try_send(item) {
            self.shared.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Cycles not published so far because the publisher was behind.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// The counters so far.
    pub fn stats(&self) -> LiveStats {
        let s = &self.shared;
        LiveStats {
            clients: s.clients.load(Ordering::Relaxed),
            served: s.served.load(Ordering::Relaxed),
            dropped_cycles: s.dropped.load(Ordering::Relaxed),
            lagged_messages: s.lagged.load(Ordering::Relaxed),
        }
    }

    /// Stops serving: the publisher ends, the server and its clients are closed.
    pub fn close(mut self) -> LiveStats {
        self.stop();
        self.stats()
    }

    fn stop(&mut self) {
        self.tx = None;
        if let Some(p) = self.publisher.take() {
            let _ = p.join();
        }
        match self.server.take() {
            Some(Server::Task(t)) => t.abort(),
            Some(Server::Thread(stop, t)) => {
                let _ = stop.send(());
                let _ = t.join();
            }
            None => {}
        }
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The side thread's body: a current-thread runtime serving until `stop`; where it listens
/// (or why it cannot) goes to `ready`.
fn side_runtime(
    addr: SocketAddr,
    bus: Bus,
    shared: Arc<Shared>,
    ready: &mpsc::Sender<io::Result<SocketAddr>>,
    stop: oneshot::Receiver<()>,
) {
    let rt = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    rt.block_on(async move {
        let listener = match TcpListener::bind(addr).await {
            Ok(l) => l,
            Err(e) => {
                let _ = ready.send(Err(e));
                return;
            }
        };
        let _ = ready.send(listener.local_addr());
        tokio::select! {
            _ = accept_loop(listener, bus, shared) => {}
            _ = stop => {}
        }
    });
}

/// Encodes one item and puts its messages on the bus (no receiver: nobody listens).
fn publish(enc: &CycleEncoder, bus: &Bus, item: &Item) {
    match item {
        Item::Cycle(c) => {
            let log_time_ns = log_time_ns(c.t_s);
            for m in enc.cycle(c) {
                let _ = bus.send(Outgoing {
                    channel: LiveChannel::Record(m.channel),
                    log_time_ns,
                    data: m.data.into(),
                });
            }
        }
        Item::Status(s) => {
            // A struct of numbers, strings and options: serialization cannot fail.
            let data = serde_json::to_vec(s).unwrap_or_default();
            let _ = bus.send(Outgoing {
                channel: LiveChannel::Status,
                log_time_ns: log_time_ns(s.t_s),
                data: data.into(),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hover_state;
    use crate::pipeline::converged_cycle;

    /// A view whose publisher never takes from its queue: the queue's receiver, held by the
    /// test, and no server.
    fn stalled(clients: usize) -> (LiveView, mpsc::Receiver<Item>) {
        let (tx, rx) = mpsc::sync_channel::<Item>(QUEUE);
        let shared = new_shared();
        shared.clients.store(clients, Ordering::Relaxed);
        let view = LiveView {
            tx: Some(tx),
            shared,
            addr: "127.0.0.1:0".parse().unwrap(),
            publisher: None,
            server: None,
        };
        (view, rx)
    }

    #[test]
    fn cycles_a_stalled_publisher_cannot_take_are_dropped_and_counted_and_statuses_are_not() {
        let c = converged_cycle(vec![hover_state([0.0, 0.0, -1.0], 0.0); 2]);
        // GIVEN a watched view whose publisher is stuck
        let (view, rx) = stalled(1);
        // WHEN three cycles more than its queue holds are offered, then a status
        for _ in 0..QUEUE + 3 {
            view.publish_cycle(&c);
        }
        view.publish_status(LinkStatus::simulated(&c, 1, 0));
        // THEN the queue holds the first QUEUE, the three beyond are counted, the status is not
        assert_eq!(view.dropped(), 3);
        assert_eq!(view.stats().dropped_cycles, 3);
        assert_eq!(rx.try_iter().count(), QUEUE);
        // GIVEN a view nobody watches: nothing is queued, nothing counted
        let (view, rx) = stalled(0);
        assert!(!view.has_clients());
        view.publish_cycle(&c);
        view.publish_status(LinkStatus::simulated(&c, 1, 0));
        assert_eq!((view.dropped(), rx.try_iter().count()), (0, 0));
    }
}
