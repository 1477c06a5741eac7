//! `SequenceGaps`: input messages lost between their publishers and the node, counted
//! from the sequence number every DDS writer stamps on its samples. A best-effort input
//! loses what the link drops; a reliable one loses what a keep-last publisher replaced
//! before it was repaired. The first sample of a publisher starts its count (a volatile
//! subscription owes nothing from before it matched).

use std::collections::BTreeMap;

/// Publishers tracked per input; beyond this the lowest key is forgotten (it starts over).
const MAX_PUBLISHERS: usize = 64;

#[derive(Debug)]
pub struct SequenceGaps<K> {
    last: BTreeMap<K, i64>,
    /// Messages never seen between two that were.
    pub lost: u64,
}

impl<K> Default for SequenceGaps<K> {
    fn default() -> Self {
        Self {
            last: BTreeMap::new(),
            lost: 0,
        }
    }
}

impl<K: Ord + Copy> SequenceGaps<K> {
    /// Notes sample `sn` of `publisher`; an older or repeated number counts nothing.
    pub fn note(&mut self, publisher: K, sn: i64) {
        match self.last.get_mut(&publisher) {
            Some(last) => {
                if sn > *last {
                    let gap = sn.saturating_sub(*last).saturating_sub(1);
                    self.lost = self.lost.saturating_add(u64::try_from(gap).unwrap_or(0));
                    *last = sn;
                }
            }
            None => {
                if self.last.len() >= MAX_PUBLISHERS {
                    self.last.pop_first();
                }
                self.last.insert(publisher, sn);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_the_numbers_skipped_per_publisher() {
        let mut g = SequenceGaps::default();
        for sn in [1, 2, 5, 6, 10] {
            g.note('a', sn);
        }
        assert_eq!(g.lost, 2 + 3);
        // Another publisher starts its own count; its first number is not a loss.
        g.note('b', 100);
        g.note('b', 101);
        assert_eq!(g.lost, 5);
    }

    #[test]
    fn repeats_and_reordering_count_nothing() {
        let mut g = SequenceGaps::default();
        for sn in [3, 3, 2, 4, 4, i64::MIN, 5] {
            g.note(0u8, sn);
        }
        assert_eq!(g.lost, 0);
    }

    #[test]
    fn hostile_numbers_saturate_and_the_table_stays_bounded() {
        let mut g = SequenceGaps::default();
        g.note(0u32, i64::MIN);
        g.note(0u32, i64::MAX);
        assert_eq!(g.lost, (i64::MAX - 1) as u64);
        g.note(0u32, i64::MAX);
        for p in 1..1000u32 {
            g.note(p, 1);
        }
        assert!(g.last.len() <= MAX_PUBLISHERS);
    }
}
