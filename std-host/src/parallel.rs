//! The host's [`Executor`]: a step's per-node, per-bond and per-contact stages split over a
//! fixed pool of rayon threads.
//!
//! Each stage's slice is cut into one contiguous chunk per thread (small slices stay on the
//! calling thread, where a hand-off would cost more than the work). The core combines the
//! per-item results in index order afterwards, so a run gives the same bits on any number of
//! threads (`tests/tests/determinism.rs` checks 1 against 2).

use anyhow::{Context, Result};
use rayon::prelude::*;
use ringnet_core::Executor;

/// Slices shorter than this run on the calling thread.
const MIN_PARALLEL_ITEMS: usize = 128;

/// Runs step stages on the calling thread (1 thread) or on a rayon pool.
pub enum Pool {
    /// Everything on the calling thread.
    Serial,
    /// A dedicated pool.
    Threads(rayon::ThreadPool),
}

impl Pool {
    /// A pool of `threads` threads (0 or 1: serial).
    pub fn new(threads: usize) -> Result<Pool> {
        if threads <= 1 {
            return Ok(Pool::Serial);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("ringnet-step-{i}"))
            .build()
            .context("cannot start the step threads")?;
        Ok(Pool::Threads(pool))
    }

    /// Number of threads a stage may use.
    pub fn threads(&self) -> usize {
        match self {
            Pool::Serial => 1,
            Pool::Threads(p) => p.current_num_threads(),
        }
    }
}

impl Executor for Pool {
    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync)) {
        match self {
            Pool::Threads(pool) if items.len() >= MIN_PARALLEL_ITEMS => {
                let chunk = items.len().div_ceil(pool.current_num_threads());
                pool.install(|| {
                    items
                        .par_chunks_mut(chunk)
                        .for_each(|c| c.iter_mut().for_each(f))
                });
            }
            _ => items.iter_mut().for_each(f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_once() {
        for threads in [1, 2, 3] {
            let pool = Pool::new(threads).unwrap();
            for n in [0usize, 5, 127, 128, 1001] {
                let mut v: Vec<u64> = (0..n as u64).collect();
                pool.for_each(&mut v, &|x| *x = *x * 2 + 1);
                assert!(v.iter().enumerate().all(|(i, &x)| x == 2 * i as u64 + 1));
            }
        }
    }
}
