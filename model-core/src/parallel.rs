//! Parallel maps whose work-stealing machinery is compiled once.
//!
//! A `rayon` parallel iterator is generic over its closure, so every
//! analysis that calls `par_iter().map(..).collect()` from code generic
//! over a model instantiates rayon's splitting, job and latch code again
//! for each model, in the crate that names the model. Here that machinery
//! runs behind one non-generic function over `&dyn Fn(usize)`, compiled
//! in this crate; the generic wrappers only store each result in its
//! slot. The scheduling is rayon's (the current pool, adaptive
//! splitting); results come back in index order, as from `collect`.

use std::sync::Mutex;

use rayon::prelude::*;
use rayon::ThreadPool;

/// Runs `f(i)` for every `i < n` on the current rayon pool.
#[inline(never)]
pub fn for_each_index(n: usize, f: &(dyn Fn(usize) + Sync)) {
    (0..n).into_par_iter().for_each(f);
}

/// `[f(0), f(1), .., f(n - 1)]`, evaluated in parallel on the current
/// rayon pool. A panic in `f` propagates to the caller, as from rayon.
pub fn map_indices<T, F>(n: usize, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
{
    let slots: Vec<Mutex<Option<T>>> = (0..n).map(|_| Mutex::new(None)).collect();
    for_each_index(n, &|i| {
        let value = f(i);
        *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(value);
    });
    slots
        .into_iter()
        .map(|s| {
            s.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every index ran to completion")
        })
        .collect()
}

/// `items.iter().map(f)` evaluated in parallel, in order.
pub fn map_slice<S, T, F>(items: &[S], f: F) -> Vec<T>
where
    S: Sync,
    T: Send,
    F: Fn(&S) -> T + Sync,
{
    map_indices(items.len(), |i| f(&items[i]))
}

/// `items.iter().map(f).collect::<Result<Vec<_>, _>>()` evaluated in
/// parallel: every item runs; the first error in index order is returned.
///
/// # Errors
/// The first `Err` that `f` returns, in index order.
pub fn try_map_slice<S, T, E, F>(items: &[S], f: F) -> Result<Vec<T>, E>
where
    S: Sync,
    T: Send,
    E: Send,
    F: Fn(&S) -> Result<T, E> + Sync,
{
    map_slice(items, f).into_iter().collect()
}

#[inline(never)]
fn install_dyn(pool: &ThreadPool, f: &mut (dyn FnMut() + Send)) {
    pool.install(f);
}

/// Runs `f` inside `pool` (its parallel maps use the pool's threads) and
/// returns its value.
pub fn install<R, F>(pool: &ThreadPool, f: F) -> R
where
    R: Send,
    F: FnOnce() -> R + Send,
{
    let mut f = Some(f);
    let mut out = None;
    install_dyn(pool, &mut || {
        if let Some(f) = f.take() {
            out = Some(f());
        }
    });
    out.expect("the pool ran the closure")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_index_order() {
        let squares = map_indices(1000, |i| i * i);
        assert_eq!(squares, (0..1000).map(|i| i * i).collect::<Vec<_>>());
        assert!(map_indices(0, |i| i).is_empty());
    }

    #[test]
    fn the_first_error_in_index_order_is_returned() {
        let items: Vec<i32> = (0..100).collect();
        let r = try_map_slice(&items, |&v| if v % 30 == 29 { Err(v) } else { Ok(v) });
        assert_eq!(r, Err(29));
        let ok = try_map_slice(&items, |&v| Ok::<_, ()>(v + 1));
        assert_eq!(ok, Ok((1..=100).collect::<Vec<_>>()));
    }

    #[test]
    fn install_runs_in_the_given_pool() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .expect("a pool");
        let (threads, sum) = install(&pool, || {
            (
                rayon::current_num_threads(),
                map_indices(10, |i| i).iter().sum::<usize>(),
            )
        });
        assert_eq!(threads, 3);
        assert_eq!(sum, 45);
    }
}
