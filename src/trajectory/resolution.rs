//! The step a sampled channel's values are rounded to: a console export written with 4
//! decimals has a resolution of 1e-4 of its unit.

/// Most decimals looked for: finer steps than 1e-9 of the unit are not told apart from
/// full-precision numbers.
const MAX_DECIMALS: i32 = 9;
/// How close to a whole multiple of the step a value must be, in steps.
const ON_GRID: f64 = 1e-6;
/// Share of values that must lie on a non-decimal grid for it to count.
const ON_GRID_SHARE: f64 = 0.99;

/// The step the values are rounded to, in their unit: the coarsest decimal step 10^-k every
/// value is a whole multiple of (or a whole multiple of it that every value lies on, such
/// as 0.5 mm on a 0.1 mm grid), else the smallest change between neighbours when nearly
/// every value is a whole multiple of it (binary or encoder steps), else 0 (no grid found,
/// or the channel never moves).
pub(crate) fn resolution(x: &[f64]) -> f64 {
    let Some(&first) = x.first() else {
        return 0.0;
    };
    if x.iter().all(|&v| v == first) {
        return 0.0;
    }
    for k in 0..=MAX_DECIMALS {
        let step = 10f64.powi(-k);
        if x.iter().all(|&v| on_grid(v, step)) {
            return coarser(x, step);
        }
    }
    let step = common_step(x);
    let on = x.iter().filter(|&&v| on_grid(v - first, step)).count();
    if step > 0.0 && on as f64 >= ON_GRID_SHARE * x.len() as f64 {
        step
    } else {
        0.0
    }
}

/// A whole multiple of the decimal `step` that every value lies on too (a 0.5 mm grid is on
/// the 0.1 mm one as well), or `step`.
fn coarser(x: &[f64], step: f64) -> f64 {
    let g = common_step(x);
    let n = (g / step).round();
    let first = x[0];
    let whole = n >= 2.0 && (g / step - n).abs() <= ON_GRID;
    if whole && x.iter().all(|&v| on_grid(v - first, g)) {
        g
    } else {
        step
    }
}

/// The largest step every change between neighbours is a whole multiple of (a float
/// Euclid, to a millionth of the step), or 0 when it falls below 1e-12 of the values.
fn common_step(x: &[f64]) -> f64 {
    let scale = x
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let mut g = 0.0f64;
    for w in x.windows(2) {
        let d = (w[1] - w[0]).abs();
        if d == 0.0 {
            continue;
        }
        g = if g == 0.0 { d } else { euclid(g, d) };
        if g < 1e-12 * scale {
            return 0.0;
        }
    }
    g
}

/// gcd(a, b) of two positive floats, remainders below a millionth of the smaller taken as 0.
fn euclid(a: f64, b: f64) -> f64 {
    let (mut a, mut b) = (a.max(b), a.min(b));
    let tol = 1e-6 * b;
    while b > tol {
        let r = a % b;
        let r = if b - r <= tol { 0.0 } else { r };
        (a, b) = (b, r);
    }
    a
}

fn on_grid(v: f64, step: f64) -> bool {
    let m = v / step;
    m.abs() < 1e13 && (m - m.round()).abs() <= ON_GRID
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_decimal_steps() {
        let x: Vec<f64> = (0..1000)
            .map(|i| ((0.3 * (i as f64 * 1e-3).sin()) * 1e4).round() / 1e4)
            .collect();
        assert_eq!(resolution(&x), 1e-4);
        let mm: Vec<f64> = (0..100).map(|i| (i as f64 * 0.37).round() * 1e-3).collect();
        assert_eq!(resolution(&mm), 1e-3);
        // Whole numbers moving in fives are on a grid of 5.
        let fives: Vec<f64> = (0..100).map(|i| (i * 5) as f64).collect();
        assert_eq!(resolution(&fives), 5.0);
        let whole: Vec<f64> = (0..100).map(|i| (i * 3 % 7) as f64).collect();
        assert_eq!(resolution(&whole), 1.0);
    }

    /// A 0.5 mm or 0.25 mm grid (written with 4 decimals, so on the 0.1 mm one too) and a
    /// 1/1024 m encoder step.
    #[test]
    fn finds_grids_coarser_than_their_decimals() {
        let on = |q: f64| -> Vec<f64> {
            (0..2000)
                .map(|i| (0.2 * (i as f64 * 1e-3).sin() / q).round() * q)
                .collect()
        };
        for q in [5e-4, 2.5e-4, 2f64.powi(-10)] {
            let r = resolution(&on(q));
            assert!((r - q).abs() < 1e-9 * q, "{q}: {r}");
        }
        // Written to 4 decimals: values like 0.0005 are decimal text too.
        let text: Vec<f64> = on(5e-4)
            .iter()
            .map(|v| format!("{v:.4}").parse().unwrap())
            .collect();
        assert!((resolution(&text) - 5e-4).abs() < 1e-12);
    }

    #[test]
    fn finds_binary_steps_and_no_grid_in_full_precision() {
        let q = 2f64.powi(-16);
        let x: Vec<f64> = (0..1000)
            .map(|i| ((i as f64 * 1e-3).sin() / q).round() * q)
            .collect();
        assert_eq!(resolution(&x), q);
        let full: Vec<f64> = (0..1000).map(|i| (i as f64 * 1e-3).sin()).collect();
        assert_eq!(resolution(&full), 0.0);
        assert_eq!(resolution(&[0.5; 10]), 0.0);
    }
}
