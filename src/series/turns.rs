//! The order in which series that share one pool queue their fills.
//!
//! The pool runs queued fills first in, first out. Series started together
//! would race to queue theirs, and a sweep's order (the interrupted series
//! first, then `--start-first`, then the slowest) would hold for the
//! series but not for their fills. With [`Turns`], the series at position
//! `p` queues its fills only once every earlier position has queued its own
//! or given up its turn.

use std::collections::BTreeSet;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};

/// The positions of a queue of series, handed out in order.
#[derive(Debug, Default)]
pub struct Turns {
    state: Mutex<State>,
    moved: Condvar,
}

#[derive(Debug, Default)]
struct State {
    /// Every position below it has passed.
    next: usize,
    /// Positions at or above `next` that have passed out of order.
    ahead: BTreeSet<usize>,
}

impl Turns {
    /// The turn of the series at `position`.
    pub fn turn(self: &Arc<Self>, position: usize) -> Turn {
        Turn {
            turns: Arc::clone(self),
            position,
        }
    }

    /// The state, even after a panic elsewhere: no section that holds it
    /// can leave it half changed, and a turn passes while unwinding.
    fn state(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn wait_for(&self, position: usize) {
        let mut state = self.state();
        while state.next < position {
            state = self
                .moved
                .wait(state)
                .unwrap_or_else(PoisonError::into_inner);
        }
    }

    fn pass(&self, position: usize) {
        let mut guard = self.state();
        let state = &mut *guard;
        if position < state.next {
            return;
        }
        state.ahead.insert(position);
        while state.ahead.remove(&state.next) {
            state.next += 1;
        }
        self.moved.notify_all();
    }
}

/// One series' place in [`Turns`]. It passes once the series' fills are
/// queued (the end of [`Turn::wait`]'s guard), or when dropped: a series
/// that never queues (finished, locked, failed, interrupted) holds up no
/// other.
#[derive(Debug)]
pub struct Turn {
    turns: Arc<Turns>,
    position: usize,
}

impl Turn {
    /// Wait for every earlier position; the next goes once the guard ends.
    pub fn wait(&self) -> InTurn<'_> {
        self.turns.wait_for(self.position);
        InTurn(self)
    }
}

impl Drop for Turn {
    fn drop(&mut self) {
        self.turns.pass(self.position);
    }
}

/// A series queueing its fills in its turn; the next position goes when
/// it ends.
#[derive(Debug)]
pub struct InTurn<'a>(&'a Turn);

impl Drop for InTurn<'_> {
    fn drop(&mut self) {
        self.0.turns.pass(self.0.position);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions taken in reverse order of their threads' start still
    /// queue in position order, and one dropped out of order (a series
    /// that never queues) holds up none after it.
    #[test]
    fn positions_queue_in_order_whatever_order_they_arrive_in() {
        let turns = Arc::new(Turns::default());
        let order = Mutex::new(vec![]);
        std::thread::scope(|s| {
            for p in (0..6).rev() {
                let turn = turns.turn(p);
                let order = &order;
                s.spawn(move || {
                    if p == 3 {
                        drop(turn);
                    } else {
                        let _in_turn = turn.wait();
                        order.lock().unwrap().push(p);
                    }
                });
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        });
        assert_eq!(order.into_inner().unwrap(), [0, 1, 2, 4, 5]);
    }
}
