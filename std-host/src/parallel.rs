//! The host's [`Executor`]: a step's per-node, per-bond and per-contact stages split over a
//! fixed team of threads.
//!
//! A step takes tens of microseconds and has four such stages, so handing work to threads
//! must cost far less than that: the team's threads stay awake between stages, spinning on a
//! shared word (then yielding, then napping once the run has been idle for a while), and each
//! stage is cut into one contiguous chunk per thread. Chunks are *claimed*, not assigned: the
//! calling thread and every awake team thread take the next unclaimed chunk until none is
//! left, so a team thread that is napping (after a long serial phase such as a neighbour-list
//! rebuild) costs its chunk's time on another thread instead of its nap. Small slices stay
//! on the calling thread.
//!
//! The core combines the per-item results in index order afterwards, so a run gives the same
//! bits on any number of threads (`tests/tests/threads.rs` checks 1, 2 and 3).

use anyhow::{bail, Context, Result};
use ringnet_core::{Executor, Reduce, Serial};
use std::cell::UnsafeCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::sync::Mutex;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Most threads a team can have (the per-thread results of a stage live on the stack).
pub const MAX_THREADS: usize = 64;
/// Slices shorter than this run on the calling thread.
const MIN_PARALLEL_ITEMS: usize = 128;
/// A waiting team thread spins this long, then yields for as long again, then naps.
const SPIN: Duration = Duration::from_micros(200);
/// Nap length of an idle team thread.
const NAP: Duration = Duration::from_micros(500);

/// Runs step stages on the calling thread alone, or on a team of threads.
pub enum Pool {
    /// Everything on the calling thread.
    Serial,
    /// The calling thread and `threads − 1` team threads.
    Threads(Team),
}

impl Pool {
    /// A pool of `threads` threads, the calling one included (0 or 1: serial).
    pub fn new(threads: usize) -> Result<Pool> {
        if threads <= 1 {
            return Ok(Pool::Serial);
        }
        if threads > MAX_THREADS {
            bail!("--threads {threads}: at most {MAX_THREADS} threads can share a step; use fewer");
        }
        Ok(Pool::Threads(Team::new(threads)?))
    }

    /// Number of threads a stage may use.
    pub fn threads(&self) -> usize {
        match self {
            Pool::Serial => 1,
            Pool::Threads(t) => t.workers.len() + 1,
        }
    }
}

impl Executor for Pool {
    fn threads(&self) -> usize {
        Pool::threads(self)
    }

    fn for_each<T: Send>(&self, items: &mut [T], f: &(dyn Fn(&mut T) + Sync)) {
        self.reduce::<T, ()>(items, &|item, _| f(item));
    }

    fn reduce<T: Send, R: Reduce>(
        &self,
        items: &mut [T],
        f: &(dyn Fn(&mut T, &mut R) + Sync),
    ) -> R {
        match self {
            // The core hands in one block per thread; other callers' long slices are cut.
            Pool::Threads(team)
                if items.len() >= 2
                    && (items.len() <= team.workers.len() + 1
                        || items.len() >= MIN_PARALLEL_ITEMS) =>
            {
                team.reduce(items, f)
            }
            _ => Serial.reduce(items, f),
        }
    }
}

/// The job of one stage as the team threads see it: run chunk `k` (1 ≤ k < threads).
type Chunk<'a> = dyn Fn(usize) + Sync + 'a;

/// What the calling thread and the team threads share.
struct Shared {
    /// The current job's epoch (high bits) and its next unclaimed chunk (low
    /// [`CHUNK_BITS`]): bumped to a new epoch by the calling thread to publish a job, and
    /// advanced by one by whoever claims a chunk.
    state: AtomicU64,
    /// Chunks of the current job that have finished.
    finished: AtomicUsize,
    /// A team thread's chunk panicked.
    panicked: AtomicBool,
    /// Ends the team threads.
    stop: AtomicBool,
    /// The current job, valid from the `state` store that publishes its epoch until every
    /// chunk of it has finished.
    job: UnsafeCell<Option<*const Chunk<'static>>>,
}

/// Bits of [`Shared::state`] that count claimed chunks.
const CHUNK_BITS: u32 = 16;

impl Shared {
    /// Claims the next chunk of the job of `epoch`, if it is still the current one and has
    /// one left (`chunks` in all).
    fn claim(&self, epoch: u64, chunks: usize) -> Option<usize> {
        let mut s = self.state.load(Ordering::Acquire);
        loop {
            let next = (s & ((1 << CHUNK_BITS) - 1)) as usize;
            if s >> CHUNK_BITS != epoch || next >= chunks {
                return None;
            }
            match self
                .state
                .compare_exchange_weak(s, s + 1, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => return Some(next),
                Err(now) => s = now,
            }
        }
    }
}

// SAFETY: `job` is written only by the calling thread in `Team::run`, strictly before the
// `state` store (Release) that publishes its epoch and strictly after every chunk of the
// previous job has finished (`finished`, Acquire). A team thread reads it only after it has
// claimed a chunk of the current epoch (compare-exchange, Acquire), and the epoch cannot
// move on before that chunk finishes (Release). A thread that claims nothing never reads
// it. So no read overlaps a write, and all other fields are atomics.
unsafe impl Sync for Shared {}
// SAFETY: the raw pointer inside is only dereferenced under the protocol above; moving the
// `Shared` (inside its `Arc`) to another thread moves no borrowed data.
unsafe impl Send for Shared {}

/// The calling thread plus team threads that wait, awake, for the next stage.
pub struct Team {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl Team {
    fn new(threads: usize) -> Result<Team> {
        let shared = Arc::new(Shared {
            state: AtomicU64::new(0),
            finished: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            job: UnsafeCell::new(None),
        });
        let mut workers = Vec::new();
        for k in 1..threads {
            let sh = Arc::clone(&shared);
            let handle = std::thread::Builder::new()
                .name(format!("ringnet-step-{k}"))
                .spawn(move || team_thread(&sh, threads))
                .context("cannot start the step threads")?;
            workers.push(handle);
        }
        Ok(Team { shared, workers })
    }

    /// Runs `f` over `items` cut into one contiguous chunk per thread, each chunk with its
    /// own accumulator, and merges the accumulators in chunk order.
    fn reduce<T: Send, R: Reduce>(
        &self,
        items: &mut [T],
        f: &(dyn Fn(&mut T, &mut R) + Sync),
    ) -> R {
        let threads = self.workers.len() + 1;
        let len = items.len();
        let chunk = len.div_ceil(threads);
        let base = SendPtr(items.as_mut_ptr());
        let results: [Mutex<Option<R>>; MAX_THREADS] = std::array::from_fn(|_| Mutex::new(None));
        let run = |k: usize| {
            let start = (k * chunk).min(len);
            let end = ((k + 1) * chunk).min(len);
            // SAFETY: chunks [k·chunk, (k+1)·chunk) ∩ [0, len) of different k are disjoint
            // and inside `items`, which `reduce` borrows mutably until every chunk has run
            // (it waits for all team threads below); `T: Send` lets another thread have the
            // `&mut T`s of its chunk.
            let part =
                unsafe { std::slice::from_raw_parts_mut(base.get().add(start), end - start) };
            let mut acc = R::default();
            part.iter_mut().for_each(|item| f(item, &mut acc));
            *results[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(acc);
        };
        self.run(&run);
        let mut total = R::default();
        for slot in results.into_iter().take(threads) {
            if let Some(acc) = slot.into_inner().unwrap_or_else(|e| e.into_inner()) {
                total.merge(acc);
            }
        }
        total
    }

    /// Runs `job(k)` for every chunk k < threads, each on whichever thread claims it first
    /// (the calling thread claims too), and waits until all have finished.
    fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let job: &Chunk<'_> = job;
        let sh = &*self.shared;
        let chunks = self.workers.len() + 1;
        sh.finished.store(0, Ordering::Relaxed);
        // SAFETY: erases the lifetime of `job`; team threads use it only for chunks they
        // claimed, and this function does not return (so `job` and what it borrows stay
        // alive) before every chunk has finished. See `Shared`'s Sync comment for why the
        // write is not concurrent with any read.
        unsafe {
            *sh.job.get() = Some(
                std::mem::transmute::<*const Chunk<'_>, *const Chunk<'static>>(job as *const _),
            );
        }
        let epoch = (sh.state.load(Ordering::Relaxed) >> CHUNK_BITS) + 1;
        sh.state.store(epoch << CHUNK_BITS, Ordering::Release);
        let mut mine = Ok(());
        while let Some(k) = sh.claim(epoch, chunks) {
            if mine.is_ok() {
                mine = catch_unwind(AssertUnwindSafe(|| job(k)));
            }
            sh.finished.fetch_add(1, Ordering::Release);
        }
        let mut wait = Waiter::new();
        while sh.finished.load(Ordering::Acquire) < chunks {
            wait.pause();
        }
        if let Err(p) = mine {
            std::panic::resume_unwind(p);
        }
        if sh.panicked.swap(false, Ordering::Relaxed) {
            panic!("a step thread panicked");
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        self.shared
            .state
            .fetch_add(1 << CHUNK_BITS, Ordering::Release);
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// A raw pointer that may cross threads (the chunks it points into are disjoint).
struct SendPtr<T>(*mut T);
impl<T> Clone for SendPtr<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for SendPtr<T> {}
impl<T> SendPtr<T> {
    /// The pointer (a method, so that closures capture the whole `SendPtr`).
    fn get(self) -> *mut T {
        self.0
    }
}
// SAFETY: only used to form disjoint `&mut [T]` chunks for `T: Send` (see `Team::reduce`).
unsafe impl<T: Send> Send for SendPtr<T> {}
// SAFETY: as above; sharing the pointer value itself is harmless.
unsafe impl<T: Send> Sync for SendPtr<T> {}

/// Spin, then yield, then nap: the wait of a thread that expects work within microseconds
/// while a run steps, and none once it has stopped.
struct Waiter {
    since: Option<Instant>,
    spins: u32,
}

/// Pauses a waiter spins before it first reads the clock (a stage's wait is usually
/// shorter; reading the clock on every pause would slow the spin).
const SPINS_BEFORE_CLOCK: u32 = 2048;

impl Waiter {
    fn new() -> Self {
        Waiter {
            since: None,
            spins: 0,
        }
    }
    fn pause(&mut self) {
        if self.spins < SPINS_BEFORE_CLOCK {
            self.spins += 1;
            std::hint::spin_loop();
            return;
        }
        let waited = self.since.get_or_insert_with(Instant::now).elapsed();
        if waited < SPIN {
            std::hint::spin_loop();
        } else if waited < 2 * SPIN {
            std::thread::yield_now();
        } else {
            std::thread::sleep(NAP);
        }
    }
}

fn team_thread(sh: &Shared, chunks: usize) {
    let mut seen = 0u64;
    loop {
        let mut wait = Waiter::new();
        let epoch = loop {
            let e = sh.state.load(Ordering::Acquire) >> CHUNK_BITS;
            if e != seen {
                break e;
            }
            wait.pause();
        };
        seen = epoch;
        if sh.stop.load(Ordering::Acquire) {
            return;
        }
        while let Some(k) = sh.claim(epoch, chunks) {
            // SAFETY: this thread claimed chunk k of the current epoch, so `job` holds the
            // current job (see `Shared`), which stays alive until the chunk has finished.
            if let Some(job) = unsafe { *sh.job.get() } {
                // SAFETY: as above.
                let job = unsafe { &*job };
                if catch_unwind(AssertUnwindSafe(|| job(k))).is_err() {
                    sh.panicked.store(true, Ordering::Relaxed);
                }
            }
            sh.finished.fetch_add(1, Ordering::Release);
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
            assert_eq!(pool.threads(), threads);
            for n in [0usize, 5, 127, 128, 1001, 1002, 1003] {
                for _ in 0..50 {
                    let mut v: Vec<u64> = (0..n as u64).collect();
                    pool.for_each(&mut v, &|x| *x = *x * 2 + 1);
                    assert!(v.iter().enumerate().all(|(i, &x)| x == 2 * i as u64 + 1));
                }
            }
        }
    }

    /// Counts items and remembers the largest; merged exactly.
    #[derive(Default)]
    struct Tally {
        count: u64,
        max: u64,
    }
    impl Reduce for Tally {
        fn merge(&mut self, o: Self) {
            self.count += o.count;
            self.max = self.max.max(o.max);
        }
    }

    #[test]
    fn reduce_merges_every_part() {
        for threads in [1, 2, 3] {
            let pool = Pool::new(threads).unwrap();
            for n in [0usize, 5, 127, 128, 1000, 1001] {
                let mut v: Vec<u64> = (0..n as u64).collect();
                let t: Tally = pool.reduce(&mut v, &|x, t: &mut Tally| {
                    *x += 1;
                    t.count += 1;
                    t.max = t.max.max(*x);
                });
                assert_eq!(
                    (t.count, t.max),
                    (n as u64, n as u64),
                    "{threads} threads, {n}"
                );
                assert!(v.iter().enumerate().all(|(i, &x)| x == i as u64 + 1));
            }
        }
    }

    #[test]
    fn a_panicking_item_panics_the_caller() {
        let pool = Pool::new(2).unwrap();
        let mut v: Vec<u32> = (0..1000).collect();
        let r = catch_unwind(AssertUnwindSafe(|| {
            pool.for_each(&mut v, &|x| assert!(*x != 999, "item 999"))
        }));
        assert!(r.is_err());
        // The team still works afterwards.
        pool.for_each(&mut v, &|x| *x += 1);
        assert_eq!(v[999], 1000);
    }
}
