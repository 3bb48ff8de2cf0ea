//! The simulation's own worker threads, and the few parallel loop shapes every stage uses.
//!
//! Every loop is cut into chunks whose size depends only on the data, never on the worker count, and
//! per-chunk results are combined in chunk order: results are bit-identical for any worker count.
//! With one worker nothing is spawned and every loop runs on the caller's thread.

use crate::error::{Error, Result};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, TryLockError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Default chunk length for per-particle loops.
pub const CHUNK: usize = 4096;

/// Chunk length for loops whose elements are independent (chunking cannot change a result) and
/// whose cost per element varies a lot: a foam set sorted by cell keeps its costly particles
/// (bubbles among many water neighbours) together, and 28 k foam particles are 7 chunks of
/// `CHUNK`, too few to share evenly between the workers.
pub const FINE_CHUNK: usize = 256;

/// Worker threads owned by one simulation (joined on drop, so a host may unload the library).
pub struct Exec {
    pool: Option<rayon::ThreadPool>,
    handles: Mutex<Vec<JoinHandle<()>>>,
    threads: usize,
    /// Cores the process may run on (`install` spins on at most this many).
    cores: usize,
    /// How long `install` waits for its spinners to arrive (`ARRIVAL_WAIT`; tests shorten it).
    arrival_wait: Duration,
    /// Held by the `install` that has spinners: two at once could each spin inside the other's
    /// jobs and wait for each other, so a second one at the same time runs without spinners.
    spinning: Mutex<()>,
}

impl Exec {
    /// `workers`: 0 = one per core, 1 = the caller's thread only, n = n threads.
    pub fn new(workers: u32) -> Result<Exec> {
        // Asked only when needed: not for a serial simulation (std's cached cgroup probe inside
        // is an atomic that Helgrind reports as a race between simulations created at once).
        let cores = || {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        };
        let threads = match workers {
            0 => cores(),
            n => n as usize,
        };
        if threads > 1024 {
            return Err(Error::invalid(format!(
                "worker_count {workers} is too large (at most 1024)"
            )));
        }
        if threads <= 1 {
            return Ok(Exec {
                pool: None,
                handles: Mutex::new(Vec::new()),
                threads: 1,
                cores: 1,
                arrival_wait: ARRIVAL_WAIT,
                spinning: Mutex::new(()),
            });
        }
        let cores = if workers == 0 { threads } else { cores() };
        let handles = Mutex::new(Vec::new());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("spume-worker-{i}"))
            .spawn_handler(|thread| {
                let mut b = std::thread::Builder::new();
                if let Some(name) = thread.name() {
                    b = b.name(name.to_owned());
                }
                let h = b.spawn(|| thread.run())?;
                handles.lock().unwrap_or_else(|e| e.into_inner()).push(h);
                Ok(())
            })
            .build()
            .map_err(|e| {
                Error::invalid(format!("could not start {threads} worker threads: {e}"))
            })?;
        Ok(Exec {
            pool: Some(pool),
            handles,
            threads,
            cores,
            arrival_wait: ARRIVAL_WAIT,
            spinning: Mutex::new(()),
        })
    }

    /// Number of threads that run loops (1 = the caller's only).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Runs `f` inside the pool (or directly when serial), the other workers awake until it
    /// returns: each runs a job that steals and runs `f`'s loops, instead of sleeping between
    /// loops and being woken for the next (a futex wake-up, tens of microseconds on a virtual
    /// machine, hundreds of times a step).
    /// Between loops they spin, yielding the core to any other thread that wants it, and after
    /// `IDLE_SPIN` without work they poll at `IDLE_POLL` instead (a long serial part of `f` then
    /// costs the host's threads little). At most one spinner per core beside the caller. `f`
    /// starts once they spin (or after `ARRIVAL_WAIT`; a later one leaves at once). Results are
    /// the same (the chunks depend only on the data).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        let Some(p) = &self.pool else {
            return f();
        };
        let _spinning = match self.spinning.try_lock() {
            Ok(g) => g,
            // A panic in an earlier `f` poisoned it; the lock itself is sound.
            Err(TryLockError::Poisoned(e)) => e.into_inner(),
            Err(TryLockError::WouldBlock) => return p.install(f),
        };
        let spinners = self.threads.min(self.cores).saturating_sub(1);
        p.install(|| {
            let done = AtomicBool::new(false);
            let started = AtomicBool::new(false);
            let arrived = AtomicUsize::new(0);
            let caller = rayon::current_thread_index();
            rayon::scope(|s| {
                // One job on every worker: the caller's (it would wait for itself) and those past
                // `spinners` leave at once.
                s.spawn_broadcast(|_, ctx| {
                    let (i, Some(c)) = (ctx.index(), caller) else {
                        return;
                    };
                    // Rank among the workers other than the caller.
                    if i == c || i - usize::from(i > c) >= spinners {
                        return;
                    }
                    // Once `f` has started, this job may run inside one of `f`'s jobs that this
                    // worker stole before its broadcast (it waits for a stolen half): spinning
                    // there until `f` ends would wait for itself. Before, no job of `f` exists.
                    if started.load(Ordering::SeqCst) {
                        return;
                    }
                    arrived.fetch_add(1, Ordering::SeqCst);
                    spin_until(&done);
                });
                // Set also when `f` panics: the scope waits for its jobs before passing the panic
                // on, and the spinners would wait for `done` for ever.
                let _done = SetOnDrop(&done);
                // Wait a little for the spinners to arrive (a wake-up), so that they spin.
                if spinners > 0 && !self.arrival_wait.is_zero() {
                    let t = Instant::now();
                    while arrived.load(Ordering::SeqCst) < spinners
                        && t.elapsed() < self.arrival_wait
                    {
                        std::thread::yield_now();
                    }
                }
                started.store(true, Ordering::SeqCst);
                f()
            })
        })
    }

    /// `f(start, chunk)` over `data` cut into chunks of `chunk` elements.
    pub fn chunks_mut<T: Send>(
        &self,
        data: &mut [T],
        chunk: usize,
        f: impl Fn(usize, &mut [T]) + Sync + Send,
    ) {
        let chunk = chunk.max(1);
        match &self.pool {
            Some(p) => p.install(|| {
                data.par_chunks_mut(chunk)
                    .enumerate()
                    .for_each(|(i, c)| f(i * chunk, c))
            }),
            None => data
                .chunks_mut(chunk)
                .enumerate()
                .for_each(|(i, c)| f(i * chunk, c)),
        }
    }

    /// Like `chunks_mut` over two slices of equal length cut at the same places.
    pub fn chunks_mut2<A: Send, B: Send>(
        &self,
        a: &mut [A],
        b: &mut [B],
        chunk: usize,
        f: impl Fn(usize, &mut [A], &mut [B]) + Sync + Send,
    ) {
        debug_assert_eq!(a.len(), b.len());
        let chunk = chunk.max(1);
        match &self.pool {
            Some(p) => p.install(|| {
                a.par_chunks_mut(chunk)
                    .zip(b.par_chunks_mut(chunk))
                    .enumerate()
                    .for_each(|(i, (x, y))| f(i * chunk, x, y))
            }),
            None => a
                .chunks_mut(chunk)
                .zip(b.chunks_mut(chunk))
                .enumerate()
                .for_each(|(i, (x, y))| f(i * chunk, x, y)),
        }
    }

    /// Like `chunks_mut` over three slices of equal length cut at the same places.
    pub fn chunks_mut3<A: Send, B: Send, C: Send>(
        &self,
        a: &mut [A],
        b: &mut [B],
        c: &mut [C],
        chunk: usize,
        f: impl Fn(usize, &mut [A], &mut [B], &mut [C]) + Sync + Send,
    ) {
        debug_assert!(a.len() == b.len() && b.len() == c.len());
        let chunk = chunk.max(1);
        match &self.pool {
            Some(p) => p.install(|| {
                a.par_chunks_mut(chunk)
                    .zip(b.par_chunks_mut(chunk))
                    .zip(c.par_chunks_mut(chunk))
                    .enumerate()
                    .for_each(|(i, ((x, y), z))| f(i * chunk, x, y, z))
            }),
            None => a
                .chunks_mut(chunk)
                .zip(b.chunks_mut(chunk))
                .zip(c.chunks_mut(chunk))
                .enumerate()
                .for_each(|(i, ((x, y), z))| f(i * chunk, x, y, z)),
        }
    }

    /// Like `chunks_mut2`, returning `f`'s result per chunk, in chunk order.
    pub fn map_chunks_mut2<A: Send, B: Send, R: Send>(
        &self,
        a: &mut [A],
        b: &mut [B],
        chunk: usize,
        f: impl Fn(usize, &mut [A], &mut [B]) -> R + Sync + Send,
    ) -> Vec<R> {
        debug_assert_eq!(a.len(), b.len());
        let chunk = chunk.max(1);
        match &self.pool {
            Some(p) => p.install(|| {
                a.par_chunks_mut(chunk)
                    .zip(b.par_chunks_mut(chunk))
                    .enumerate()
                    .map(|(i, (x, y))| f(i * chunk, x, y))
                    .collect()
            }),
            None => a
                .chunks_mut(chunk)
                .zip(b.chunks_mut(chunk))
                .enumerate()
                .map(|(i, (x, y))| f(i * chunk, x, y))
                .collect(),
        }
    }

    /// Like `chunks_mut`, returning `f`'s result per chunk, in chunk order.
    pub fn map_chunks_mut<A: Send, R: Send>(
        &self,
        a: &mut [A],
        chunk: usize,
        f: impl Fn(usize, &mut [A]) -> R + Sync + Send,
    ) -> Vec<R> {
        let chunk = chunk.max(1);
        match &self.pool {
            Some(p) => p.install(|| {
                a.par_chunks_mut(chunk)
                    .enumerate()
                    .map(|(i, x)| f(i * chunk, x))
                    .collect()
            }),
            None => a
                .chunks_mut(chunk)
                .enumerate()
                .map(|(i, x)| f(i * chunk, x))
                .collect(),
        }
    }

    /// In-place inclusive prefix sum (v[i] = v[0] + ... + v[i], wrapping), over the workers for
    /// long slices: each chunk sums itself, then adds the totals of the chunks before it. Integer
    /// sums: the same for any worker count.
    pub fn prefix_sum(&self, v: &mut [u32]) {
        const PART: usize = 1 << 15;
        // Scans `c` in place, returning its total.
        fn scan(c: &mut [u32]) -> u32 {
            let mut acc = 0u32;
            for x in c.iter_mut() {
                acc = acc.wrapping_add(*x);
                *x = acc;
            }
            acc
        }
        if self.pool.is_none() || v.len() <= 2 * PART {
            scan(v);
            return;
        }
        let totals = self.map_chunks_mut(v, PART, |_, c| scan(c));
        let mut before = Vec::with_capacity(totals.len());
        let mut acc = 0u32;
        for t in totals {
            before.push(acc);
            acc = acc.wrapping_add(t);
        }
        self.chunks_mut(v, PART, |s, c| {
            let add = before[s / PART];
            if add != 0 {
                c.iter_mut().for_each(|x| *x = x.wrapping_add(add));
            }
        });
    }

    /// A stable counting sort of the indices of `keys` (each in `0..cells`, or `u32::MAX` to
    /// leave the index out): `start` becomes the `cells + 1` offsets (key k's indices at
    /// `start[k]..start[k + 1]` of `order`) and `order` the indices by key, ascending within a
    /// key; with `order` None only the offsets are made. Each worker counts, then places, the
    /// indices of one range of keys, reading all the keys: its counts, cursors and slots are its
    /// own parts of `start` and `order` (the counting ranges hold as many cells each, the
    /// placing ranges as many indices). Integer work: the same for any worker count.
    pub fn counting_sort(
        &self,
        keys: &[u32],
        cells: usize,
        start: &mut Vec<u32>,
        order: Option<&mut Vec<u32>>,
    ) {
        // Key k's count at start[k + 2]; after the prefix sum start[k + 1] is k's first slot,
        // and placing moves it on to k + 1's (the cursors are the offsets: no copy of them).
        // Without placing, k's count at start[k + 1] and the prefix sum gives the offsets.
        let at = if order.is_some() { 2 } else { 1 };
        if start.len() == cells + at {
            start.fill(0);
        } else {
            *start = self.collect_vec(cells + at, |_| 0);
        }
        let parts = self.sort_parts(keys.len());
        let count = |a: usize, c: &mut [u32]| {
            for &k in keys {
                debug_assert!((k as usize) < cells || k == u32::MAX, "key {k} of {cells}");
                // Keys below `a` wrap to large values, u32::MAX to one past every range.
                if let Some(n) = c.get_mut((k as usize).wrapping_sub(a)) {
                    *n += 1;
                }
            }
        };
        // One range (a short sort) on the caller's thread, without a hand-over to the pool.
        if parts == 1 {
            count(0, &mut start[at..]);
        } else {
            self.chunks_mut(&mut start[at..], cells.div_ceil(parts), count);
        }
        self.prefix_sum(&mut start[at..]);
        let Some(order) = order else {
            return;
        };
        let first = &mut start[1..];
        let total = first[cells];
        if order.len() < total as usize {
            // Made over the workers (a serial fill of a large buffer is a memset on one core).
            *order = self.collect_vec(total as usize, |_| 0);
        } else {
            order.truncate(total as usize);
        }
        // Key ranges [bound[w], bound[w + 1]) holding about total / parts indices each.
        let (p, t) = (parts as u64, total as u64);
        let mut bound: Vec<usize> = (0..parts)
            .map(|w| first.partition_point(|&s| s as u64 * p < t * w as u64))
            .collect();
        bound.push(cells);
        // Each range's slots: order[first[a]..first[b]] (first[cells] = total).
        let sizes: Vec<usize> = bound
            .windows(2)
            .map(|r| (first[r[1]] - first[r[0]]) as usize)
            .collect();
        let mut tasks = Vec::with_capacity(parts);
        let (mut slots, mut cursors) = (&mut order[..], &mut first[..cells]);
        for (w, &n) in sizes.iter().enumerate() {
            let (a, b) = (bound[w], bound[w + 1]);
            let (mine, after) = cursors.split_at_mut(b - a);
            let (my_slots, rest) = slots.split_at_mut(n);
            tasks.push((a, mine, my_slots));
            (slots, cursors) = (rest, after);
        }
        let place = |(a, next, slots): (usize, &mut [u32], &mut [u32])| {
            let Some(&base) = next.first() else { return };
            for (i, &k) in keys.iter().enumerate() {
                if let Some(s) = next.get_mut((k as usize).wrapping_sub(a)) {
                    slots[(*s - base) as usize] = i as u32;
                    *s += 1;
                }
            }
        };
        if parts == 1 {
            tasks.into_iter().for_each(place);
        } else {
            self.for_each_item(tasks, place);
        }
        start.pop();
    }

    /// How many ranges `counting_sort` cuts its work into: one a worker, one
    /// for a short sort (each range reads every key).
    fn sort_parts(&self, n: usize) -> usize {
        if self.pool.is_none() || n < 4 * CHUNK {
            1
        } else {
            self.threads
        }
    }

    /// `(0..n).map(f).collect()` with the elements made over the workers, each written once in
    /// place (no serial fill of a buffer first); the same vector for any worker count.
    pub fn collect_vec<T: Send>(&self, n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
        match &self.pool {
            Some(p) => p.install(|| (0..n).into_par_iter().with_min_len(CHUNK).map(f).collect()),
            None => (0..n).map(f).collect(),
        }
    }

    /// `f(range)` for consecutive ranges of `chunk` indices covering `0..n`; results in range order.
    pub fn map_ranges<R: Send>(
        &self,
        n: usize,
        chunk: usize,
        f: impl Fn(Range<usize>) -> R + Sync + Send,
    ) -> Vec<R> {
        let chunk = chunk.max(1);
        let count = n.div_ceil(chunk);
        let range = |i: usize| i * chunk..((i + 1) * chunk).min(n);
        match &self.pool {
            Some(p) => p.install(|| (0..count).into_par_iter().map(|i| f(range(i))).collect()),
            None => (0..count).map(|i| f(range(i))).collect(),
        }
    }

    /// `f(item)` for each of `items` (coarse tasks over disjoint pieces of an array, such as the
    /// slabs of one phase of P2G).
    pub fn for_each_item<T: Send>(&self, items: Vec<T>, f: impl Fn(T) + Sync + Send) {
        match &self.pool {
            Some(p) => p.install(|| items.into_par_iter().for_each(f)),
            None => items.into_iter().for_each(f),
        }
    }

    /// `map_tasks` for tasks of uneven size: they are handed out one at a time, the costliest
    /// first (`cost[i]`, an estimate), so that no worker is left alone with a large one at the
    /// end. Results in index order, the same as `map_tasks` gives.
    pub fn map_tasks_by_cost<R: Send>(
        &self,
        cost: &[u64],
        f: impl Fn(usize) -> R + Sync + Send,
    ) -> Vec<R> {
        let n = cost.len();
        let Some(p) = &self.pool else {
            return (0..n).map(f).collect();
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(cost[i]));
        let next = AtomicUsize::new(0);
        // One taker a worker; each takes the next task in `order` until none is left.
        let taken: Vec<Vec<(usize, R)>> = p.install(|| {
            (0..self.threads)
                .into_par_iter()
                .map(|_| {
                    let mut mine = Vec::new();
                    while let Some(&i) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                        mine.push((i, f(i)));
                    }
                    mine
                })
                .collect()
        });
        let mut out: Vec<Option<R>> = (0..n).map(|_| None).collect();
        for (i, r) in taken.into_iter().flatten() {
            out[i] = Some(r);
        }
        out.into_iter()
            .map(|r| r.expect("every task is taken once"))
            .collect()
    }

    /// `f(i)` for each `i` in `0..n`, results in order (for coarse tasks such as slabs or tiles).
    pub fn map_tasks<R: Send>(&self, n: usize, f: impl Fn(usize) -> R + Sync + Send) -> Vec<R> {
        match &self.pool {
            Some(p) => p.install(|| (0..n).into_par_iter().map(&f).collect()),
            None => (0..n).map(f).collect(),
        }
    }
}

impl Drop for Exec {
    fn drop(&mut self) {
        // Dropping the pool asks its threads to exit; joining them makes sure they have.
        drop(self.pool.take());
        let handles = std::mem::take(self.handles.get_mut().unwrap_or_else(|e| e.into_inner()));
        for h in handles {
            let _ = h.join();
        }
    }
}

/// How long `install` waits for its spinners to start before it runs `f` without the late ones.
const ARRIVAL_WAIT: Duration = Duration::from_micros(500);
/// Spinning without work for longer than this, a spinner polls at `IDLE_POLL` instead.
const IDLE_SPIN: Duration = Duration::from_micros(200);
const IDLE_POLL: Duration = Duration::from_micros(50);

/// Runs the pool's pending jobs until `done`; between them spins, then polls (`install`).
fn spin_until(done: &AtomicBool) {
    let mut idle = 0u32;
    let mut since = Instant::now();
    while !done.load(Ordering::Acquire) {
        match rayon::yield_now() {
            Some(rayon::Yield::Executed) => idle = 0,
            Some(rayon::Yield::Idle) => {
                if idle == 0 {
                    since = Instant::now();
                }
                idle = idle.wrapping_add(1);
                if idle % 64 != 0 {
                    std::hint::spin_loop();
                } else if since.elapsed() < IDLE_SPIN {
                    std::thread::yield_now();
                } else {
                    std::thread::sleep(IDLE_POLL);
                }
            }
            None => return,
        }
    }
}

/// Sets its flag when dropped, unwinding included.
struct SetOnDrop<'a>(&'a AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// `dst = src` with the copy cut into chunks over the workers (reusing `dst`'s buffer; not
/// cleared first: the copy overwrites all of it, and a serial fill would cost a pass of its own).
pub fn par_copy<T: Copy + Send + Sync + Default>(exec: &Exec, dst: &mut Vec<T>, src: &[T]) {
    dst.resize(src.len(), T::default());
    exec.chunks_mut(dst, CHUNK, |s, c| c.copy_from_slice(&src[s..s + c.len()]));
}

/// Reorders `v` by `perm` (new[i] = old[perm[i]]), gathering into `spare` and swapping it in: no
/// allocation once `spare` has grown, and the old order is left in `spare`.
pub fn permute_with<T: Copy + Send + Sync + Default>(
    exec: &Exec,
    v: &mut Vec<T>,
    spare: &mut Vec<T>,
    perm: &[u32],
) {
    if v.is_empty() {
        return;
    }
    // Every element is written below: no serial fill first.
    spare.resize(v.len(), T::default());
    let src = &*v;
    exec.chunks_mut(spare, CHUNK, |s, c| {
        let len = c.len();
        for (o, p) in c.iter_mut().zip(&perm[s..s + len]) {
            *o = src[*p as usize];
        }
    });
    std::mem::swap(v, spare);
}

/// Keeps the elements whose `keep` flag is set, in order (an empty vector stays empty).
pub fn retain_mask<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
    if v.is_empty() {
        return;
    }
    let mut n = 0;
    for i in 0..v.len() {
        if keep[i] {
            v[n] = v[i];
            n += 1;
        }
    }
    v.truncate(n);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunked_sum_is_identical_for_any_worker_count() {
        let data: Vec<f32> = (0..100_000)
            .map(|i| ((i * 7919) % 1000) as f32 * 1e-3)
            .collect();
        let sum = |e: &Exec| -> f32 {
            e.map_ranges(data.len(), 1000, |r| data[r].iter().sum::<f32>())
                .iter()
                .sum()
        };
        let a = sum(&Exec::new(1).unwrap());
        let b = sum(&Exec::new(2).unwrap());
        let c = sum(&Exec::new(3).unwrap());
        assert_eq!(a.to_bits(), b.to_bits());
        assert_eq!(a.to_bits(), c.to_bits());
    }

    #[test]
    fn chunk_results_come_in_chunk_order() {
        let run = |workers| {
            let e = Exec::new(workers).unwrap();
            let mut a: Vec<f64> = (0..50_000).map(|i| (i % 97) as f64 * 0.1).collect();
            let mut b = vec![0.0f64; a.len()];
            let sums = e.map_chunks_mut2(&mut a, &mut b, 1000, |s, x, y| {
                for (o, (x, y)) in x.iter_mut().zip(y.iter_mut()).enumerate() {
                    *y = *x * (s + o) as f64;
                    *x += 1.0;
                }
                y.iter().sum::<f64>()
            });
            let firsts = e.map_chunks_mut(&mut b, 1000, |s, _| s);
            (sums.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), firsts)
        };
        let (s1, f1) = run(1);
        assert_eq!((s1.clone(), f1.clone()), run(3));
        assert_eq!(f1, (0..50).map(|i| i * 1000).collect::<Vec<_>>());
    }

    #[test]
    fn prefix_sums_match_a_serial_scan() {
        // Lengths around the chunk (2^15) and the serial cut (2^16), values that wrap u32.
        for n in [0usize, 1, 65_536, 65_537, 98_305, 300_001] {
            let v: Vec<u32> = (0..n as u64)
                .map(|i| (crate::math::rng::hash4(7, i, 0, 0) >> 8) as u32)
                .collect();
            let mut want = v.clone();
            let mut acc = 0u32;
            for x in want.iter_mut() {
                acc = acc.wrapping_add(*x);
                *x = acc;
            }
            for workers in [1, 2, 3] {
                let mut got = v.clone();
                Exec::new(workers).unwrap().prefix_sum(&mut got);
                assert!(got == want, "n {n}, {workers} workers");
            }
        }
    }

    /// The counting sort against a serial stable sort: offsets and order for any worker count,
    /// keys left out (`u32::MAX`), empty and crowded cells, short and long inputs (one range,
    /// several), buffers of the wrong length or reused, and the offsets alone.
    #[test]
    fn counting_sort_is_a_stable_sort_by_key() {
        for (n, cells) in [
            (0usize, 0usize),
            (5, 0),
            (1, 3),
            (1000, 7),
            (70_001, 5000),
            (200_000, 40),
        ] {
            let keys: Vec<u32> = (0..n as u64)
                .map(|i| {
                    let h = crate::math::rng::hash4(9, i, 0, 0);
                    if cells == 0 || h % 10 == 0 {
                        u32::MAX
                    } else {
                        // Crowded at the low keys: ranges of equal cells hold unequal items.
                        let u = (h >> 8) % (cells as u64 * cells as u64);
                        ((u as f64).sqrt() as u64).min(cells as u64 - 1) as u32
                    }
                })
                .collect();
            let mut want: Vec<u32> = (0..n as u32)
                .filter(|&i| keys[i as usize] != u32::MAX)
                .collect();
            want.sort_by_key(|&i| keys[i as usize]);
            let mut want_start = vec![0u32; cells + 1];
            for &k in keys.iter().filter(|&&k| k != u32::MAX) {
                want_start[k as usize + 1] += 1;
            }
            for k in 0..cells {
                want_start[k + 1] += want_start[k];
            }
            for workers in [1, 2, 3] {
                let e = Exec::new(workers).unwrap();
                let (mut start, mut order) = (vec![7u32; 2], vec![9u32; n + 10]);
                e.counting_sort(&keys, cells, &mut start, Some(&mut order));
                assert!(start == want_start, "n {n}, {workers} workers: offsets");
                assert!(order == want, "n {n}, {workers} workers: order");
                // Into the same buffers, grown or shrunk (counts from zero, not added to the last
                // ones), and without the order.
                order.truncate(n / 3);
                e.counting_sort(&keys, cells, &mut start, Some(&mut order));
                assert!(
                    start == want_start && order == want,
                    "n {n}, {workers} workers: again"
                );
                // Buffers of the lengths the two layouts use, holding stale counts.
                let mut only = vec![7u32; cells + 1];
                e.counting_sort(&keys, cells, &mut only, None);
                assert!(only == want_start, "n {n}, {workers} workers: offsets only");
                let mut full = vec![7u32; cells + 2];
                e.counting_sort(&keys, cells, &mut full, Some(&mut order));
                assert!(
                    full == want_start && order == want,
                    "n {n}, {workers} workers: refilled"
                );
            }
        }
    }

    /// Tasks handed out costliest first still give their results in index order, each task run
    /// once, inside `install` and outside it (uneven costs, ties, a single task, none).
    #[test]
    fn tasks_by_cost_come_back_in_index_order() {
        for n in [0usize, 1, 7, 130] {
            let cost: Vec<u64> = (0..n).map(|i| ((i * 37) % 11) as u64 * 100).collect();
            let want: Vec<u64> = (0..n).map(|i| (i as u64) * 3 + 1).collect();
            for workers in [1, 2, 3] {
                let e = Exec::new(workers).unwrap();
                let runs: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
                let task = |i: usize| {
                    runs[i].fetch_add(1, Ordering::Relaxed);
                    (i as u64) * 3 + 1
                };
                assert_eq!(e.map_tasks_by_cost(&cost, task), want, "{workers} workers");
                assert_eq!(e.install(|| e.map_tasks_by_cost(&cost, task)), want);
                assert!(runs.iter().all(|r| r.load(Ordering::Relaxed) == 2));
            }
        }
    }

    /// `install` returns `f`'s result, its loops give the serial results, and it returns
    /// at all (a spinner left waiting, or the caller waiting for a spinner it took itself, would
    /// hang here), with nested loops, an empty `f`, and more workers than cores.
    #[test]
    fn busy_install_runs_the_loops_and_returns() {
        let serial = Exec::new(1).unwrap();
        let work = |e: &Exec, round: u64| -> (Vec<u64>, u64) {
            let mut v = vec![0u64; 20_000];
            e.chunks_mut(&mut v, 1000, |s, c| {
                for (o, x) in c.iter_mut().enumerate() {
                    *x = (s + o) as u64 * round;
                }
            });
            let nested: u64 = e
                .map_tasks(6, |t| {
                    e.map_ranges(5000, 700, |r| r.map(|i| i as u64 ^ t as u64).sum::<u64>())
                        .iter()
                        .sum::<u64>()
                })
                .iter()
                .sum();
            (v, nested)
        };
        for workers in [1, 2, 3, 5] {
            let e = Exec::new(workers).unwrap();
            for round in 0..40 {
                let got = e.install(|| work(&e, round));
                assert_eq!(
                    got,
                    work(&serial, round),
                    "{workers} workers, round {round}"
                );
                assert_eq!(e.install(|| round), round);
            }
            // A panic inside (a bug in a stage) comes back out, as from rayon's install, instead of
            // leaving the spinners waiting (on a thread of its own, so a hang fails the test), and
            // the workers are still there for the next call.
            let e = std::sync::Arc::new(e);
            let (tx, rx) = std::sync::mpsc::channel();
            let e2 = e.clone();
            std::thread::spawn(move || {
                let hit = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    e2.install(|| {
                        e2.map_tasks(4, |t| assert!(t != 2, "a stage's bug"));
                    })
                }));
                let _ = tx.send(hit.is_err());
            });
            let hit = rx.recv_timeout(std::time::Duration::from_secs(60));
            assert_eq!(
                hit,
                Ok(true),
                "{workers} workers: a panic inside hung or was lost"
            );
            assert_eq!(e.install(|| work(&e, 3)), work(&serial, 3));
        }
    }

    /// One install of nested loops (4 tasks of 8 ranges each), its result checked.
    fn check_nested_install(e: &Exec, what: impl Fn() -> String) {
        let got = e.install(|| {
            e.map_tasks(4, |t| {
                e.map_ranges(64, 8, |r| r.map(|i| (i * t + i) as u64).sum::<u64>())
                    .iter()
                    .sum::<u64>()
            })
        });
        let want: Vec<u64> = (0..4u64)
            .map(|t| (0..64).map(|i| i * t + i).sum())
            .collect();
        assert_eq!(got, want, "{}", what());
    }

    /// Waits for `callers` threads to send `u64::MAX` (they send progress on the way): 60 s
    /// without a message is a hang (a thousand rounds take milliseconds).
    fn wait_for_callers(rx: std::sync::mpsc::Receiver<u64>, callers: usize, what: &str) {
        let mut finished = 0;
        while finished < callers {
            match rx.recv_timeout(std::time::Duration::from_secs(60)) {
                Ok(u64::MAX) => finished += 1,
                Ok(_) => {}
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => panic!("{what} hung"),
                Err(e) => panic!("the rounds failed (see the panic above): {e}"),
            }
        }
    }

    /// Back-to-back installs of nested loops, as a step's three calls: a worker still awake from
    /// the last call may steal a loop of `f` before it takes its spinner job, and a spinner run
    /// inside that loop's wait would wait for `f`, which waits for the loop (CI hung so, in a
    /// tiny tornado run on 2 workers).
    #[test]
    fn back_to_back_installs_never_deadlock() {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            // No wait for the spinners too: late ones, which meet the race, are then common.
            for (workers, wait, rounds) in [
                (2, ARRIVAL_WAIT, 5_000),
                (8, ARRIVAL_WAIT, 5_000),
                (3, Duration::ZERO, 20_000),
                (8, Duration::ZERO, 60_000),
            ] {
                let mut e = Exec::new(workers).unwrap();
                // A spinner on every worker, more than the cores: the race is likelier (before the
                // fix, 8 workers hung in 3 of 4 runs here).
                e.cores = workers as usize;
                e.arrival_wait = wait;
                for round in 0..rounds {
                    check_nested_install(&e, || format!("{workers} workers, {wait:?}, {round}"));
                    if round % 1000 == 0 {
                        let _ = tx.send(round);
                    }
                }
            }
            let _ = tx.send(u64::MAX);
        });
        wait_for_callers(rx, 1, "back-to-back installs");
    }

    /// Installs on one `Exec` from two threads at once (a host may share it): right results, and
    /// they return. Each could spin inside the other's jobs and wait for it, so only one at a
    /// time has spinners (without that lock, 3 runs here did not meet the cycle: it is rarer).
    #[test]
    fn overlapping_installs_never_deadlock() {
        let mut e = Exec::new(8).unwrap();
        e.cores = 8;
        e.arrival_wait = Duration::ZERO;
        let e = std::sync::Arc::new(e);
        let (tx, rx) = std::sync::mpsc::channel();
        for caller in 0..2u64 {
            let (e, tx) = (e.clone(), tx.clone());
            std::thread::spawn(move || {
                for round in 0..5_000u64 {
                    check_nested_install(&e, || format!("caller {caller}, round {round}"));
                    if round % 500 == 0 {
                        let _ = tx.send(round);
                    }
                }
                let _ = tx.send(u64::MAX);
            });
        }
        drop(tx);
        wait_for_callers(rx, 2, "overlapping installs");
    }

    #[test]
    fn drop_joins_threads() {
        let e = Exec::new(3).unwrap();
        assert_eq!(e.threads(), 3);
        assert_eq!(e.handles.lock().unwrap().len(), 3);
        drop(e);
    }
}
