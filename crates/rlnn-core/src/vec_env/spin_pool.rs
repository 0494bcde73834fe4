//! Threads that wait for a `VecEnv`'s next call by spinning for a moment before they sleep.
//!
//! A `VecEnv` step is short and the next one follows soon after, as soon as the caller has read
//! the results. A parked thread (rayon parks its idle workers) can take as long as a whole step
//! to wake, and then finds most chunks already stepped by the caller. These threads spin for
//! [`SPIN`] after each job, so a loop's next call finds them awake, and then sleep, so an idle
//! `VecEnv` costs nothing. The comparison with rayon's pool is in docs/BENCHMARKS.md.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// How long an idle thread spins for the next job before it sleeps.
const SPIN: Duration = Duration::from_micros(100);

type Job = Box<dyn FnOnce() + Send>;

struct Slot {
    job: Option<Job>,
    asleep: bool,
}

struct Worker {
    slot: Mutex<Slot>,
    /// Set with a job in the slot; what the spinning thread watches.
    pending: AtomicBool,
    wake: Condvar,
}

/// A fixed set of worker threads, each taking one job at a time.
pub(super) struct SpinPool {
    workers: Vec<Arc<Worker>>,
}

impl SpinPool {
    /// The process's pool: one thread fewer than rayon's global pool has (which follows
    /// `RAYON_NUM_THREADS`, else the core count), as the caller steps worlds too. None on one
    /// core or if the threads cannot be started.
    pub(super) fn global() -> Option<&'static SpinPool> {
        static POOL: OnceLock<Option<SpinPool>> = OnceLock::new();
        POOL.get_or_init(|| SpinPool::new(rayon::current_num_threads().saturating_sub(1)))
            .as_ref()
    }

    fn new(threads: usize) -> Option<SpinPool> {
        if threads == 0 {
            return None;
        }
        let mut workers = Vec::with_capacity(threads);
        for i in 0..threads {
            let worker = Arc::new(Worker {
                slot: Mutex::new(Slot {
                    job: None,
                    asleep: false,
                }),
                pending: AtomicBool::new(false),
                wake: Condvar::new(),
            });
            let own = Arc::clone(&worker);
            std::thread::Builder::new()
                .name(format!("rlnn-vecenv-{i}"))
                .spawn(move || serve(&own))
                .ok()?;
            workers.push(worker);
        }
        Some(SpinPool { workers })
    }

    /// Number of threads.
    pub(super) fn threads(&self) -> usize {
        self.workers.len()
    }

    /// Give thread `k` its next job. A job it has not started yet is replaced: callers submit
    /// only once that job's work is done (a `VecEnv` call returns when every chunk is stepped).
    pub(super) fn submit(&self, k: usize, job: impl FnOnce() + Send + 'static) {
        let worker = &self.workers[k];
        let mut slot = worker.slot.lock().unwrap_or_else(|p| p.into_inner());
        slot.job = Some(Box::new(job));
        worker.pending.store(true, Ordering::Release);
        if slot.asleep {
            worker.wake.notify_one();
        }
    }
}

/// A worker's life: take a job, run it, spin for the next, sleep when none comes.
fn serve(worker: &Worker) {
    loop {
        let started = Instant::now();
        let mut spins: u32 = 0;
        while !worker.pending.load(Ordering::Acquire) {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(64) && started.elapsed() > SPIN {
                let mut slot = worker.slot.lock().unwrap_or_else(|p| p.into_inner());
                while slot.job.is_none() {
                    slot.asleep = true;
                    slot = worker.wake.wait(slot).unwrap_or_else(|p| p.into_inner());
                }
                slot.asleep = false;
                break;
            }
            std::hint::spin_loop();
        }
        let job = {
            let mut slot = worker.slot.lock().unwrap_or_else(|p| p.into_inner());
            worker.pending.store(false, Ordering::Release);
            slot.job.take()
        };
        if let Some(job) = job {
            // The jobs catch their own panics; this keeps the thread alive if one did not.
            let _ = catch_unwind(AssertUnwindSafe(job));
        }
    }
}
