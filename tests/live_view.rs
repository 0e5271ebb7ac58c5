//! The live view answers an independent Foxglove WebSocket client (tests/peers/
//! foxglove_client.py on the PyPI `websockets` package; skipped with a note when missing,
//! failing instead when `CI` is set): the advertised channels with their schemas, a message
//! on each of scan, segments, plan, footprint and status, a status answer to each bad
//! request; the server itself (`LiveView`), and wired into `sim --realtime --foxglove` and
//! `run --foxglove`.
//!
//! Publishing loops are bounded by a count and end when the peer exits; the peer has its own
//! timeout. Nothing here depends on how fast the machine is.

#[path = "common/peer.rs"]
mod peer;

use morphoplan::config::Config;
use morphoplan::daemon::live::LiveView;
use morphoplan::live::{LinkStatus, LiveChannel};
use morphoplan::model::hover_state;
use morphoplan::mpc::WallClock;
use morphoplan::perception::Scan;
use morphoplan::pipeline::{Cycle, PlanStage};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

/// The topics the issue asks a message on.
const EXPECTED: [&str; 5] = [
    "/foxglove/scan",
    "/foxglove/segments",
    "/foxglove/plan",
    "/foxglove/footprint",
    "/morphoplan/status",
];

fn have_peer() -> bool {
    let have = Command::new("python3")
        .args(["-c", "import websockets.sync.client"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        peer::missing("python3 with websockets");
    }
    have
}

fn peer(addr: SocketAddr, args: &[&str]) -> Child {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peers/foxglove_client.py"
    );
    Command::new("python3")
        .arg(script)
        .arg(format!("ws://{addr}"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3")
}

fn expect_args() -> Vec<&'static str> {
    EXPECTED.iter().flat_map(|t| ["--expect", *t]).collect()
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A revolution in a room with a wall 1.5 m ahead, 6 m elsewhere.
fn wall_scan() -> Scan {
    let n = 720;
    let angles_rad: Vec<f64> = (0..n)
        .map(|i| f64::from(i) * std::f64::consts::TAU / f64::from(n))
        .collect();
    let ranges_m = angles_rad
        .iter()
        .map(|a| {
            let c = a.cos();
            if c > 0.3 {
                1.5 / c
            } else {
                6.0
            }
        })
        .collect();
    Scan {
        stamp_s: 0.0,
        angles_rad,
        ranges_m,
        quality: None,
    }
}

/// A real planner cycle: hovering 1.2 m up before the wall, flying towards a point beside it.
fn cycle(cfg: &Config) -> Cycle {
    let mut stage = PlanStage::new(cfg, cfg, Some(vec![[1.0, 1.0, 1.2]]));
    let c = stage.cycle(
        hover_state([0.0, 0.0, -1.2], 0.0),
        &wall_scan(),
        0.0,
        &WallClock::new(),
    );
    assert!(c.output.is_ok(), "{:?}", c.output.err());
    assert!(!c.segments.is_empty(), "the wall gave no segment");
    c
}

/// Publishes cycles (10 ms apart) until the peer exits; at most 6000 of them.
/// Publishes until the peer exits (at most 6000 rounds): its output, and whether the view
/// ever said a client was connected.
fn publish_until_done(live: &LiveView, c: &Cycle, mut child: Child) -> (Output, bool) {
    let mut c = c.clone();
    let mut connected = false;
    for k in 0..6000u64 {
        if child.try_wait().expect("peer").is_some() {
            break;
        }
        connected |= live.has_clients();
        c.t_s = 0.1 * k as f64;
        live.publish_cycle(&c);
        live.publish_status(LinkStatus::simulated(&c, k + 1, live.dropped()));
        std::thread::sleep(Duration::from_millis(10));
    }
    if child.try_wait().expect("peer").is_none() {
        let _ = child.kill();
    }
    (child.wait_with_output().expect("peer output"), connected)
}

fn line<'a>(out: &'a str, prefix: &str) -> &'a str {
    out.lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line {prefix}… in\n{out}"))
}

#[test]
fn the_live_server_answers_a_foxglove_client_with_the_advertised_channels() {
    if !have_peer() {
        return;
    }
    let cfg = Config::default();
    let c = cycle(&cfg);
    let live = LiveView::spawn("127.0.0.1:0".parse().unwrap(), &cfg).expect("serve");
    // Nothing is copied for a view nobody watches.
    assert!(!live.has_clients());
    let mut args = expect_args();
    args.push("--garbage");
    let child = peer(live.local_addr(), &args);
    let (o, connected) = publish_until_done(&live, &c, child);
    assert!(connected, "the view never counted its client");
    let stats = live.close();
    let (out, err) = text(&o);
    assert!(o.status.success(), "peer failed:\n{out}\n{err}");
    assert_eq!(
        line(&out, "subprotocol,"),
        "subprotocol,foxglove.websocket.v1"
    );
    // No capabilities; a session id (the start time in ms) so a client can tell two runs apart.
    let server = line(&out, "server,");
    let session = server
        .strip_prefix("server,morphoplan,,")
        .unwrap_or_else(|| panic!("{server}"));
    assert!(
        !session.is_empty() && session.chars().all(|c| c.is_ascii_digit()),
        "session id {session:?}"
    );
    // Every channel, with its id, encodings and schema; a JSON schema's title is its name.
    let channels: Vec<&str> = out.lines().filter(|l| l.starts_with("channel,")).collect();
    assert_eq!(channels.len(), LiveChannel::COUNT, "{out}");
    for ch in LiveChannel::all() {
        let d = ch.def();
        let title = if d.schema_encoding == "jsonschema" {
            d.schema_name
        } else {
            "-"
        };
        let want = format!(
            "channel,{},{},{},{},{},{title}",
            ch.id(),
            d.topic,
            d.message_encoding,
            d.schema_name,
            d.schema_encoding
        );
        assert!(channels.contains(&want.as_str()), "{want} not in\n{out}");
    }
    for (topic, schema) in [
        ("/foxglove/scan", "foxglove.LaserScan"),
        ("/foxglove/segments", "foxglove.SceneUpdate"),
        ("/foxglove/footprint", "foxglove.SceneUpdate"),
        ("/foxglove/plan", "foxglove.PosesInFrame"),
        ("/foxglove/tf", "foxglove.FrameTransform"),
        ("/morphoplan/status", "morphoplan.LinkStatus"),
    ] {
        assert!(
            channels
                .iter()
                .any(|l| l.contains(&format!(",{topic},json,{schema},jsonschema,"))),
            "{topic} {schema}: {out}"
        );
    }
    // Each bad request was answered, and the connection went on.
    let statuses: Vec<&str> = out.lines().filter(|l| l.starts_with("status,")).collect();
    assert_eq!(statuses.len(), 4, "{out}");
    assert!(statuses[0].contains("not a JSON object"), "{out}");
    assert!(statuses[1].contains("no channel with id 9999"), "{out}");
    assert!(statuses[2].starts_with("status,2,") && statuses[2].contains("binary"));
    assert!(
        statuses[3].contains("\"getParameters\" is not supported"),
        "{out}"
    );
    // A message on each expected topic, decoded.
    let rays = wall_scan().ranges_m.len();
    let want = [
        ("/foxglove/scan", format!("ranges {rays} frame lidar")),
        ("/foxglove/segments", "entities 1".to_string()),
        ("/foxglove/footprint", "entities 1".to_string()),
        ("/foxglove/plan", "frame ned".to_string()),
        (
            "/morphoplan/status",
            "phase Simulated source sim".to_string(),
        ),
    ];
    for (topic, summary) in want {
        let l = line(&out, &format!("message,{topic},"));
        assert!(l.contains(&summary), "{l}: want {summary}");
    }
    assert_eq!(stats.served, 1);
    assert_eq!(stats.clients, 0, "the client was not let go");
}

#[test]
fn either_name_of_protocol_v1_is_answered_and_other_subprotocols_are_refused() {
    if !have_peer() {
        return;
    }
    let live = LiveView::spawn("127.0.0.1:0".parse().unwrap(), &Config::default()).unwrap();
    let addr = live.local_addr();
    let sdk = peer(
        addr,
        &["--subprotocol", "foxglove.sdk.v1", "--seconds", "0.05"],
    );
    let o = sdk.wait_with_output().unwrap();
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert_eq!(line(&out, "subprotocol,"), "subprotocol,foxglove.sdk.v1");
    let o = peer(addr, &["--subprotocol", "chat", "--seconds", "0.05"])
        .wait_with_output()
        .unwrap();
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(4), "{out}\n{err}");
    assert_eq!(line(&out, "refused,"), "refused,400");
    let stats = live.close();
    assert_eq!(stats.served, 1, "{stats:?}");
}

#[test]
fn bytes_that_are_not_a_websocket_handshake_close_only_that_connection() {
    let live = LiveView::spawn("127.0.0.1:0".parse().unwrap(), &Config::default()).unwrap();
    let addr = live.local_addr();
    for junk in [
        &b"\x00\xff\x13\x37 not http at all\r\n\r\n"[..],
        b"GET / HTTP/1.1\r\nHost: x\r\n\r\n",
        b"GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
          Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n",
    ] {
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        s.write_all(junk).unwrap();
        let mut answer = Vec::new();
        // The server answers (an HTTP error, or nothing) and closes: read_to_end returns.
        let _ = s.read_to_end(&mut answer);
        let head = String::from_utf8_lossy(&answer);
        assert!(
            !head.contains(" 101 "),
            "a handshake without the subprotocol was accepted: {head}"
        );
    }
    assert_eq!(live.close().served, 0);
}

/// A raw connection to the view that never sends its handshake (the view would wait 5 s for
/// it). Connecting once the view has stopped would prove nothing: another test's view may be
/// listening on the freed port by then.
fn held_connection(addr: SocketAddr) -> TcpStream {
    let s = TcpStream::connect(addr).expect("listening");
    s.set_read_timeout(Some(Duration::from_secs(4))).unwrap();
    s
}

/// Whether the view closed `s`: end of stream, or a reset when it went before accepting it.
/// Still open, the read times out.
fn closed_by_the_view(mut s: TcpStream) -> bool {
    let mut b = [0u8; 1];
    match s.read(&mut b) {
        Ok(0) => true,
        Err(e) => matches!(
            e.kind(),
            std::io::ErrorKind::ConnectionReset | std::io::ErrorKind::ConnectionAborted
        ),
        Ok(_) => false,
    }
}

/// A view served as a task of a runtime of the test's (as `run --foxglove` serves it on the
/// daemon's), with a connection it has taken.
fn served_on_a_runtime() -> (tokio::runtime::Runtime, LiveView, TcpStream) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let live = rt
        .block_on(LiveView::serve(
            "127.0.0.1:0".parse().unwrap(),
            &Config::default(),
        ))
        .unwrap();
    let held = held_connection(live.local_addr());
    turns(&rt);
    (rt, live, held)
}

/// Lets the runtime's tasks run a few turns.
fn turns(rt: &tokio::runtime::Runtime) {
    rt.block_on(async {
        for _ in 0..20 {
            tokio::task::yield_now().await;
        }
    });
}

#[test]
fn a_view_on_the_daemons_runtime_lets_its_connections_go_when_closed() {
    let (rt, live, held) = served_on_a_runtime();
    // WHEN it is closed and the runtime runs on, THEN its task is gone with its connections
    live.close();
    turns(&rt);
    assert!(closed_by_the_view(held), "a connection outlived close");
}

#[test]
fn a_view_dropped_without_close_lets_its_connections_go() {
    // (a flight that ends on an error drops its view unclosed)
    let (rt, live, held) = served_on_a_runtime();
    drop(live);
    turns(&rt);
    assert!(closed_by_the_view(held), "a connection outlived the view");
}

/// Reads `child`'s stderr until a line with `ws://ADDR`, the live view's banner.
fn banner_addr(child: &mut Child) -> SocketAddr {
    let err = child.stderr.take().expect("stderr");
    let mut lines = BufReader::new(err).lines();
    for _ in 0..200 {
        let Some(Ok(l)) = lines.next() else { break };
        if let Some((_, rest)) = l.split_once("live view: ws://") {
            let addr = rest.split_whitespace().next().unwrap_or_default();
            // Drain the rest so the command never blocks on a full pipe.
            std::thread::spawn(move || lines.for_each(drop));
            return addr.parse().expect("banner address");
        }
    }
    let _ = child.kill();
    panic!("no live-view banner on stderr");
}

fn morphoplan(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("morphoplan")
}

fn stop(mut child: Child) {
    let _ = child.kill();
    let _ = child.wait();
}

#[test]
fn sim_realtime_foxglove_serves_the_flight() {
    if !have_peer() {
        return;
    }
    let mut sim = morphoplan(&["sim", "--realtime", "--foxglove", "127.0.0.1:0"]);
    let addr = banner_addr(&mut sim);
    let o = peer(addr, &expect_args()).wait_with_output().unwrap();
    stop(sim);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(line(&out, "message,/morphoplan/status,").contains("source sim"));
    assert!(line(&out, "message,/foxglove/scan,").contains("frame lidar"));
}

#[test]
fn run_foxglove_serves_the_link_status() {
    if !have_peer() {
        return;
    }
    // No autopilot: the daemon follows nobody and plans nothing, but its status is served.
    let mut run = morphoplan(&[
        "run",
        "--lidar",
        "csv:tests/data/scan_wall.csv",
        "--mavlink",
        "udpin:127.0.0.1:0",
        "--foxglove",
        "127.0.0.1:0",
        "--duration",
        "60",
    ]);
    let addr = banner_addr(&mut run);
    let o = peer(addr, &["--expect", "/morphoplan/status"])
        .wait_with_output()
        .unwrap();
    stop(run);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    let l = line(&out, "message,/morphoplan/status,");
    assert!(l.contains("source run"), "{l}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("channel,")).count(),
        LiveChannel::COUNT
    );
}

#[test]
fn a_port_in_use_is_an_error_before_the_flight() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let o = Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .args(["sim", "--realtime", "--foxglove", &addr])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("serving the live view on {addr}")),
        "{err}"
    );
    assert!(!err.contains("flying"), "flew anyway: {err}");
}

#[test]
fn foxglove_needs_realtime() {
    let o = Command::new(env!("CARGO_BIN_EXE_morphoplan"))
        .args(["sim", "--foxglove", "127.0.0.1:0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--realtime"));
}

/// Every topic a panel of docs/foxglove-layout.json reads (3D topics, message paths).
fn layout_topics(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                if k.starts_with('/') {
                    out.push(k.clone());
                }
                let path = x.as_str().filter(|_| k == "value" || k == "topicPath");
                if let Some(path) = path {
                    // A message path: the topic, then `.field…`.
                    out.push(path.split('.').next().unwrap_or(path).to_string());
                }
                layout_topics(x, out);
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| layout_topics(x, out)),
        _ => {}
    }
}

#[test]
fn the_layout_shows_the_scene_and_the_status_and_only_served_topics() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/foxglove-layout.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut topics = Vec::new();
    layout_topics(&v["configById"], &mut topics);
    let served: Vec<&str> = LiveChannel::all().map(|c| c.def().topic).collect();
    for t in &topics {
        assert!(served.contains(&t.as_str()), "{t} is not served");
    }
    let panel = &v["configById"]["3D!morphoplan"]["topics"];
    for t in EXPECTED.iter().filter(|t| t.starts_with("/foxglove/")) {
        assert_eq!(panel[*t]["visible"], true, "{t} not in the 3D panel");
    }
    assert_eq!(
        v["configById"]["RawMessages!status"]["topicPath"],
        "/morphoplan/status"
    );
}
