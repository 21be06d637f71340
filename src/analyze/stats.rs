//! Small statistics used by `analyze`: normal distribution, goodness-of-fit tests,
//! quantiles and least-squares lines. Pure functions of plain slices; each formula
//! once, with its reference.

/// Complementary error function, `erfc(x) = 1 - erf(x)`, with fractional error below
/// 1.2e-7 everywhere (Chebyshev fit of Press et al., *Numerical Recipes*, 2nd ed.,
/// §6.2, `erfcc`).
///
/// ```
/// use sparge_pipe::analyze::stats::erfc;
/// assert!((erfc(0.0) - 1.0).abs() < 1e-7);
/// assert!((erfc(1.0) - 0.157_299_207).abs() < 1e-7);
/// ```
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let ans = t * poly.exp();
    if x >= 0.0 {
        ans
    } else {
        2.0 - ans
    }
}

/// Standard normal distribution function `Φ(z) = erfc(-z/√2) / 2`.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// Normal probability density with mean `mu` and standard deviation `sigma`.
pub fn normal_pdf(x: f64, mu: f64, sigma: f64) -> f64 {
    let z = (x - mu) / sigma;
    (-0.5 * z * z).exp() / (sigma * (2.0 * std::f64::consts::PI).sqrt())
}

/// Mean and sample standard deviation (divisor `n - 1`); `None` for fewer than two
/// values.
pub fn mean_std(xs: &[f64]) -> Option<(f64, f64)> {
    let n = xs.len();
    if n < 2 {
        return None;
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    Some((mean, var.sqrt()))
}

/// Sorted copy of finite values.
pub fn sorted(xs: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

/// Empirical quantile of sorted values: the smallest value `v_k` with `k/n >= p`
/// (inverse of the empirical distribution function, Hyndman & Fan type 1).
pub fn quantile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let n = sorted.len();
    let k = ((p * n as f64).ceil() as usize).clamp(1, n);
    Some(sorted[k - 1])
}

/// Weighted version of [`quantile_sorted`]: the smallest value whose cumulative
/// weight reaches `p` times the total weight (`weights` parallel to `sorted`).
pub fn weighted_quantile_sorted(sorted: &[f64], weights: &[u32], p: f64) -> Option<f64> {
    let total: u64 = weights.iter().map(|&w| w as u64).sum();
    if total == 0 {
        return None;
    }
    let target = (p * total as f64).ceil().max(1.0) as u64;
    let mut acc = 0u64;
    for (v, &w) in sorted.iter().zip(weights) {
        acc += w as u64;
        if acc >= target {
            return Some(*v);
        }
    }
    sorted.last().copied()
}

/// Kolmogorov–Smirnov statistic `D = sup |F_n(x) - F(x)|` of a sample against a
/// distribution function `cdf`.
pub fn ks_statistic(sample: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    let s = sorted(sample);
    let n = s.len() as f64;
    let mut d: f64 = 0.0;
    for (i, &x) in s.iter().enumerate() {
        let f = cdf(x);
        d = d.max((i as f64 + 1.0) / n - f).max(f - i as f64 / n);
    }
    d
}

/// Asymptotic p-value of the Kolmogorov–Smirnov statistic `d` for a sample of `n`:
/// `Q_KS(λ) = 2 Σ_{j≥1} (-1)^{j-1} exp(-2 j² λ²)` with
/// `λ = (√n + 0.12 + 0.11/√n) d` (Stephens 1970; Numerical Recipes §14.3).
/// With parameters fitted from the same sample the value is conservative (too
/// large); prefer [`anderson_darling_normal`] for a composite normality test.
pub fn ks_p_value(d: f64, n: usize) -> f64 {
    let sn = (n as f64).sqrt();
    let lambda = (sn + 0.12 + 0.11 / sn) * d;
    if lambda < 0.2 {
        return 1.0;
    }
    let mut sum = 0.0;
    let mut sign = 1.0;
    for j in 1..=100 {
        let term = (-2.0 * (j * j) as f64 * lambda * lambda).exp();
        sum += sign * term;
        sign = -sign;
        if term < 1e-12 {
            break;
        }
    }
    (2.0 * sum).clamp(0.0, 1.0)
}

/// Anderson–Darling test of normality with mean and variance estimated from the
/// sample (case 3 of D'Agostino & Stephens, *Goodness-of-Fit Techniques*, 1986,
/// §4.8, Table 4.9): `A² = -n - (1/n) Σ (2i-1) [ln Φ(z_i) + ln(1 - Φ(z_{n+1-i}))]`,
/// modified `A*² = A² (1 + 0.75/n + 2.25/n²)`, and the table's p-value
/// approximation. Returns `(A², A*², p)`, `None` for fewer than 8 values or zero
/// spread.
pub fn anderson_darling_normal(sample: &[f64]) -> Option<(f64, f64, f64)> {
    let s = sorted(sample);
    let n = s.len();
    if n < 8 {
        return None;
    }
    let (mu, sigma) = mean_std(&s)?;
    if sigma <= 0.0 {
        return None;
    }
    let nf = n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        let zi = (s[i] - mu) / sigma;
        let zj = (s[n - 1 - i] - mu) / sigma;
        // ln Φ(z) and ln(1 - Φ(z)) = ln Φ(-z), both through erfc for accuracy in the tails.
        let ln_cdf = normal_cdf(zi).max(1e-300).ln();
        let ln_sf = normal_cdf(-zj).max(1e-300).ln();
        sum += (2.0 * i as f64 + 1.0) * (ln_cdf + ln_sf);
    }
    let a2 = -nf - sum / nf;
    let a2s = a2 * (1.0 + 0.75 / nf + 2.25 / (nf * nf));
    Some((a2, a2s, anderson_darling_p_value(a2s)))
}

/// The p-value of a modified Anderson–Darling statistic `A*²` for the composite
/// normal case: D'Agostino & Stephens' approximation (1986, Table 4.9). Its branch
/// for `A*² ≥ 0.6`, `exp(1.2937 − 5.709 A*² + 0.0186 A*⁴)`, is a parabola in the
/// exponent that turns at `A*² = 5.709 / 0.0372 ≈ 153` (p ≈ 1e-190) and climbs back
/// to 1 at about 307, which a far-from-normal sample of 1e5 exits reaches (a
/// uniform one has `A*²` ≈ 1,100). p falls with `A*²`, so it is held at the turn.
pub fn anderson_darling_p_value(a2s: f64) -> f64 {
    const TURN: f64 = 5.709 / (2.0 * 0.0186);
    let p = if a2s >= 0.6 {
        let x = a2s.min(TURN);
        (1.2937 - 5.709 * x + 0.0186 * x * x).exp()
    } else if a2s >= 0.34 {
        (0.9177 - 4.279 * a2s - 1.38 * a2s * a2s).exp()
    } else if a2s >= 0.2 {
        1.0 - (-8.318 + 42.796 * a2s - 59.938 * a2s * a2s).exp()
    } else {
        1.0 - (-13.436 + 101.14 * a2s - 223.73 * a2s * a2s).exp()
    };
    p.clamp(0.0, 1.0)
}

/// Ordinary least-squares line `y = a + b x`; returns `(a, b)`, `None` for fewer than
/// two points or no spread in x.
pub fn fit_line(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let n = x.len().min(y.len());
    if n < 2 {
        return None;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let sxx: f64 = x[..n].iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x[..n].iter().zip(&y[..n]).map(|(a, b)| (a - mx) * (b - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

/// Coefficient of determination `R² = 1 - Σ(y - ŷ)² / Σ(y - ȳ)²`.
pub fn r_squared(y: &[f64], y_hat: &[f64]) -> Option<f64> {
    let n = y.len();
    if n < 2 || y_hat.len() != n {
        return None;
    }
    let my = y.iter().sum::<f64>() / n as f64;
    let ss_tot: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let ss_res: f64 = y.iter().zip(y_hat).map(|(a, b)| (a - b).powi(2)).sum();
    (ss_tot > 0.0).then(|| 1.0 - ss_res / ss_tot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_cdf_values() {
        // Abramowitz & Stegun Table 26.1.
        assert!((normal_cdf(1.0) - 0.841_344_746).abs() < 1e-7);
        assert!((normal_cdf(-1.96) - 0.024_997_895).abs() < 1e-7);
    }

    #[test]
    fn ks_p_value_reference() {
        // Kolmogorov distribution: Q(1.36) ≈ 0.049 (the 5 % critical value).
        let n = 1_000_000;
        let d = 1.358 / (n as f64).sqrt();
        assert!((ks_p_value(d, n) - 0.05).abs() < 2e-3);
    }

    /// The table's points for `A*²` (D'Agostino & Stephens, Table 4.7, μ and σ
    /// estimated: 10 %, 5 %, 2.5 %, 1 % at 0.631, 0.752, 0.873, 1.035), and p never
    /// rising with the statistic, far out as well (it returned to 1 above A*² ≈ 307).
    #[test]
    fn anderson_darling_p_values_match_the_table_and_fall_with_the_statistic() {
        for (a2s, p) in [(0.631, 0.10), (0.752, 0.05), (0.873, 0.025), (1.035, 0.01)] {
            let got = anderson_darling_p_value(a2s);
            assert!((got - p).abs() < 0.1 * p, "p({a2s}) = {got}, table {p}");
        }
        let mut last = 1.0;
        for k in 0..=20_000 {
            let p = anderson_darling_p_value(k as f64 * 0.1);
            assert!(p <= last, "p rose to {p} at A*² = {}", k as f64 * 0.1);
            last = p;
        }
        assert!(anderson_darling_p_value(1100.0) < 1e-100);
    }

    #[test]
    fn quantile_type1() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&v, 0.5), Some(2.0));
        assert_eq!(quantile_sorted(&v, 0.51), Some(3.0));
        assert_eq!(weighted_quantile_sorted(&v, &[1, 1, 1, 1], 0.5), Some(2.0));
        assert_eq!(weighted_quantile_sorted(&v, &[0, 0, 3, 1], 0.5), Some(3.0));
    }

    #[test]
    fn line_fit() {
        let (a, b) = fit_line(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]).unwrap();
        assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
    }
}
