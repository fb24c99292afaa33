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
pub fn sort_by<T, F>(items: &mut Vec<T>, cmp: F)
where
    F: Fn(&T, &T) -> Ordering,
{
    if items.len() < 2 {
        return;
    }
    let order = stable_order(items.len(), &|i, j| cmp(&items[i], &items[j]));
    let mut slots: Vec<Option<T>> = items.drain(..).map(Some).collect();
    // `order` is a permutation of `0..n`: every slot is taken once.
    items.extend(order.into_iter().filter_map(|i| slots[i].take()));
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
