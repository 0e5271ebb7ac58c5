//! The live view's sockets: the accept loop and one task per client, speaking the Foxglove
//! WebSocket protocol ([`crate::live::protocol`]) over tokio-tungstenite. A client gets
//! `serverInfo` and `advertise`, then the messages of the channels it subscribes to from the
//! shared bus; a client that reads too slowly misses messages (counted), it never slows the
//! publisher. Whatever a client sends is answered with a status or ignored; a client that
//! breaks the WebSocket protocol is disconnected.

use super::live::{Bus, Outgoing, Shared};
use crate::live::protocol::{self, select_subprotocol};
use crate::live::{LiveChannel, Session};
use futures_util::{SinkExt, StreamExt};
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::broadcast::error::RecvError;
use tokio::task::JoinSet;
use tokio_tungstenite::tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tokio_tungstenite::tungstenite::http::{HeaderValue, StatusCode};
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;
use tokio_tungstenite::tungstenite::Message;
use tracing::{info, warn};

/// Clients served at once; more are refused (each holds a copy of the stream).
pub const MAX_CLIENTS: usize = 4;
/// A connection that has not finished the WebSocket handshake by then is closed.
const HANDSHAKE_WAIT: Duration = Duration::from_secs(5);
/// The largest message a client may send: its requests are small JSON objects.
const MAX_CLIENT_MESSAGE: usize = 64 << 10;

/// Accepts clients until the task is dropped (their tasks end with it).
pub(crate) async fn accept_loop(listener: TcpListener, bus: Bus, shared: Arc<Shared>) {
    let mut clients = JoinSet::new();
    loop {
        let (stream, peer) = match listener.accept().await {
            Ok(a) => a,
            Err(e) => {
                // Out of file descriptors and the like: try again shortly.
                warn!("live view: accept: {e}");
                tokio::time::sleep(Duration::from_millis(100)).await;
                continue;
            }
        };
        while clients.try_join_next().is_some() {}
        if clients.len() >= MAX_CLIENTS {
            warn!("live view: refusing {peer}: {MAX_CLIENTS} clients are connected");
            continue;
        }
        clients.spawn(client(stream, peer, bus.clone(), Arc::clone(&shared)));
    }
}

/// Counts a connected client while it lives (also when its task is aborted).
struct Connected(Arc<Shared>);

impl Connected {
    fn new(shared: Arc<Shared>) -> Self {
        shared.clients.fetch_add(1, Ordering::Relaxed);
        shared.served.fetch_add(1, Ordering::Relaxed);
        Self(shared)
    }
}

impl Drop for Connected {
    fn drop(&mut self) {
        self.0.clients.fetch_sub(1, Ordering::Relaxed);
    }
}

/// The handshake's answer: the subprotocol the client offered that this server speaks, or
/// 400 naming the ones it does.
#[allow(clippy::result_large_err)] // the signature is tungstenite's callback
fn negotiate(req: &Request, mut res: Response) -> Result<Response, ErrorResponse> {
    let offered = req
        .headers()
        .get_all("sec-websocket-protocol")
        .iter()
        .filter_map(|v| v.to_str().ok());
    match select_subprotocol(offered) {
        Some(p) => {
            res.headers_mut()
                .insert("sec-websocket-protocol", HeaderValue::from_static(p));
            Ok(res)
        }
        None => {
            let mut e = ErrorResponse::new(Some(format!(
                "offer the WebSocket subprotocol {}",
                protocol::SUBPROTOCOLS.join(" or ")
            )));
            *e.status_mut() = StatusCode::BAD_REQUEST;
            Err(e)
        }
    }
}

async fn client(stream: TcpStream, peer: SocketAddr, bus: Bus, shared: Arc<Shared>) {
    let config = WebSocketConfig::default()
        .max_message_size(Some(MAX_CLIENT_MESSAGE))
        .max_frame_size(Some(MAX_CLIENT_MESSAGE));
    let handshake =
        tokio_tungstenite::accept_hdr_async_with_config(stream, negotiate, Some(config));
    let ws = match tokio::time::timeout(HANDSHAKE_WAIT, handshake).await {
        Ok(Ok(ws)) => ws,
        Ok(Err(e)) => {
            warn!("live view: {peer}: handshake: {e}");
            return;
        }
        Err(_) => {
            warn!("live view: {peer}: no handshake within {HANDSHAKE_WAIT:?}");
            return;
        }
    };
    let _connected = Connected::new(Arc::clone(&shared));
    info!("live view: {peer} connected");
    let why = match serve(ws, bus, &shared).await {
        Ok(()) => "closed".to_string(),
        Err(e) => e.to_string(),
    };
    info!("live view: {peer} disconnected ({why})");
}

type Ws = tokio_tungstenite::WebSocketStream<TcpStream>;
type WsError = tokio_tungstenite::tungstenite::Error;

/// One client's session after the handshake, until it closes or the connection fails.
async fn serve(ws: Ws, bus: Bus, shared: &Shared) -> Result<(), WsError> {
    let (mut tx, mut rx) = ws.split();
    let info = protocol::server_info("morphoplan", &shared.session_id);
    tx.send(Message::text(info)).await?;
    tx.send(Message::text(protocol::advertise(LiveChannel::all())))
        .await?;
    let mut inbox = bus.subscribe();
    let mut session = Session::new();
    loop {
        tokio::select! {
            m = rx.next() => {
                let replies = match m {
                    Some(Ok(Message::Text(t))) => session.handle_text(t.as_str()),
                    Some(Ok(Message::Binary(b))) => vec![session.handle_binary(b.len())],
                    Some(Ok(Message::Close(_))) | None => return Ok(()),
                    Some(Ok(_)) => Vec::new(), // ping, pong: tungstenite answers pings
                    Some(Err(e)) => return Err(e),
                };
                for r in replies {
                    tx.send(Message::text(r.to_json())).await?;
                }
            }
            o = inbox.recv() => match o {
                Ok(o) => send_if_subscribed(&mut tx, &session, &o).await?,
                Err(RecvError::Lagged(n)) => {
                    shared.lagged.fetch_add(n, Ordering::Relaxed);
                }
                Err(RecvError::Closed) => return Ok(()),
            },
        }
    }
}

async fn send_if_subscribed(
    tx: &mut futures_util::stream::SplitSink<Ws, Message>,
    session: &Session,
    o: &Outgoing,
) -> Result<(), WsError> {
    let Some(id) = session.subscription(o.channel) else {
        return Ok(());
    };
    let frame = protocol::message_data(id, o.log_time_ns, &o.data);
    tx.send(Message::binary(frame)).await
}
