//! Stable sorting whose merge machinery is compiled once.
//!
//! `slice::sort_by` is generic over its comparator, and a closure written
//! inside a function generic over a model is a new type for every model:
//! each such call instantiates the whole stable sort (about 1 800 lines
//! of LLVM IR) again, in the crate that names the model. Here the sort
//! runs once, over indices, behind a `&dyn` comparator; the generic
//! wrapper only moves the items into the order found.

use core::cmp::Ordering;

/// The stable order of `0..n` under `cmp`: the permutation `p` with
/// `cmp(p[k], p[k + 1]) != Greater`, equal elements keeping their
/// original order (as `slice::sort_by` does).
#[inline(never)]
pub fn stable_order(n: usize, cmp: &dyn Fn(usize, usize) -> Ordering) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| cmp(i, j));
    order
}

/// Sorts `items` stably by `cmp`: the same order as
/// `items.sort_by(cmp)`.
pub fn sort_by<T, F>(items: &mut [T], cmp: F)
where
    F: Fn(&T, &T) -> Ordering,
{
    if items.len() < 2 {
        return;
    }
    let order = stable_order(items.len(), &|i, j| cmp(&items[i], &items[j]));
    for (a, b) in swaps_into(&order) {
        items.swap(a, b);
    }
}

/// The transpositions that move the item at `order[k]` to position `k`
/// for every `k`, applied in sequence (`order` is a permutation of
/// `0..n`). Not generic: the generic [`sort_by`] only swaps.
#[inline(never)]
fn swaps_into(order: &[usize]) -> Vec<(usize, usize)> {
    let n = order.len();
    // `pos[i]`: where the original item `i` is now; `at[p]`: which
    // original item is at position `p`.
    let mut pos: Vec<usize> = (0..n).collect();
    let mut at: Vec<usize> = (0..n).collect();
    let mut swaps = Vec::new();
    for (k, &want) in order.iter().enumerate() {
        let from = pos[want];
        if from != k {
            swaps.push((k, from));
            let displaced = at[k];
            at[from] = displaced;
            pos[displaced] = from;
            at[k] = want;
            pos[want] = k;
        }
    }
    swaps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_is_that_of_the_standard_stable_sort() {
        // Pairs with repeated keys: stability decides the order of equal keys.
        let keys = [3, 1, 4, 1, 5, 9, 2, 6, 5, 3, 5, 8, 9, 7, 9, 3, 2, 3, 8, 4];
        let items: Vec<(i32, usize)> = keys.iter().enumerate().map(|(i, k)| (*k, i)).collect();
        let mut expected = items.clone();
        expected.sort_by_key(|a| a.0);
        let mut ours = items.clone();
        sort_by(&mut ours, |a, b| a.0.cmp(&b.0));
        assert_eq!(ours, expected);
        // Descending, too, and the original order of equal keys is kept.
        let mut down = items;
        sort_by(&mut down, |a, b| b.0.cmp(&a.0));
        assert_eq!(down[0], (9, 5));
        assert_eq!(down[1], (9, 12));
        assert_eq!(down[2], (9, 14));
    }

    #[test]
    fn the_swaps_give_the_order_for_every_permutation_tried() {
        // Pseudo-random keys with many ties, lengths 2 to 60.
        let mut state = 12345u64;
        for n in 2..60 {
            let items: Vec<(u64, usize)> = (0..n)
                .map(|i| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((state >> 33) % 7, i)
                })
                .collect();
            let mut expected = items.clone();
            expected.sort_by_key(|a| a.0);
            let mut ours = items;
            sort_by(&mut ours, |a, b| a.0.cmp(&b.0));
            assert_eq!(ours, expected, "n = {n}");
        }
    }

    #[test]
    fn empty_and_single_item_vectors_are_left_alone() {
        let mut none: Vec<f64> = Vec::new();
        sort_by(&mut none, f64::total_cmp);
        assert!(none.is_empty());
        let mut one = vec![2.5];
        sort_by(&mut one, f64::total_cmp);
        assert_eq!(one, [2.5]);
        assert_eq!(
            stable_order(0, &|_, _| Ordering::Equal),
            Vec::<usize>::new()
        );
    }
}
