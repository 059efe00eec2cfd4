//! Puts emitted pairs into `(i, j)` order: a counting sort by `i` (counts, prefix sum,
//! scatter), then an insertion sort of each `i`'s few partners. `O(pairs + n)`.

use crate::grid::Emitter;

/// Reusable buffers for sorting pairs.
#[derive(Debug, Clone, Default)]
pub(crate) struct PairSorter {
    start: Vec<u32>,
}

impl PairSorter {
    /// Writes `emitted` (each unordered pair once, as `[i, j]` or `[j, i]`, `i != j`, both
    /// `< n`) into `out` as `[min, max]`, sorted.
    pub fn sort_into(&mut self, n: usize, parts: &[Emitter], out: &mut Vec<[u32; 2]>) {
        out.clear();
        let total: usize = parts.iter().map(|p| p.pairs().len()).sum();
        if total == 0 {
            return;
        }
        let start = &mut self.start;
        start.clear();
        start.resize(n + 1, 0);
        for e in parts {
            for p in e.pairs() {
                start[p[0].min(p[1]) as usize] += 1;
            }
        }
        // Inclusive prefix sum: start[i] = end of row i.
        let mut acc = 0u32;
        for c in start[..n].iter_mut() {
            acc += *c;
            *c = acc;
        }
        start[n] = acc;
        out.resize(total, [0, 0]);
        // Reverse scatter leaves start[i] = beginning of row i.
        for e in parts.iter().rev() {
            for p in e.pairs().iter().rev() {
                let (i, j) = (p[0].min(p[1]), p[0].max(p[1]));
                let s = &mut start[i as usize];
                *s -= 1;
                out[*s as usize] = [i, j];
            }
        }
        for i in 0..n {
            let (a, b) = (start[i] as usize, start[i + 1] as usize);
            if b - a > 1 {
                let row = &mut out[a..b];
                if row.len() <= 32 {
                    for k in 1..row.len() {
                        let v = row[k];
                        let mut m = k;
                        while m > 0 && row[m - 1][1] > v[1] {
                            row[m] = row[m - 1];
                            m -= 1;
                        }
                        row[m] = v;
                    }
                } else {
                    row.sort_unstable_by_key(|p| p[1]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorts_by_i_then_j() {
        let emitted = [[3, 4], [5, 0], [0, 2], [1, 3], [0, 1], [3, 5]];
        let mut out = Vec::new();
        let (a, b) = emitted.split_at(2);
        let parts = [a, b].map(|p| Emitter { buf: p.to_vec(), n: p.len() });
        PairSorter::default().sort_into(6, &parts, &mut out);
        let mut expect: Vec<[u32; 2]> = emitted.iter().map(|p| [p[0].min(p[1]), p[0].max(p[1])]).collect();
        expect.sort();
        assert_eq!(out, expect);
    }
}
