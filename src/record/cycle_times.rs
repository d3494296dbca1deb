//! Wall-clock cycle times in constant memory, for runs of any length: a log-linear histogram
//! (64 buckets per power of two, so a percentile is within 1.6 % of the exact one), the exact
//! count and maximum. It replaced a list of every cycle (8 bytes per lockstep tick: +10 MB per
//! simulated hour at 250 Hz in the world process).

use super::LockstepStats;

/// Buckets per power of two (values below this are counted exactly).
const SUB: u64 = 64;
/// log2 of [`SUB`].
const SUB_BITS: u32 = 6;
/// Buckets for every `u64`: the exact ones below [`SUB`], then [`SUB`] per power of two.
const BUCKETS: usize = ((64 - SUB_BITS as usize) + 1) * SUB as usize;

/// A streaming estimate of the distribution of durations in nanoseconds.
#[derive(Debug, Clone)]
pub struct CycleTimes {
    counts: Box<[u64]>,
    n: u64,
    max_ns: u64,
}

impl Default for CycleTimes {
    fn default() -> Self {
        Self::new()
    }
}

/// The bucket of `v`: `v` itself below [`SUB`]; above, the power of two and the top
/// [`SUB_BITS`] bits below its leading one.
fn bucket(v: u64) -> usize {
    if v < SUB {
        return v as usize;
    }
    let e = 63 - v.leading_zeros();
    let shift = e - SUB_BITS;
    let m = v >> shift; // in [SUB, 2 SUB)
    ((e - SUB_BITS + 1) as u64 * SUB + (m - SUB)) as usize
}

/// The middle of bucket `i`, ns.
fn representative(i: usize) -> f64 {
    let i = i as u64;
    if i < SUB {
        return i as f64;
    }
    let e = i / SUB - 1 + SUB_BITS as u64;
    let shift = e - SUB_BITS as u64;
    let m = i % SUB + SUB;
    let low = (m << shift) as f64;
    low + (1u64 << shift) as f64 / 2.0 - 0.5
}

impl CycleTimes {
    /// An empty histogram (30 kB of buckets, allocated once).
    pub fn new() -> Self {
        CycleTimes {
            counts: vec![0; BUCKETS].into_boxed_slice(),
            n: 0,
            max_ns: 0,
        }
    }

    /// Counts one duration.
    pub fn record_ns(&mut self, ns: u64) {
        self.counts[bucket(ns)] += 1;
        self.n += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    /// Durations counted.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The duration at quantile `q` in [0, 1] (the element of rank round((n − 1) q) in sorted
    /// order, as its bucket's middle; 1 gives the exact maximum), ns; `None` when empty.
    pub fn quantile_ns(&self, q: f64) -> Option<f64> {
        if self.n == 0 {
            return None;
        }
        if q >= 1.0 {
            return Some(self.max_ns as f64);
        }
        let rank = ((self.n - 1) as f64 * q.max(0.0)).round() as u64;
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                return Some(representative(i).min(self.max_ns as f64));
            }
        }
        Some(self.max_ns as f64)
    }

    /// p50, p99 and maximum in µs, as the run summary reports them; `None` when empty.
    pub fn stats(&self) -> Option<LockstepStats> {
        let us = |q: f64| self.quantile_ns(q).map(|ns| ns / 1e3);
        Some(LockstepStats {
            cycles: self.n,
            cycle_p50_us: us(0.5)?,
            cycle_p99_us: us(0.99)?,
            cycle_max_us: us(1.0)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_ordered_and_cover_every_value() {
        let mut last = 0;
        for v in (0..5000u64).chain([1 << 20, (1 << 20) + 1, u64::MAX / 3, u64::MAX]) {
            let b = bucket(v);
            assert!(b >= last, "bucket of {v}");
            assert!(b < BUCKETS);
            last = b;
        }
        assert_eq!(bucket(u64::MAX), BUCKETS - 1);
    }

    #[test]
    fn a_bucket_holds_its_representative_within_1_6_percent() {
        for v in [64u64, 100, 1_000, 31_500, 519_000, 2_288_000, 10_000_000_000] {
            let r = representative(bucket(v));
            assert!((r - v as f64).abs() <= v as f64 / 64.0, "{v} -> {r}");
        }
        for v in 0..64u64 {
            assert_eq!(representative(bucket(v)), v as f64);
        }
    }

    #[test]
    fn percentiles_match_the_sorted_list_within_the_bucket_width() {
        // A skewed distribution like the lockstep cycle's: most fast, a slow tail.
        let values: Vec<u64> = (0..100_000u64)
            .map(|i| 20_000 + (i * 7919) % 15_000 + if i % 97 == 0 { 400_000 + i } else { 0 })
            .collect();
        let mut times = CycleTimes::new();
        for &v in &values {
            times.record_ns(v);
        }
        let mut sorted = values.clone();
        sorted.sort_unstable();
        for q in [0.0, 0.5, 0.9, 0.99, 0.999] {
            let exact = sorted[((sorted.len() - 1) as f64 * q).round() as usize] as f64;
            let got = times.quantile_ns(q).unwrap();
            assert!((got - exact).abs() <= exact / 64.0, "q {q}: {got} vs {exact}");
        }
        assert_eq!(times.quantile_ns(1.0), Some(*sorted.last().unwrap() as f64));
        assert_eq!(times.count(), values.len() as u64);
        assert!(CycleTimes::new().stats().is_none());
    }
}
