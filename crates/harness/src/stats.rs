//! Statistics across Monte-Carlo trials: means, percentile intervals and a seeded
//! percentile bootstrap.

use calib::stats::quantile_sorted;
use simulator::seed::splitmix64;

/// A value with a 95% interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// The point value.
    pub value: f64,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// Mean of `v` (NaN when empty; callers check emptiness first).
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// A sorted copy of `v`.
pub fn sorted(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s
}

/// Quantile `q` (R-7, numpy's default) of unsorted values.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    quantile_sorted(&sorted(v), q)
}

/// The mean across trials and the 2.5th-97.5th percentile range across trials: how much
/// one trial can vary. `None` when `v` is empty.
pub fn across(v: &[f64]) -> Option<Interval> {
    if v.is_empty() {
        return None;
    }
    let s = sorted(v);
    Some(Interval {
        value: mean(v),
        lo: quantile_sorted(&s, 0.025),
        hi: quantile_sorted(&s, 0.975),
    })
}

/// Which statistic a bootstrap interval is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// The mean.
    Mean,
    /// The median.
    Median,
    /// The 95th percentile.
    P95,
}

impl Statistic {
    /// The statistic of a sample (reordered in place).
    pub fn of(self, v: &mut [f64]) -> f64 {
        match self {
            Statistic::Mean => mean(v),
            Statistic::Median => quantile_select(v, 0.5),
            Statistic::P95 => quantile_select(v, 0.95),
        }
    }
}

/// The R-7 quantile of `v` (the value [`quantile_sorted`] gives on the sorted sample) by
/// selection, O(n) instead of a sort's O(n log n): the bootstrap's median and 95th
/// percentile are most of a large sweep's summary time. `v` is reordered.
pub fn quantile_select(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let h = q * (v.len() - 1) as f64;
    let lo = h.floor() as usize;
    let (_, at, rest) = v.select_nth_unstable_by(lo, f64::total_cmp);
    let a = *at;
    // the next order statistic is the least of the elements after position lo
    let b = rest.iter().copied().min_by(f64::total_cmp).unwrap_or(a);
    a + (h - lo as f64) * (b - a)
}

/// Bootstrap resamples used by [`bootstrap`]: 2000 puts the Monte-Carlo error of a
/// 2.5% / 97.5% percentile end at about 0.3 percentage points of coverage, well below the
/// interval's own uncertainty at the trial counts of a sweep (50-200).
pub const RESAMPLES: usize = 2000;

/// The statistic of `v` with a 95% percentile-bootstrap interval (Efron's percentile
/// method: the 2.5th and 97.5th percentiles of the statistic over [`RESAMPLES`] resamples
/// drawn with replacement). The resampling stream is SplitMix64 from `seed`, so the
/// interval is a pure function of `(v, statistic, seed)`. `None` when `v` is empty.
pub fn bootstrap(v: &[f64], stat: Statistic, seed: u64) -> Option<Interval> {
    if v.is_empty() {
        return None;
    }
    let n = v.len();
    let value = stat.of(&mut v.to_vec());
    let mut state = seed;
    let mut sample = vec![0.0; n];
    let mut stats = Vec::with_capacity(RESAMPLES);
    for _ in 0..RESAMPLES {
        for x in sample.iter_mut() {
            // Lemire's multiply-shift: an index in [0, n) from 64 random bits (bias below
            // n / 2^64, negligible).
            let i = ((splitmix64(&mut state) as u128 * n as u128) >> 64) as usize;
            *x = v[i];
        }
        stats.push(stat.of(&mut sample));
    }
    stats.sort_by(f64::total_cmp);
    Some(Interval {
        value,
        lo: quantile_sorted(&stats, 0.025),
        hi: quantile_sorted(&stats, 0.975),
    })
}

/// Each distinct item with its count, sorted by item (the termination reasons of a summary
/// row, the failure messages of a field row).
pub fn tally<K: Ord>(items: impl IntoIterator<Item = K>) -> Vec<(K, usize)> {
    let mut out: Vec<(K, usize)> = Vec::new();
    for k in items {
        match out.iter_mut().find(|x| x.0 == k) {
            Some(x) => x.1 += 1,
            None => out.push((k, 1)),
        }
    }
    out.sort();
    out
}

/// FNV-1a, 64 bits: a stable fingerprint of a plan (not cryptographic; it guards against
/// resuming into the results of a different experiment by accident).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// `x` with `sig` significant digits, for tables a person reads (CSV keeps full precision).
pub fn sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    format!("{x:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn across_matches_numpy_percentiles() {
        // numpy.percentile(range(1, 101), [2.5, 97.5]) = [3.475, 97.525]; mean 50.5.
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let a = across(&v).unwrap();
        assert_eq!(a.value, 50.5);
        assert!((a.lo - 3.475).abs() < 1e-12 && (a.hi - 97.525).abs() < 1e-12);
        assert!(across(&[]).is_none());
    }

    /// Selection gives exactly the sorted quantile (same value, bit for bit), for every
    /// length 1-40 and the quantiles the summaries use, on samples with ties.
    #[test]
    fn quantile_select_is_the_sorted_quantile() {
        let mut state = 5u64;
        for n in 1..=40usize {
            let v: Vec<f64> = (0..n)
                .map(|_| (splitmix64(&mut state) % 17) as f64 * 0.25)
                .collect();
            let sorted = super::sorted(&v);
            for q in [0.0, 0.025, 0.5, 0.95, 0.975, 1.0] {
                let mut w = v.clone();
                assert_eq!(
                    quantile_select(&mut w, q).to_bits(),
                    quantile_sorted(&sorted, q).to_bits(),
                    "n {n} q {q}"
                );
            }
        }
    }

    #[test]
    fn bootstrap_is_seeded_and_brackets_the_statistic() {
        let v: Vec<f64> = (0..50).map(|i| f64::from(i * i % 17)).collect();
        for s in [Statistic::Mean, Statistic::Median, Statistic::P95] {
            let a = bootstrap(&v, s, 42).unwrap();
            let b = bootstrap(&v, s, 42).unwrap();
            assert_eq!(a, b, "same seed, same interval");
            assert!(a.lo <= a.value && a.value <= a.hi, "{s:?}: {a:?}");
        }
        // A constant sample has a degenerate interval.
        let c = bootstrap(&[3.0; 10], Statistic::Mean, 1).unwrap();
        assert_eq!((c.lo, c.value, c.hi), (3.0, 3.0, 3.0));
    }

    #[test]
    fn bootstrap_mean_interval_has_the_textbook_width() {
        // For n = 200 draws of a uniform(0, 1) sample (sd 1/sqrt 12), the 95% interval of
        // the mean is about 2 * 1.96 * 0.2887 / sqrt(200) = 0.080 wide; the bootstrap's
        // width fluctuates by a few percent (resampling + sample sd), 20% is generous.
        let mut st = 9u64;
        let v: Vec<f64> = (0..200)
            .map(|_| (splitmix64(&mut st) >> 11) as f64 / (1u64 << 53) as f64)
            .collect();
        let a = bootstrap(&v, Statistic::Mean, 5).unwrap();
        let w = a.hi - a.lo;
        assert!((w - 0.080).abs() < 0.016, "width {w}");
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(0.039_274, 4), "0.03927");
        assert_eq!(sig(294.996_762, 4), "295.0");
        assert_eq!(sig(6.112_78, 3), "6.11");
        assert_eq!(sig(0.0, 3), "0");
    }

    #[test]
    fn tally_counts_and_sorts() {
        assert_eq!(tally(["b", "a", "b"]), vec![("a", 1), ("b", 2)]);
        assert!(tally(Vec::<u8>::new()).is_empty());
    }

    #[test]
    fn fnv_reference_values() {
        // FNV-1a 64 test vectors (Fowler/Noll/Vo reference): "" and "a".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
