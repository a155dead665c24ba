//! The cancellation of a computation: work ends with its request.
//!
//! A [`Cancel`] is shared by whoever waits for a computation and the computation itself,
//! which looks at it at its natural steps (a fit's evaluation, an uncertainty sample, a sweep
//! point, a locus point, a batch item) and gives up once it is cancelled. The engine cancels
//! it when the future awaiting the work is dropped ([`CancelOnDrop`]): the request timed out,
//! or the client went away. A computation may also carry a deadline, which it treats as its
//! own (a fit answers its best point when it passes). `head-impact batch` never cancels.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// A computation's cancellation flag and optional deadline; clones share the flag.
#[derive(Debug, Clone, Default)]
pub struct Cancel {
    flag: Arc<AtomicBool>,
    deadline: Option<Instant>,
}

impl Cancel {
    /// A token that nothing has cancelled yet, without a deadline.
    pub fn new() -> Self {
        Self::default()
    }

    /// This token with the deadline `at`.
    #[must_use]
    pub fn with_deadline(self, at: Instant) -> Self {
        Self {
            deadline: Some(at),
            ..self
        }
    }

    /// Cancels the computation (and every clone of this token).
    pub fn cancel(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    /// Whether the computation is cancelled: nobody waits for its answer any more.
    pub fn is_cancelled(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// Whether the deadline, if there is one, has passed.
    pub fn deadline_passed(&self) -> bool {
        self.deadline.is_some_and(|at| Instant::now() >= at)
    }

    /// The deadline, if there is one.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// A guard that cancels this token when it is dropped.
    pub fn on_drop(&self) -> CancelOnDrop {
        CancelOnDrop(self.clone())
    }
}

/// Cancels its token when dropped: held by the future that awaits the work, it cancels the
/// work when that future is dropped unfinished (once the work is done, it changes nothing).
#[derive(Debug)]
pub struct CancelOnDrop(Cancel);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_clone_sees_the_cancel_and_a_guard_cancels_when_dropped() {
        let cancel = Cancel::new();
        let seen = cancel.clone();
        assert!(!seen.is_cancelled());
        drop(cancel.on_drop());
        assert!(seen.is_cancelled());
        assert!(!seen.deadline_passed(), "no deadline: never passed");
    }

    #[test]
    fn the_deadline_passes_without_cancelling() {
        let now = Instant::now();
        let late = Cancel::new().with_deadline(now + Duration::from_secs(3600));
        assert!(!late.deadline_passed());
        let passed = Cancel::new().with_deadline(now);
        assert!(passed.deadline_passed());
        assert!(!passed.is_cancelled());
    }
}
