//! The bodies of the CLI's subcommands; `main.rs` only parses arguments and dispatches.

pub mod check_config;
pub mod costmap;
pub mod lidar_dump;
pub mod plan;
pub mod replay;
pub mod run;
pub mod segments;
pub mod sim;
pub mod sim_picture;
pub mod sim_record;
pub mod sitl;
pub mod sweep;
pub mod sweep_csv;
pub mod sweep_plan;

/// Parses `--foxglove ADDR:PORT` (a host name is resolved, its first address taken).
///
/// # Errors
/// A value that is not an address with a port, naming it.
pub fn listen_addr(s: &str) -> anyhow::Result<std::net::SocketAddr> {
    use std::net::ToSocketAddrs;
    let bad = |why: String| {
        anyhow::anyhow!(
            "--foxglove {s:?}: {why}; expected ADDR:PORT, e.g. 127.0.0.1:8765 or 0.0.0.0:8765"
        )
    };
    s.to_socket_addrs()
        .map_err(|e| bad(e.to_string()))?
        .next()
        .ok_or_else(|| bad("no address".into()))
}

/// Prints a run's summary and writes its `--json` document: to the file named, or with `-` to
/// stdout, which then carries the JSON alone (the summary goes to stderr) so it pipes into a
/// JSON reader.
///
/// # Errors
/// A document that cannot be serialized, a file that cannot be written (naming it).
pub fn report(
    summary: &str,
    json: Option<&str>,
    doc: &impl serde::Serialize,
) -> anyhow::Result<()> {
    use anyhow::Context;
    match json {
        Some("-") => {
            eprintln!("{summary}");
            println!("{}", serde_json::to_string_pretty(doc)?);
        }
        Some(file) => {
            println!("{summary}");
            std::fs::write(file, serde_json::to_string_pretty(doc)?)
                .with_context(|| format!("{file}: cannot write"))?;
        }
        None => println!("{summary}"),
    }
    Ok(())
}

/// The line that tells where the live view is.
pub fn live_banner(addr: std::net::SocketAddr) -> String {
    format!(
        "live view: ws://{addr} (Foxglove: Open connection → Foxglove WebSocket; layout \
         docs/foxglove-layout.json)"
    )
}

/// Logs through `tracing` to stderr with timestamps: `RUST_LOG` when set, else `level`
/// (`log.level`). A bad filter falls back to `info` with a note.
pub fn init_logging(level: &str) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env()
        .or_else(|_| EnvFilter::try_new(level))
        .unwrap_or_else(|e| {
            eprintln!("note: log.level {level:?}: {e}; logging at info");
            EnvFilter::new("info")
        });
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
}
