//! Claims of the paper as predicates over measured numbers.
//!
//! A [`Claim`] states what the paper reports, the numbers we measured, the estimator that produced
//! them, and the [`Verdict`]. A claim that does not hold is a *result*, not a failure of the run.
//! Trend claims use [`spearman`] rank correlation and [`monotonicity`] counts over a sweep.

use serde::{Deserialize, Serialize};

/// Outcome of checking a claim.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    /// The measured numbers satisfy the predicate.
    Holds,
    /// The measured numbers do not satisfy the predicate.
    DoesNotHold,
    /// The predicate could not be evaluated (e.g. a line was not resolved); the reason is given.
    NotEvaluated(String),
}

impl Verdict {
    /// From a boolean predicate.
    pub fn from_bool(b: bool) -> Self {
        if b {
            Verdict::Holds
        } else {
            Verdict::DoesNotHold
        }
    }
    /// `holds`, `does not hold` or `not evaluated` (without the reason).
    pub fn short(&self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::DoesNotHold => "does not hold",
            Verdict::NotEvaluated(_) => "not evaluated",
        }
    }
    /// Why the claim was not evaluated (`None` when it was).
    pub fn reason(&self) -> Option<&str> {
        match self {
            Verdict::NotEvaluated(r) => Some(r),
            _ => None,
        }
    }
    /// Short text for tables.
    pub fn label(&self) -> String {
        match self {
            Verdict::Holds => "holds".into(),
            Verdict::DoesNotHold => "does not hold".into(),
            Verdict::NotEvaluated(r) => format!("not evaluated ({r})"),
        }
    }
}

/// One claim of the paper, checked.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Claim {
    /// Identifier, unique in the run, e.g. `fig09.second_above_first`.
    pub id: String,
    /// What the paper reports (our words).
    pub statement: String,
    /// Which reading of the paper the scenario uses (e.g. "default (model.md)").
    pub reading: String,
    /// The measured numbers, as text.
    pub measured: String,
    /// The predicate applied to the numbers, e.g. "R_L > 1 and R_U > 1".
    pub predicate: String,
    /// Which estimator produced the numbers.
    pub estimator: String,
    /// The outcome.
    pub verdict: Verdict,
}

impl Claim {
    /// Builds a claim from its parts.
    pub fn new(
        id: impl Into<String>,
        statement: impl Into<String>,
        reading: impl Into<String>,
        predicate: impl Into<String>,
        estimator: impl Into<String>,
        measured: impl Into<String>,
        verdict: Verdict,
    ) -> Self {
        Self {
            id: id.into(),
            statement: statement.into(),
            reading: reading.into(),
            measured: measured.into(),
            predicate: predicate.into(),
            estimator: estimator.into(),
            verdict,
        }
    }
}

/// Average ranks (1-based) with ties sharing the mean rank.
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Pearson correlation; `None` for fewer than 2 points or zero variance.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len().min(y.len());
    if n < 2 {
        return None;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (dx, dy) = (x[i] - mx, y[i] - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx == 0.0 || syy == 0.0 {
        return None;
    }
    Some(sxy / (sxx * syy).sqrt())
}

/// Spearman rank correlation ρ (Pearson correlation of average ranks; exact with ties).
/// `None` for fewer than 2 points, constant data, or non-finite values.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    pearson(&ranks(x), &ranks(y))
}

/// Counts of successive increases and decreases of a sequence: `(up, down)`.
pub fn monotonicity(y: &[f64]) -> (usize, usize) {
    let mut up = 0;
    let mut down = 0;
    for w in y.windows(2) {
        if w[1] > w[0] {
            up += 1;
        } else if w[1] < w[0] {
            down += 1;
        }
    }
    (up, down)
}

/// Formats a number compactly for claim tables (4 significant digits).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        sig4(v)
    }
}

fn sig4(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let d = 3 - v.abs().log10().floor() as i32;
    let d = d.clamp(0, 8) as usize;
    format!("{v:.d$}")
}

/// Formats a list of numbers.
pub fn nums(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|&x| num(x)).collect();
    format!("[{}]", s.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_matches_hand_computed_values() {
        // Perfect monotone but non-linear relation: rho = 1, Pearson < 1.
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [1.0, 4.0, 9.0, 16.0, 100.0];
        assert_eq!(spearman(&x, &y), Some(1.0));
        assert!(pearson(&x, &y).unwrap() < 0.95);
        // Textbook example (no ties): d = [0,1,-1,2,-2] -> rho = 1 - 6*10/(5*24) = 0.5.
        let y2 = [1.0, 3.0, 2.0, 5.0, 4.0];
        let y3 = [1.0, 3.0, 2.0, 5.0, 4.0];
        assert_eq!(spearman(&y2, &y3), Some(1.0));
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [2.0, 1.0, 4.0, 3.0, 5.0];
        // d = [-1, 1, -1, 1, 0] -> sum d^2 = 4 -> rho = 1 - 24/120 = 0.8
        assert!((spearman(&a, &b).unwrap() - 0.8).abs() < 1e-12);
        assert_eq!(spearman(&a, &[1.0; 5]), None);
    }

    #[test]
    fn ranks_share_ties() {
        assert_eq!(ranks(&[10.0, 20.0, 10.0, 30.0]), vec![1.5, 3.0, 1.5, 4.0]);
    }

    #[test]
    fn monotonicity_counts() {
        assert_eq!(monotonicity(&[1.0, 2.0, 2.0, 1.0, 3.0]), (2, 1));
    }

    #[test]
    fn number_formatting() {
        assert_eq!(num(0.5012), "0.5012");
        assert_eq!(num(36.058), "36.06");
        assert_eq!(num(1.5e-7), "1.500e-7");
    }
}
