//! Running work off the GIL while the calling thread relays progress and Ctrl-C: the one
//! scaffold [`crate::sweep`] and [`crate::montecarlo`] share.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

/// How often the GIL-side loop wakes to check Ctrl-C when no work has finished, ms.
const POLL_MS: u64 = 100;

/// What the work sees of the GIL side: report a finished item, ask whether to stop.
pub struct Ticker<'a> {
    tx: mpsc::Sender<()>,
    cancel: &'a AtomicBool,
}

impl Ticker<'_> {
    /// Reports one finished item; returns false once the caller asked to stop (a progress
    /// callback raised, or Ctrl-C).
    pub fn tick(&self) -> bool {
        // The receiver outlives the work; a send cannot fail before.
        let _ = self.tx.send(());
        !self.cancelled()
    }

    /// True once the caller asked to stop.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Runs `work` on a scoped thread with the GIL released. Meanwhile this thread calls
/// `progress(done, total)` for every [`Ticker::tick`] and checks for signals every
/// [`POLL_MS`]; the first Python error (from the callback or a `KeyboardInterrupt`) cancels
/// the work and is returned once it has wound down. A panic in `work` is returned as its
/// message (`Ok(Err(text))`), never unwound into Python.
pub fn run_with_progress<R: Send>(
    py: Python<'_>,
    total: usize,
    progress: Option<Bound<'_, PyAny>>,
    work: impl FnOnce(&Ticker<'_>) -> R + Send,
) -> PyResult<Result<R, String>> {
    let progress: Option<Py<PyAny>> = progress.filter(|p| !p.is_none()).map(Bound::unbind);
    let (result, stop) = py.detach(|| {
        let cancel = AtomicBool::new(false);
        let (tx, rx) = mpsc::channel::<()>();
        let mut stop: Option<PyErr> = None;
        let result = std::thread::scope(|scope| {
            let cancel = &cancel;
            let worker = scope.spawn(move || {
                let ticker = Ticker { tx, cancel };
                catch_unwind(AssertUnwindSafe(|| work(&ticker)))
            });
            let mut done = 0usize;
            loop {
                let msg = rx.recv_timeout(Duration::from_millis(POLL_MS));
                if matches!(msg, Err(mpsc::RecvTimeoutError::Disconnected)) {
                    break;
                }
                Python::attach(|py| {
                    if stop.is_some() {
                        return;
                    }
                    let r = match (&msg, &progress) {
                        (Ok(()), Some(cb)) => {
                            done += 1;
                            cb.call1(py, (done, total)).map(drop)
                        }
                        _ => Ok(()),
                    }
                    .and_then(|()| py.check_signals());
                    if let Err(e) = r {
                        stop = Some(e);
                        cancel.store(true, Ordering::Relaxed);
                    }
                });
            }
            // The work's own panics are caught inside the thread; join cannot carry one.
            worker.join().unwrap_or_else(Err)
        });
        (result, stop)
    });
    if let Some(e) = stop {
        return Err(e);
    }
    Ok(result.map_err(|p| crate::errors::panic_text(p.as_ref())))
}
