//! A second core for frames with much work: dense grids and crops of many ROIs are shared by
//! a helper thread and the caller, each taking the next ROI until none is left.
//!
//! Each ROI's output depends only on its own inputs (an encoder holds scratch, never state),
//! so the split changes nothing in the bytes, only who writes them. The helper is one thread
//! started once and handed each frame through a one-task slot, so a frame allocates nothing;
//! small frames (whose hand-over would cost more than it saves) stay on the caller's thread.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

/// Frames whose split part writes fewer bytes than this stay on one core (a hand-over and the
/// helper's wake-up cost some tens of microseconds).
pub const SPLIT_MIN_BYTES: usize = 256 * 1024;

/// A closure on the caller's stack, its lifetime erased (see [`SecondCore::join`]).
struct Task(*mut (dyn FnMut() + Send + 'static));

// SAFETY: the closure is `Send`; the pointer is only dereferenced by the helper while the
// caller waits in `join`, which keeps the closure alive and unaliased.
unsafe impl Send for Task {}

/// What the caller and the helper hand each other, under one lock. A mutex and a condition
/// variable, not channels: std's channels allocate the first time a thread blocks on one,
/// which could fall in any frame, and frames allocate nothing.
#[derive(Default)]
struct Slot {
    task: Option<Task>,
    /// The last task's outcome: `true` finished, `false` panicked.
    done: Option<bool>,
    closed: bool,
}

#[derive(Default)]
struct Shared {
    slot: Mutex<Slot>,
    changed: Condvar,
}

impl Shared {
    /// The slot, whether or not a thread panicked while holding it (none runs a task under
    /// the lock, so the slot is always consistent).
    fn lock(&self) -> MutexGuard<'_, Slot> {
        self.slot.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits until `ready` holds for the slot.
    fn wait_for(&self, ready: impl Fn(&Slot) -> bool) -> MutexGuard<'_, Slot> {
        let mut slot = self.lock();
        while !ready(&slot) {
            slot = self.changed.wait(slot).unwrap_or_else(|e| e.into_inner());
        }
        slot
    }
}

/// The helper thread: a task in, its outcome out.
pub struct SecondCore {
    shared: Arc<Shared>,
    /// Not `Sync`: the slot holds one task, so two threads must not `join` at once.
    _one_caller: std::marker::PhantomData<std::cell::Cell<()>>,
}

impl std::fmt::Debug for SecondCore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SecondCore")
    }
}

impl Drop for SecondCore {
    fn drop(&mut self) {
        self.shared.lock().closed = true;
        self.shared.changed.notify_all();
    }
}

impl SecondCore {
    /// The helper, when this machine has a second core and a thread can be started.
    pub fn start() -> Option<Self> {
        let cores = std::thread::available_parallelism().map_or(1, usize::from);
        if cores < 2 {
            return None;
        }
        let shared = Arc::new(Shared::default());
        let theirs = Arc::clone(&shared);
        std::thread::Builder::new()
            .name("kpe-encode-2".into())
            .spawn(move || serve(&theirs))
            .ok()?;
        Some(Self {
            shared,
            _one_caller: std::marker::PhantomData,
        })
    }

    /// Runs `a` on the helper and `b` here, and returns once both are done: false if `a`
    /// panicked (a bug; its part of the output is then incomplete).
    pub fn join<A: FnMut() + Send, B: FnOnce()>(&self, mut a: A, b: B) -> bool {
        let short: *mut (dyn FnMut() + Send + '_) = &mut a;
        // SAFETY: only the lifetime is erased; `Wait` below blocks (even if `b` panics) until
        // the helper has finished with `a`, so `a` outlives every use of the pointer.
        let long: *mut (dyn FnMut() + Send + 'static) = unsafe { std::mem::transmute(short) };
        {
            let mut slot = self.shared.lock();
            slot.done = None;
            slot.task = Some(Task(long));
        }
        self.shared.changed.notify_all();
        // Waits for the helper on every way out, a panic in `b` included.
        struct Wait<'a>(Option<&'a Shared>);
        impl Wait<'_> {
            fn outcome(&mut self) -> bool {
                let Some(shared) = self.0.take() else {
                    return false;
                };
                shared
                    .wait_for(|s| s.done.is_some())
                    .done
                    .take()
                    .unwrap_or(false)
            }
        }
        impl Drop for Wait<'_> {
            fn drop(&mut self) {
                self.outcome();
            }
        }
        let mut wait = Wait(Some(&self.shared));
        b();
        wait.outcome()
    }
}

/// The helper's loop: each task run to its end (a panic caught and reported), until closed.
fn serve(shared: &Shared) {
    loop {
        let task = {
            let mut slot = shared.wait_for(|s| s.task.is_some() || s.closed);
            match slot.task.take() {
                Some(t) => t,
                None => return, // closed
            }
        };
        // SAFETY: `join` waits until `done` is set below, so the closure is alive and ours.
        let ok = catch_unwind(AssertUnwindSafe(|| unsafe { (*task.0)() })).is_ok();
        shared.lock().done = Some(ok);
        shared.changed.notify_all();
    }
}

/// A half of a split frame panicked (a bug; its part of the output is incomplete).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HalfPanicked;

/// Runs `work(scratch, items, out)` over a frame's ROIs (`per` outputs each): shared with
/// `core` when it is given and the frame's second half writes at least [`SPLIT_MIN_BYTES`],
/// otherwise all here. Shared, both threads take one ROI at a time from the frame until none
/// is left, so a helper slowed by a busy machine costs the frame at most the ROI it is on
/// (fixed halves made the caller wait for the whole slower half). Each thread folds its
/// results with `fold`, starting from `work` on no ROIs, and the two are folded into the one
/// returned. Which thread encodes an ROI changes nothing in its bytes.
pub fn split_rois<T, O, S, R>(
    core: Option<&SecondCore>,
    items: &[T],
    out: &mut [O],
    per: usize,
    (s0, s1): (&mut S, &mut S),
    work: impl Fn(&mut S, &[T], &mut [O]) -> R + Sync,
    fold: impl Fn(R, R) -> R + Sync,
) -> Result<R, HalfPanicked>
where
    T: Sync,
    O: Send,
    S: Send,
    R: Send,
{
    let half = items.len() / 2;
    let second_bytes = (items.len() - half) * per * std::mem::size_of::<O>();
    let fits = items.len().checked_mul(per).is_some_and(|n| n <= out.len());
    let Some(core) = core.filter(|_| second_bytes >= SPLIT_MIN_BYTES && fits && per > 0) else {
        return Ok(work(s0, items, out));
    };
    // Locked only to take the next ROI and its output, never while one is encoded.
    let next = std::sync::Mutex::new(items.iter().zip(out.chunks_exact_mut(per)));
    let take_all = |s: &mut S| {
        let mut acc = work(s, &[], &mut []);
        loop {
            let taken = next.lock().map(|mut it| it.next());
            let Ok(Some((item, o))) = taken else {
                return acc;
            };
            let r = work(s, std::slice::from_ref(item), o);
            acc = fold(acc, r);
        }
    };
    let (mut r0, mut r1) = (None, None);
    let ok = core.join(|| r1 = Some(take_all(s1)), || r0 = Some(take_all(s0)));
    match (ok, r0, r1) {
        (true, Some(r0), Some(r1)) => Ok(fold(r0, r1)),
        _ => Err(HalfPanicked),
    }
}

#[cfg(test)]
mod tests {
    use super::{SPLIT_MIN_BYTES, SecondCore, split_rois};

    /// What one thread did: the ROIs it encoded and how often `work` ran (the fold's
    /// starting call included, so a helper that ran at all has `calls >= 1`).
    #[derive(Debug, Default, Clone, Copy)]
    struct Tally {
        rois: usize,
        calls: usize,
    }

    const PER: usize = 1024;

    /// A frame big enough to share: `4 * SPLIT_MIN_BYTES` of u32 outputs.
    fn frame() -> Vec<u32> {
        (0..(4 * SPLIT_MIN_BYTES / PER / 4) as u32).collect()
    }

    /// Numbers each ROI's outputs and tallies the call (the helper first sleeping `helper_ms`
    /// per ROI).
    fn numbered(helper_ms: u64) -> impl Fn(&mut Tally, &[u32], &mut [u32]) -> usize + Sync {
        move |t: &mut Tally, items: &[u32], out: &mut [u32]| {
            if helper_ms > 0
                && !items.is_empty()
                && std::thread::current().name() == Some("kpe-encode-2")
            {
                std::thread::sleep(std::time::Duration::from_millis(helper_ms));
            }
            t.calls += 1;
            t.rois += items.len();
            for (v, chunk) in items.iter().zip(out.chunks_exact_mut(PER)) {
                chunk
                    .iter_mut()
                    .enumerate()
                    .for_each(|(k, o)| *o = v * 7 + k as u32);
            }
            items.len()
        }
    }

    /// `items` encoded through `split_rois` with `core`: the output, the folded count and
    /// each thread's tally.
    fn run(
        core: Option<&SecondCore>,
        items: &[u32],
        helper_ms: u64,
    ) -> (Vec<u32>, usize, [Tally; 2]) {
        let (mut a, mut b) = (Tally::default(), Tally::default());
        let mut out = vec![0u32; items.len() * PER];
        let work = numbered(helper_ms);
        let got = split_rois(
            core,
            items,
            &mut out,
            PER,
            (&mut a, &mut b),
            work,
            |x, y| x + y,
        );
        (out, got.expect("no half panicked"), [a, b])
    }

    #[test]
    fn a_split_frame_writes_what_one_core_writes() {
        let Some(core) = SecondCore::start() else {
            return;
        };
        let items = frame();
        let (split, count, [here, there]) = run(Some(&core), &items, 0);
        assert!(there.calls >= 1, "the helper ran");
        assert_eq!(
            (count, here.rois + there.rois),
            (items.len(), items.len()),
            "every ROI once"
        );
        let (one, count, [_, idle]) = run(None, &items, 0);
        assert_eq!((count, idle.calls), (items.len(), 0));
        assert_eq!(split, one);
        // A small frame stays on one core.
        let (_, count, [_, idle]) = run(Some(&core), &items[..3], 0);
        assert_eq!((count, idle.calls), (3, 0));
    }

    #[test]
    fn a_slow_helper_leaves_the_rest_of_the_frame_to_the_caller() {
        let Some(core) = SecondCore::start() else {
            return;
        };
        let items = frame();
        // The helper takes 200 ms an ROI (a descheduled core), the caller no time at all.
        let (split, count, [here, there]) = run(Some(&core), &items, 200);
        assert!(there.calls >= 1, "the helper ran");
        // With fixed halves the helper would have had 64 ROIs (12.8 s).
        assert!(
            there.rois <= 2,
            "the helper encoded {} of {}",
            there.rois,
            items.len()
        );
        assert_eq!((count, here.rois + there.rois), (items.len(), items.len()));
        let (one, _, _) = run(None, &items, 0);
        assert_eq!(split, one);
    }

    #[test]
    fn both_halves_run_and_the_helper_serves_many_frames() {
        let Some(core) = SecondCore::start() else {
            return; // a one-core machine has nothing to test
        };
        let mut out = vec![0u32; 1000];
        for round in 1..=50u32 {
            let (lo, hi) = out.split_at_mut(500);
            let ok = core.join(
                || hi.iter_mut().for_each(|v| *v += round),
                || lo.iter_mut().for_each(|v| *v += 2 * round),
            );
            assert!(ok);
        }
        let total: u32 = (1..=50).sum();
        assert!(out[..500].iter().all(|v| *v == 2 * total));
        assert!(out[500..].iter().all(|v| *v == total));
    }

    #[test]
    fn a_panicking_half_is_reported_and_the_helper_keeps_serving() {
        let Some(core) = SecondCore::start() else {
            return;
        };
        assert!(!core.join(|| panic!("a bug in a half"), || ()));
        let mut hit = false;
        assert!(core.join(|| hit = true, || ()));
        assert!(hit);
    }
}
