//! Stopping long core calls: a `StopToken` Python can set from a signal handler or
//! another thread, and [`interruptible`], which runs a core call on its own thread
//! while the calling thread keeps checking for signals (Ctrl-C, SIGTERM).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use apapf::planner::StopFlag;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use crate::{panic_error, to_py_err};

/// How often a thread waiting for the core runs Python's signal handlers. Short
/// against the 0.2 s a command has to stop after SIGINT / SIGTERM.
pub(crate) const SIGNAL_POLL: Duration = Duration::from_millis(10);

/// A stop request for a running `plan` or `simulate`: `stop()` (from any thread or
/// a signal handler) makes the core return its best result so far within
/// milliseconds. A token stays set until `reset()`.
#[pyclass(name = "StopToken", module = "apapf._core", frozen)]
pub(crate) struct PyStopToken {
    pub(crate) flag: StopFlag,
}

#[pymethods]
impl PyStopToken {
    #[new]
    fn new() -> Self {
        PyStopToken { flag: StopFlag::new() }
    }

    /// Asks every call using this token to return as soon as it can.
    fn stop(&self) {
        self.flag.stop();
    }

    /// Clears the request, so the token can serve another call.
    fn reset(&self) {
        self.flag.reset();
    }

    /// True once `stop()` was called (and not reset since).
    #[getter]
    fn is_set(&self) -> bool {
        self.flag.is_set()
    }

    fn __repr__(&self) -> String {
        format!("StopToken(is_set={})", if self.flag.is_set() { "True" } else { "False" })
    }
}

/// Runs `f` on a new thread without the GIL while this thread runs Python's signal
/// handlers every [`SIGNAL_POLL`].
///
/// A handler that raises (the default SIGINT handler raises KeyboardInterrupt) ends
/// the wait: with a `stop` flag the flag is set, the core returns within
/// milliseconds, and the exception is raised once it has; without one the
/// exception is raised at once and the detached thread finishes on its own. A
/// handler that only sets the flag (the command line's) lets `f` return its best
/// result normally. A panic in `f` becomes a `RuntimeError`.
pub(crate) fn interruptible<T, F>(py: Python<'_>, stop: Option<&StopFlag>, f: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> apapf::Result<T> + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::Builder::new()
        .name("apapf-core".into())
        .spawn(move || {
            // The receiver is gone only after an exception was raised without a flag.
            let _ = tx.send(catch_unwind(AssertUnwindSafe(f)));
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a thread for the planner: {e}")))?;
    let mut raised: Option<PyErr> = None;
    let mut rx = rx;
    loop {
        // The receiver is not Sync, so it moves into the GIL-free wait and back.
        let (received, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
        rx = back;
        match received {
            Ok(outcome) => {
                let _ = worker.join();
                if let Some(e) = raised {
                    return Err(e);
                }
                return match outcome {
                    Ok(result) => result.map_err(to_py_err),
                    Err(panic) => Err(panic_error(panic)),
                };
            }
            Err(RecvTimeoutError::Timeout) => {
                if raised.is_none() {
                    if let Err(e) = py.check_signals() {
                        match stop {
                            Some(flag) => {
                                flag.stop();
                                raised = Some(e);
                            }
                            None => return Err(e),
                        }
                    }
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err("internal error (a bug in apapf): the planner thread vanished"))
            }
        }
    }
}

/// The stop flag of an optional `StopToken` argument.
pub(crate) fn flag_of(token: Option<PyRef<'_, PyStopToken>>) -> Option<StopFlag> {
    token.map(|t| t.flag.clone())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyStopToken>()
}
