//! A fixed team of threads for fork–join passes that run back to back, as a DEM step's
//! passes do (three a step, tens of microseconds each, millions of steps).
//!
//! A general work-stealing pool puts an idle worker to sleep after a few dozen
//! `sched_yield`s; on a virtual machine the wake-up that follows (a futex, an inter-processor
//! interrupt, the vCPU rescheduled by the host) costs tens of microseconds, as much as a pass,
//! and whether it happens depends on timing, so the same binary ran a step in 8.4 or 12 µs per
//! thousand grains from one process to the next (dragnet's `data/validation/README.md`,
//! session 21). A [`Team`] is the OpenMP model instead: its helpers wait for the next pass by
//! spinning on one atomic counter (no system call) for [`SPIN_FOR`], then yielding for
//! [`YIELD_FOR`], and only then parking; the calling thread runs share 0 of every pass itself.
//! Each pass gives thread `t` the same share every time (no stealing), which also makes the
//! work a thread does a function of the partition alone.
//!
//! This crate holds the `unsafe` that handing a borrowed closure to threads that outlive the
//! call requires (the closure's lifetime is erased while it is published; [`Team::run`] does
//! not return, nor unwind, before every helper has finished with it), so that the crate that
//! uses it can forbid `unsafe`.

use std::any::Any;
use std::cell::UnsafeCell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a waiting thread spins (a `pause` loop on one cache line, no system call) before
/// it starts to yield: longer than the serial gap between two passes of a step, so that on a
/// dedicated core a helper never leaves the CPU during a run.
pub const SPIN_FOR: Duration = Duration::from_micros(30);

/// How long a waiting thread yields its core (`sched_yield`) after spinning and before a
/// helper parks: where threads outnumber cores (tests running side by side) the thread it
/// waits for gets the core.
pub const YIELD_FOR: Duration = Duration::from_millis(2);

/// A pass as it is published to the helpers: a shared closure over the thread index, with
/// its borrows' lifetime erased (see [`Team::run`]).
type Job<'a> = dyn Fn(usize) + Sync + 'a;

/// What the calling thread and the helpers share.
struct Shared {
    /// Bumped once per pass (and once to stop): a helper runs a pass when it sees a value it
    /// has not run.
    epoch: AtomicU64,
    /// The current pass. Written only by the calling thread, only while no helper reads it
    /// (before the epoch that publishes it, and after every helper has counted itself out of
    /// the previous pass); read by a helper only between seeing the epoch and counting out.
    job: UnsafeCell<*const Job<'static>>,
    /// Helpers that have not finished the current pass.
    pending: AtomicUsize,
    /// Set (before the last epoch bump) when the team is dropped.
    stop: AtomicBool,
    /// The first panic a helper met in the current pass, re-raised by the caller.
    panic: Mutex<Option<Box<dyn Any + Send>>>,
    /// Helpers parked or about to park on `wake`.
    sleepers: AtomicUsize,
    /// The lock of `wake`.
    lock: Mutex<()>,
    /// Where parked helpers wait for the next epoch.
    wake: Condvar,
}

// SAFETY: every field but `job` is Sync; `job` is accessed only under the protocol written on
// it, whose happens-before edges are the Release/Acquire (or SeqCst) accesses of `epoch` and
// `pending`.
unsafe impl Sync for Shared {}
// SAFETY: the raw pointer in `job` points at a `Sync` closure; moving the holder between
// threads moves no closure.
unsafe impl Send for Shared {}

/// A fixed team of `threads` threads: the caller and `threads − 1` helpers, which live until
/// the team is dropped.
pub struct Team {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
    /// Set while a pass runs, so that a nested or concurrent [`Team::run`] fails loudly
    /// instead of corrupting the one published pass.
    busy: AtomicBool,
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Team")
            .field("threads", &self.threads())
            .finish()
    }
}

impl Team {
    /// A team of `threads` threads (at least 1): `threads − 1` helpers are started, named
    /// `team-1`, `team-2`, ….
    ///
    /// # Panics
    /// If `threads` is 0, or a helper cannot be started.
    pub fn new(threads: usize) -> Team {
        assert!(threads >= 1, "a team has at least one thread (the caller)");
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(std::ptr::null::<fn(usize)>() as *const Job<'static>),
            pending: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            panic: Mutex::new(None),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let helpers = (1..threads)
            .map(|t| {
                let shared = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("team-{t}"))
                    .spawn(move || helper(&shared, t))
                    .expect("cannot start a team thread")
            })
            .collect();
        Team {
            shared,
            helpers,
            busy: AtomicBool::new(false),
        }
    }

    /// Threads in the team, the caller included.
    pub fn threads(&self) -> usize {
        self.helpers.len() + 1
    }

    /// Runs `job(t)` once for every thread index `t` in `0..threads()`, `t = 0` on the calling
    /// thread, and returns when all have returned. A panic in any of them is re-raised here
    /// (the first one), after every thread has finished. No allocation.
    ///
    /// # Panics
    /// If a job panics, or if `run` is called again (from the job, or from another thread)
    /// while a pass of this team runs.
    pub fn run<F: Fn(usize) + Sync>(&self, job: F) {
        if self.helpers.is_empty() {
            job(0);
            return;
        }
        assert!(
            !self.busy.swap(true, Ordering::Acquire),
            "Team::run called while a pass of the same team runs"
        );
        let s = &*self.shared;
        let job: &Job<'_> = &job;
        // SAFETY: only the lifetime is erased. The pointer is read by helpers of this pass
        // only, and this function returns (or unwinds) only after `pending` is 0, i.e. after
        // every helper has returned from the closure; the closure outlives this call.
        let erased: *const Job<'static> =
            unsafe { std::mem::transmute::<&Job<'_>, &Job<'static>>(job) };
        // SAFETY: no helper reads `job` now: the previous pass ended with `pending` = 0, and
        // a helper reads it only after seeing the epoch bumped below.
        unsafe { *s.job.get() = erased };
        s.pending.store(self.helpers.len(), Ordering::Relaxed);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        if s.sleepers.load(Ordering::SeqCst) > 0 {
            let _guard = s.lock.lock().unwrap_or_else(PoisonError::into_inner);
            s.wake.notify_all();
        }
        let own = catch_unwind(AssertUnwindSafe(|| job(0)));
        wait_until(|| s.pending.load(Ordering::Acquire) == 0);
        self.busy.store(false, Ordering::Release);
        // Taken whatever happened on this thread, so that no panic is left for the next pass.
        let helper_panic = s
            .panic
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        if let Err(p) = own {
            resume_unwind(p);
        }
        if let Some(p) = helper_panic {
            resume_unwind(p);
        }
    }

    /// Runs `job(k, &mut pieces[k])` for every element, thread `t` taking elements `t`,
    /// `t + threads()`, `t + 2 threads()`, …, in that order (so a slice of one piece per
    /// thread gives each thread its own; a shorter one leaves the last threads idle; a longer
    /// one is dealt out round-robin). Panics as [`Team::run`].
    pub fn each<P: Send, F: Fn(usize, &mut P) + Sync>(&self, pieces: &mut [P], job: F) {
        let len = pieces.len();
        let step = self.threads();
        let base = PieceBase(pieces.as_mut_ptr());
        self.run(|t| {
            let base = &base;
            for k in (t..len).step_by(step) {
                // SAFETY: `k < len`, and thread t alone visits the indices ≡ t mod `step`,
                // so no two threads hold the same element; `pieces` is borrowed mutably for
                // the whole pass.
                let piece = unsafe { &mut *base.0.add(k) };
                job(k, piece);
            }
        });
    }
}

/// The start of [`Team::each`]'s slice, shared with the helpers.
struct PieceBase<P>(*mut P);

// SAFETY: the helpers reach disjoint elements through it (see `Team::each`), and `P: Send`
// lets each element be used from another thread.
unsafe impl<P: Send> Sync for PieceBase<P> {}

impl Drop for Team {
    fn drop(&mut self) {
        if self.helpers.is_empty() {
            return;
        }
        let s = &*self.shared;
        s.stop.store(true, Ordering::SeqCst);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        {
            let _guard = s.lock.lock().unwrap_or_else(PoisonError::into_inner);
            s.wake.notify_all();
        }
        for h in self.helpers.drain(..) {
            // A helper never panics outside a job (jobs are caught), so this only waits.
            let _ = h.join();
        }
    }
}

/// A helper's life: wait for an epoch it has not run, run the pass for index `t`, count out.
fn helper(s: &Shared, t: usize) {
    let mut seen = 0u64;
    loop {
        seen = wait_for_epoch(s, seen);
        if s.stop.load(Ordering::SeqCst) {
            return;
        }
        // SAFETY: the epoch just seen was published after `job` was written (Release/SeqCst
        // bump, SeqCst load), and the caller does not write it again before this helper
        // counts out below.
        let job = unsafe { &**s.job.get() };
        if let Err(p) = catch_unwind(AssertUnwindSafe(|| job(t))) {
            let mut first = s.panic.lock().unwrap_or_else(PoisonError::into_inner);
            first.get_or_insert(p);
        }
        s.pending.fetch_sub(1, Ordering::Release);
    }
}

/// Waits until `epoch` differs from `seen` and returns it: spin, then yield, then park.
fn wait_for_epoch(s: &Shared, seen: u64) -> u64 {
    let changed = || {
        let e = s.epoch.load(Ordering::SeqCst);
        (e != seen).then_some(e)
    };
    if spin_then_yield(|| changed().is_some()) {
        return s.epoch.load(Ordering::SeqCst);
    }
    let mut guard = s.lock.lock().unwrap_or_else(PoisonError::into_inner);
    s.sleepers.fetch_add(1, Ordering::SeqCst);
    loop {
        if let Some(e) = changed() {
            s.sleepers.fetch_sub(1, Ordering::SeqCst);
            return e;
        }
        guard = s.wake.wait(guard).unwrap_or_else(PoisonError::into_inner);
    }
}

/// Spins for [`SPIN_FOR`], then yields for [`YIELD_FOR`], until `done`; whether it came.
fn spin_then_yield(done: impl Fn() -> bool) -> bool {
    let start = Instant::now();
    loop {
        for _ in 0..64 {
            if done() {
                return true;
            }
            std::hint::spin_loop();
        }
        let waited = start.elapsed();
        if waited >= SPIN_FOR + YIELD_FOR {
            return done();
        }
        if waited >= SPIN_FOR {
            std::thread::yield_now();
        }
    }
}

/// The caller's wait for its helpers: spin and yield, then keep yielding (a pass ends when
/// they are done; nothing is gained by parking the one thread that waits).
fn wait_until(done: impl Fn() -> bool) {
    while !spin_then_yield(&done) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn every_thread_index_runs_once_per_pass() {
        for threads in [1, 2, 3, 5] {
            let team = Team::new(threads);
            assert_eq!(team.threads(), threads);
            for _ in 0..1000 {
                let hits: Vec<AtomicUsize> = (0..threads).map(|_| AtomicUsize::new(0)).collect();
                team.run(|t| {
                    hits[t].fetch_add(1, Ordering::Relaxed);
                });
                assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 1));
            }
        }
    }

    #[test]
    fn each_gives_every_piece_to_one_thread_in_round_robin() {
        let team = Team::new(3);
        for len in [0, 1, 2, 3, 7, 64] {
            let mut pieces: Vec<(usize, Option<String>)> = (0..len).map(|k| (k, None)).collect();
            team.each(&mut pieces, |k, p| {
                assert_eq!(k, p.0);
                assert!(p.1.is_none(), "piece {} visited twice", p.0);
                p.1 = Some(format!("{:?}", std::thread::current().name()));
            });
            for (k, name) in &pieces {
                let expected = match k % 3 {
                    0 => format!("{:?}", std::thread::current().name()),
                    t => format!("{:?}", Some(format!("team-{t}").as_str())),
                };
                assert_eq!(name.as_deref(), Some(expected.as_str()), "piece {k}");
            }
        }
    }

    #[test]
    fn a_pass_sees_the_writes_of_the_one_before() {
        let team = Team::new(2);
        let mut data = vec![0u64; 2];
        for round in 1..=10_000u64 {
            team.each(&mut data, |_, x| {
                assert_eq!(*x, round - 1);
                *x = round;
            });
        }
        assert_eq!(data, [10_000, 10_000]);
    }

    #[test]
    fn parked_helpers_wake_for_the_next_pass() {
        let team = Team::new(2);
        let count = AtomicUsize::new(0);
        for _ in 0..3 {
            std::thread::sleep(SPIN_FOR + YIELD_FOR + Duration::from_millis(20));
            team.run(|_| {
                count.fetch_add(1, Ordering::Relaxed);
            });
        }
        assert_eq!(count.load(Ordering::Relaxed), 6);
    }

    #[test]
    fn a_helper_panic_reaches_the_caller_after_the_pass_and_the_team_goes_on() {
        let team = Team::new(2);
        let finished = AtomicUsize::new(0);
        let caught = catch_unwind(AssertUnwindSafe(|| {
            team.run(|t| {
                if t == 1 {
                    panic!("helper fails");
                }
                std::thread::sleep(Duration::from_millis(5));
                finished.fetch_add(1, Ordering::Relaxed);
            })
        }));
        let message = caught.expect_err("the helper's panic is re-raised");
        assert_eq!(message.downcast_ref::<&str>(), Some(&"helper fails"));
        assert_eq!(
            finished.load(Ordering::Relaxed),
            1,
            "the caller's share ran"
        );
        let ran = AtomicUsize::new(0);
        team.run(|_| {
            ran.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(ran.load(Ordering::Relaxed), 2);
    }

    #[test]
    fn a_nested_run_is_refused() {
        let team = Team::new(2);
        let caught = catch_unwind(AssertUnwindSafe(|| {
            team.run(|t| {
                if t == 0 {
                    team.run(|_| {});
                }
            })
        }));
        assert!(caught.is_err());
    }
}
