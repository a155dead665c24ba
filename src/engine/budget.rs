//! The memory budget of answers (`server.answer_memory_bytes`): every answer being built or
//! queued for a client holds a [`Reservation`] of the bytes it may take, weighed before it is
//! computed ([`crate::contract::answer::answer_bytes_bound`]), until it is written out.
//!
//! A request that finds the budget spent waits for room (within its timeout) instead of
//! growing the process: many clients asking for large answers at once are served one after
//! the other, in bounded memory. A stream's lines are reserved in two budgets, the server's
//! and the stream's own window ([`Budget::window`]), so that one client that does not read
//! can hold no more than its window.

use std::sync::Arc;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// Bytes are counted in units of this many: a semaphore holds at most `u32::MAX` permits a
/// call, which in KiB is 4 TiB.
const UNIT: usize = 1024;

/// A budget of bytes shared by the requests that reserve from it.
#[derive(Debug, Clone)]
pub struct Budget {
    units: Arc<Semaphore>,
    capacity: u32,
}

/// An answer built whole and the bytes it holds in the budget until it has been sent.
#[derive(Debug)]
pub struct HeldAnswer {
    /// The answer's body.
    pub body: bytes::Bytes,
    /// Given back when the answer is dropped (once written to the client).
    pub held: Reservation,
}

/// Bytes reserved from one or two budgets, given back when dropped.
#[derive(Debug, Default)]
pub struct Reservation {
    _permits: Vec<OwnedSemaphorePermit>,
}

impl Budget {
    /// A budget of `bytes` (at least one unit).
    pub fn new(bytes: usize) -> Self {
        let capacity = u32::try_from(bytes.div_ceil(UNIT).max(1)).unwrap_or(u32::MAX);
        Self {
            units: Arc::new(Semaphore::new(capacity as usize)),
            capacity,
        }
    }

    /// A stream's own window of `bytes`, reserved in it and in `self` together.
    pub fn window(&self, bytes: usize) -> Window {
        Window {
            shared: self.clone(),
            own: Budget::new(bytes),
        }
    }

    /// The units of `bytes`, at most the whole budget (an answer larger than the budget waits
    /// until it has the budget to itself).
    fn units_of(&self, bytes: usize) -> u32 {
        u32::try_from(bytes.div_ceil(UNIT).max(1))
            .unwrap_or(u32::MAX)
            .min(self.capacity)
    }

    /// Waits until `bytes` are free and reserves them.
    pub async fn reserve(&self, bytes: usize) -> Reservation {
        Reservation {
            _permits: vec![self.permit(bytes).await],
        }
    }

    async fn permit(&self, bytes: usize) -> OwnedSemaphorePermit {
        self.units
            .clone()
            .acquire_many_owned(self.units_of(bytes))
            .await
            .expect("a budget's semaphore is never closed")
    }

    /// Bytes free now.
    #[cfg(test)]
    fn free_bytes(&self) -> usize {
        self.units.available_permits() * UNIT
    }

    /// The whole budget (bytes).
    pub fn capacity_bytes(&self) -> usize {
        self.capacity as usize * UNIT
    }
}

/// A stream's window: what its lines hold, in its own budget and the server's.
#[derive(Debug, Clone)]
pub struct Window {
    shared: Budget,
    own: Budget,
}

impl Window {
    /// The window's own size (bytes).
    pub fn capacity_bytes(&self) -> usize {
        self.own.capacity_bytes()
    }

    /// Waits until `bytes` are free in the window, then in the server's budget, and reserves
    /// them in both.
    pub async fn reserve(&self, bytes: usize) -> Reservation {
        let own = self.own.permit(bytes).await;
        let shared = self.shared.permit(bytes).await;
        Reservation {
            _permits: vec![own, shared],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use futures_util::FutureExt;

    #[test]
    fn a_reservation_waits_for_room_and_gives_it_back_when_dropped() {
        let budget = Budget::new(10 * UNIT);
        let first = budget.reserve(6 * UNIT).now_or_never().unwrap();
        assert_eq!(budget.free_bytes(), 4 * UNIT);
        assert!(budget.reserve(5 * UNIT).now_or_never().is_none());
        drop(first);
        assert!(budget.reserve(5 * UNIT).now_or_never().is_some());
        assert_eq!(budget.free_bytes(), 10 * UNIT);
    }

    #[test]
    fn an_answer_larger_than_the_budget_takes_the_whole_budget() {
        let budget = Budget::new(4 * UNIT);
        let all = budget.reserve(100 * UNIT).now_or_never().unwrap();
        assert_eq!(budget.free_bytes(), 0);
        drop(all);
        assert_eq!(budget.free_bytes(), budget.capacity_bytes());
    }

    #[test]
    fn a_window_holds_its_bytes_in_both_budgets() {
        let server = Budget::new(100 * UNIT);
        let window = server.window(8 * UNIT);
        let line = window.reserve(5 * UNIT).now_or_never().unwrap();
        assert_eq!(server.free_bytes(), 95 * UNIT);
        // The window is full before the server's budget is.
        assert!(window.reserve(5 * UNIT).now_or_never().is_none());
        drop(line);
        assert_eq!(server.free_bytes(), 100 * UNIT);
        assert!(window.reserve(5 * UNIT).now_or_never().is_some());
    }
}
