//! The LiDAR on its own std thread: revolutions from any source, turned into the body frame,
//! stamped with their arrival on the daemon's clock and published so that the newest wins (a
//! planner that is behind never works through a backlog). A file source plays at
//! `lidar.rate_hz`. The feed warns once the source has been silent for a second.

use crate::config::LidarConfig;
use crate::lidar::serial::LidarCounts;
use crate::lidar::source::{to_body_frame, Next, ScanStream};
use crate::perception::Scan;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tokio::sync::watch;
use tracing::{info, warn};

/// The newest revolution and when it arrived (s on the daemon's clock).
#[derive(Debug, Clone)]
pub struct Arrival {
    /// Arrival time, s on the daemon's clock.
    pub received_s: f64,
    /// The revolution, in the body frame.
    pub scan: Arc<Scan>,
}

/// The running feed.
pub struct LidarFeed {
    /// The newest revolution (None before the first).
    pub newest: watch::Receiver<Option<Arrival>>,
    stop: Arc<AtomicBool>,
    /// Set when the source ended by itself (a file played out), not by a panic.
    pub ended: Arc<AtomicBool>,
    counts: Arc<Mutex<Option<LidarCounts>>>,
    handle: Option<JoinHandle<()>>,
}

/// How long a live source may be silent before a warning.
const SILENT_WARN: Duration = Duration::from_secs(1);

impl LidarFeed {
    /// Starts the feed thread; arrival times are seconds since `epoch`.
    ///
    /// # Errors
    /// When the OS refuses a thread.
    pub fn spawn(
        stream: ScanStream,
        cfg: LidarConfig,
        source: String,
        epoch: Instant,
    ) -> std::io::Result<Self> {
        let (tx, rx) = watch::channel(None);
        let stop = Arc::new(AtomicBool::new(false));
        let ended = Arc::new(AtomicBool::new(false));
        let counts = Arc::new(Mutex::new(None));
        let ctx = Ctx {
            cfg,
            source,
            epoch,
            stop: stop.clone(),
            ended: ended.clone(),
            counts: counts.clone(),
        };
        let handle = std::thread::Builder::new()
            .name("lidar-feed".into())
            .spawn(move || ctx.run(stream, &tx))?;
        Ok(Self {
            newest: rx,
            stop,
            ended,
            counts,
            handle: Some(handle),
        })
    }

    /// A live device's counts (revolutions, rejected, reconnects).
    pub fn counts(&self) -> Option<LidarCounts> {
        self.counts.lock().ok().and_then(|c| *c)
    }

    /// Asks the thread to stop; returns it to be joined (or left, if it does not end in time).
    pub fn stop(&mut self) -> Option<JoinHandle<()>> {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.take()
    }
}

struct Ctx {
    cfg: LidarConfig,
    source: String,
    epoch: Instant,
    stop: Arc<AtomicBool>,
    ended: Arc<AtomicBool>,
    counts: Arc<Mutex<Option<LidarCounts>>>,
}

impl Ctx {
    fn run(&self, mut stream: ScanStream, tx: &watch::Sender<Option<Arrival>>) {
        let paced = matches!(stream, ScanStream::Buffered(_));
        let period = Duration::from_secs_f64(1.0 / self.cfg.rate_hz.max(1e-3));
        let mut last = Instant::now();
        let mut warned = false;
        while !self.stop.load(Ordering::Relaxed) {
            if let Ok(mut c) = self.counts.lock() {
                *c = stream.counts();
            }
            match stream.next_within(Duration::from_millis(50)) {
                Next::Scan(mut s) => {
                    to_body_frame(&mut s, &self.cfg);
                    let received_s = self.epoch.elapsed().as_secs_f64();
                    tx.send_replace(Some(Arrival {
                        received_s,
                        scan: Arc::new(s),
                    }));
                    if warned {
                        info!("LiDAR {}: revolutions again", self.source);
                    }
                    (last, warned) = (Instant::now(), false);
                    if paced {
                        self.sleep(period);
                    }
                }
                Next::Timeout => {
                    if !warned && last.elapsed() >= SILENT_WARN {
                        warn!(
                            "LiDAR {}: no revolution for {:.1} s: holding until it is back",
                            self.source,
                            last.elapsed().as_secs_f64()
                        );
                        warned = true;
                    }
                }
                Next::End => {
                    info!(
                        "LiDAR {}: the source ended: no new plans from here on",
                        self.source
                    );
                    self.ended.store(true, Ordering::Relaxed);
                    break;
                }
            }
        }
        stream.request_stop();
    }

    fn sleep(&self, d: Duration) {
        let until = Instant::now() + d;
        while !self.stop.load(Ordering::Relaxed) && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(10).min(d));
        }
    }
}
