//! Running library work on a thread of its own while the calling Python
//! thread releases the GIL, waking every [`POLL`] to run Python's signal
//! handlers (Ctrl-C is a `KeyboardInterrupt`) and the progress callback.
//! An exception from either raises the work's interrupt flag: a run then
//! checkpoints and stops as `silo run` does on SIGINT, and the exception is
//! handed back once the work has returned.

use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// How often the waiting thread takes the GIL back.
pub const POLL: Duration = Duration::from_millis(100);

/// Set when the work returns (or panics).
#[derive(Default)]
struct Done {
    done: Mutex<bool>,
    cv: Condvar,
}

impl Done {
    fn set(&self) {
        *self.done.lock().unwrap_or_else(|e| e.into_inner()) = true;
        self.cv.notify_all();
    }

    /// Whether it is done, waiting at most `d` for it.
    fn wait(&self, d: Duration) -> bool {
        let g = self.done.lock().unwrap_or_else(|e| e.into_inner());
        let (g, _) = self
            .cv
            .wait_timeout_while(g, d, |done| !*done)
            .unwrap_or_else(|e| e.into_inner());
        *g
    }
}

/// Sets [`Done`] when dropped, so a panicking work still wakes the waiter.
struct SetOnDrop<'a>(&'a Done);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.set();
    }
}

/// What became of watched work.
pub struct Watched<T> {
    /// The work's own result, or the message of its panic.
    pub result: Result<T, String>,
    /// The first exception raised while it ran (Ctrl-C, or the callback's).
    pub raised: Option<PyErr>,
}

impl<T> Watched<T> {
    /// The work's result once it has returned: its panic becomes a
    /// `RuntimeError`; an exception other than Ctrl-C raised while it ran is
    /// returned as it is; Ctrl-C becomes a `KeyboardInterrupt` whose message
    /// `on_interrupt` makes from the result (what was kept).
    pub fn outcome(self, py: Python<'_>, on_interrupt: impl FnOnce(&T) -> String) -> PyResult<T> {
        let result = self.result.map_err(|panic| {
            crate::runtime_error(anyhow::anyhow!(
                "internal error, a bug in silo (please report it): {panic}"
            ))
        })?;
        match self.raised {
            Some(e) if !e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => Err(e),
            Some(_) => Err(crate::interrupted(on_interrupt(&result))),
            None => Ok(result),
        }
    }
}

/// Run `work` on a new thread; until it returns, release the GIL and wake
/// every [`POLL`] to check Python's signals and call `poll`. The first
/// exception raised by either sets `interrupt` and is kept; after it,
/// neither is called again.
pub fn watched<T: Send>(
    py: Python<'_>,
    interrupt: &AtomicBool,
    mut poll: impl FnMut() -> PyResult<()>,
    work: impl FnOnce() -> T + Send,
) -> Watched<T> {
    let done = Done::default();
    std::thread::scope(|s| {
        let handle = s.spawn(|| {
            let _done = SetOnDrop(&done);
            work()
        });
        let mut raised: Option<PyErr> = None;
        loop {
            let finished = py.detach(|| done.wait(POLL));
            if raised.is_none() {
                if let Err(e) = py.check_signals().and_then(|()| poll()) {
                    interrupt.store(true, Ordering::SeqCst);
                    raised = Some(e);
                }
            }
            if finished {
                break;
            }
        }
        let result = handle
            .join()
            .map_err(|payload| silo::panic_message(&*payload));
        Watched { result, raised }
    })
}
