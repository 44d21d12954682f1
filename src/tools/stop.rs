//! Stopping a long job between its units: a frame of `render --frames`, a scene of a
//! several-scene render, a case of `sheen test`. A stop asked for (by `sheen`'s SIGINT and
//! SIGTERM handlers, or by a library user's own through [`flag`]) lets the unit being
//! written finish, writes nothing more, and fails the job with [`Error::Interrupted`],
//! saying how many units are done. Units are written whole (each file by a rename), so
//! what is on disk is complete, and a sharded job's manifest records it for the rerun.

use crate::{Error, Result};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The signal that asked for the stop (0: none). A signal handler stores its number here
/// (`signal_hook::flag::register_usize` does, as `sheen` registers it).
pub fn flag() -> Arc<AtomicUsize> {
    static FLAG: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicUsize::new(0))).clone()
}

/// Asks running jobs to stop after their current unit, as `signal` would.
pub fn request(signal: i32) {
    flag().store(signal.max(1) as usize, Ordering::SeqCst);
}

/// Clears a stop asked for, so that a later job runs (a library user that handled one).
pub fn clear() {
    flag().store(0, Ordering::SeqCst);
}

/// The signal that asked for a stop, if one did.
pub fn requested() -> Option<i32> {
    match flag().load(Ordering::Relaxed) {
        0 => None,
        s => Some(s as i32),
    }
}

/// `Err(Interrupted)` where a stop was asked for, with `done` of `total` `units` finished.
pub fn check(done: usize, total: usize, units: &'static str) -> Result<()> {
    outcome(requested(), done, total, units)
}

fn outcome(stop: Option<i32>, done: usize, total: usize, units: &'static str) -> Result<()> {
    match stop {
        None => Ok(()),
        Some(signal) => Err(Error::Interrupted {
            signal,
            done,
            total,
            units,
        }),
    }
}

/// The name of a signal number, for messages.
pub fn signal_name(signal: i32) -> String {
    crate::error::signal_name(signal)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_asked_for_fails_the_check_and_says_what_is_done() {
        // The flag itself is the process's; the jobs of other tests would see it set.
        assert!(outcome(None, 0, 3, "frames").is_ok());
        let e = outcome(Some(15), 2, 3, "frames").unwrap_err();
        assert!(matches!(
            e,
            Error::Interrupted {
                signal: 15,
                done: 2,
                total: 3,
                ..
            }
        ));
        assert_eq!(
            e.to_string(),
            "interrupted by SIGTERM: 2 of 3 frames done, each written whole"
        );
        assert_eq!(signal_name(2), "SIGINT");
    }
}
