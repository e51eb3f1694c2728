//! Drag statistics: the mean over a window with its standard error by block averaging
//! (Flyvbjerg & Petersen 1989) beside the naive σ/√n (docs/PHYSICS.md §7.1).

use serde::{Deserialize, Serialize};

/// Mean of a correlated series with two standard errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanError {
    /// Samples.
    pub n: u64,
    /// Mean.
    pub mean: f64,
    /// σ/√n, valid only for uncorrelated samples.
    pub naive_se: f64,
    /// Plateau of the blocked standard error: the largest over blockings with ≥ 16 blocks.
    pub block_se: f64,
    /// Largest value over the mean.
    pub peak_to_mean: f64,
}

/// Mean, naive and blocked standard errors of `x`. Blocking halves the series repeatedly
/// (pairwise means); the standard error of the block means grows until the blocks are longer
/// than the correlation time and then levels off; the largest value over blockings that keep
/// at least 16 blocks is reported (a conservative plateau estimate).
pub fn mean_error(x: &[f64]) -> MeanError {
    let n = x.len();
    if n == 0 {
        return MeanError {
            n: 0,
            mean: f64::NAN,
            naive_se: f64::NAN,
            block_se: f64::NAN,
            peak_to_mean: f64::NAN,
        };
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let se = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (v.len() as f64 - 1.0);
        (var / v.len() as f64).sqrt()
    };
    let naive = if n > 1 { se(x) } else { f64::NAN };
    let mut block = naive;
    let mut v: Vec<f64> = x.to_vec();
    while v.len() / 2 >= 16 {
        v = v.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        block = block.max(se(&v));
    }
    let peak = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    MeanError {
        n: n as u64,
        mean,
        naive_se: naive,
        block_se: block,
        peak_to_mean: peak / mean,
    }
}
