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
