//! Flight recording off the link's path: finished cycles go to a thread that writes them, so a
//! slow disk never delays a setpoint. When the thread falls behind, cycles are dropped and
//! counted rather than queued without bound.

use crate::pipeline::Cycle;
use std::sync::mpsc::{self, SyncSender, TrySendError};
use std::thread::JoinHandle;

/// Where cycles are written (the CLI's flight recorder).
pub trait RecordSink: Send + 'static {
    /// Writes one cycle; errors are the sink's to report and remember.
    fn cycle(&mut self, c: &Cycle);
    /// Closes the record.
    ///
    /// # Errors
    /// A message naming what could not be written.
    fn finish(self: Box<Self>) -> Result<(), String>;
}

/// Cycles waiting for the writer, at most.
const QUEUE: usize = 64;

/// The running recorder thread.
pub struct RecorderThread {
    tx: Option<SyncSender<Cycle>>,
    /// Cycles dropped because the writer was behind.
    pub dropped: u64,
    handle: Option<JoinHandle<Result<(), String>>>,
}

impl RecorderThread {
    /// Starts the writer.
    ///
    /// # Errors
    /// When the OS refuses a thread.
    pub fn spawn(mut sink: Box<dyn RecordSink>) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::sync_channel::<Cycle>(QUEUE);
        let handle = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || {
                for c in rx {
                    sink.cycle(&c);
                }
                sink.finish()
            })?;
        Ok(Self {
            tx: Some(tx),
            dropped: 0,
            handle: Some(handle),
        })
    }

    /// Queues a cycle without waiting; false when the writer thread is gone (it panicked).
    pub fn push(&mut self, c: Cycle) -> bool {
        let Some(tx) = &self.tx else { return true };
        match tx.try_send(c) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => {
                self.dropped += 1;
                true
            }
            Err(TrySendError::Disconnected(_)) => false,
        }
    }

    /// No more cycles: the writer finishes the queue and closes the record.
    pub fn close(&mut self) -> Option<JoinHandle<Result<(), String>>> {
        self.tx = None;
        self.handle.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::PlannerError;
    use crate::perception::Scan;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::{mpsc::Receiver, Arc, Mutex};

    /// A sink whose writes wait for `release`; it tells `started` when it holds the first.
    struct Gate {
        started: mpsc::Sender<()>,
        release: Arc<Mutex<Receiver<()>>>,
        written: Arc<AtomicUsize>,
    }

    impl RecordSink for Gate {
        fn cycle(&mut self, _: &Cycle) {
            let _ = self.started.send(());
            let _ = self.release.lock().unwrap().recv();
            self.written.fetch_add(1, Ordering::Relaxed);
        }
        fn finish(self: Box<Self>) -> Result<(), String> {
            Ok(())
        }
    }

    fn cycle(t_s: f64) -> Cycle {
        Cycle {
            t_s,
            state: [0.0; crate::model::NX],
            scan: Scan {
                stamp_s: t_s,
                angles_rad: vec![],
                ranges_m: vec![],
                quality: None,
            },
            segments: vec![],
            output: Err(PlannerError::NonFiniteTime(t_s)),
            setpoint: Default::default(),
        }
    }

    #[test]
    fn a_writer_behind_drops_what_the_queue_cannot_hold_counts_it_and_writes_the_rest() {
        // GIVEN a writer stuck on its first cycle
        let (started, started_rx) = mpsc::channel();
        let (release_tx, release) = mpsc::channel();
        let written = Arc::new(AtomicUsize::new(0));
        let mut r = RecorderThread::spawn(Box::new(Gate {
            started,
            release: Arc::new(Mutex::new(release)),
            written: written.clone(),
        }))
        .unwrap();
        assert!(r.push(cycle(0.0)));
        started_rx.recv().unwrap();
        // WHEN the queue's worth and three more are pushed
        for k in 0..QUEUE + 3 {
            assert!(r.push(cycle(k as f64)), "cycle {k}: the writer is alive");
        }
        // THEN the three that did not fit were dropped and counted, nothing waited
        assert_eq!(r.dropped, 3);
        // AND once the writer goes on, every queued cycle is written and the record closed
        for _ in 0..=QUEUE {
            release_tx.send(()).unwrap();
        }
        let h = r.close().expect("the writer's handle");
        assert_eq!(h.join().unwrap(), Ok(()));
        assert_eq!(written.load(Ordering::Relaxed), QUEUE + 1);
        assert!(r.close().is_none(), "closed once");
    }
}
