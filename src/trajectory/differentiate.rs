//! Derivatives of sampled data on an uneven time grid.
//!
//! The scheme: the derivatives of the quadratic through each three consecutive samples
//! (three-point Lagrange). Interior, with h1 = t_i - t_{i-1}, h2 = t_{i+1} - t_i:
//!   f'_i  = -h2/(h1 (h1+h2)) f_{i-1} + (h2-h1)/(h1 h2) f_i + h1/(h2 (h1+h2)) f_{i+1}
//!   f''_i = 2 [f_{i-1}/(h1 (h1+h2)) - f_i/(h1 h2) + f_{i+1}/(h2 (h1+h2))]
//! and at the two ends the same quadratics evaluated at the end point. Both are exact for
//! quadratics; f' is second-order accurate everywhere, f'' second-order in the interior on an
//! even grid and first-order otherwise. Requires at least three samples.

use crate::ground::pose::Coords;

/// Weights (w_prev, w_mid, w_next) of the first derivative of the quadratic through
/// (t0, t1, t2) evaluated at `at` in {0, 1, 2}.
fn first_weights(t: [f64; 3], at: usize) -> [f64; 3] {
    let (h1, h2) = (t[1] - t[0], t[2] - t[1]);
    let s = h1 + h2;
    match at {
        0 => [-(2.0 * h1 + h2) / (h1 * s), s / (h1 * h2), -h1 / (h2 * s)],
        1 => [-h2 / (h1 * s), (h2 - h1) / (h1 * h2), h1 / (h2 * s)],
        _ => [h2 / (h1 * s), -s / (h1 * h2), (2.0 * h2 + h1) / (h2 * s)],
    }
}

/// Weights of the (constant) second derivative of the quadratic through (t0, t1, t2).
fn second_weights(t: [f64; 3]) -> [f64; 3] {
    let (h1, h2) = (t[1] - t[0], t[2] - t[1]);
    let s = h1 + h2;
    [2.0 / (h1 * s), -2.0 / (h1 * h2), 2.0 / (h2 * s)]
}

/// The window of three samples used at sample i, and i's place in it.
fn window(i: usize, n: usize) -> (usize, usize) {
    match i {
        0 => (0, 0),
        _ if i == n - 1 => (n - 3, 2),
        _ => (i - 1, 1),
    }
}

fn apply(w: [f64; 3], f: &[Coords], start: usize) -> Coords {
    std::array::from_fn(|k| w[0] * f[start][k] + w[1] * f[start + 1][k] + w[2] * f[start + 2][k])
}

/// First derivative of `f` sampled at `t` (n >= 3, t strictly increasing).
pub fn first(t: &[f64], f: &[Coords], out: &mut Vec<Coords>) {
    let n = t.len();
    out.clear();
    out.extend((0..n).map(|i| {
        let (s, at) = window(i, n);
        apply(first_weights([t[s], t[s + 1], t[s + 2]], at), f, s)
    }));
}

/// Second derivative of `f` sampled at `t` (n >= 3, t strictly increasing).
pub fn second(t: &[f64], f: &[Coords], out: &mut Vec<Coords>) {
    let n = t.len();
    out.clear();
    out.extend((0..n).map(|i| {
        let (s, _) = window(i, n);
        apply(second_weights([t[s], t[s + 1], t[s + 2]]), f, s)
    }));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both derivatives are exact for a quadratic on an uneven grid, ends included.
    #[test]
    fn exact_for_quadratics_on_uneven_grid() {
        let t = [0.0, 0.1, 0.25, 0.3, 0.7, 0.71, 1.0];
        let f: Vec<Coords> = t
            .iter()
            .map(|&x| [3.0 * x * x - x + 2.0, -x * x, x, 1.0, 0.0, 5.0 * x * x])
            .collect();
        let (mut d1, mut d2) = (Vec::new(), Vec::new());
        first(&t, &f, &mut d1);
        second(&t, &f, &mut d2);
        for (i, &x) in t.iter().enumerate() {
            assert!(
                (d1[i][0] - (6.0 * x - 1.0)).abs() < 1e-10,
                "{i}: {}",
                d1[i][0]
            );
            assert!((d1[i][1] + 2.0 * x).abs() < 1e-10);
            assert!((d1[i][2] - 1.0).abs() < 1e-10);
            assert!(d1[i][3].abs() < 1e-10);
            assert!((d2[i][0] - 6.0).abs() < 1e-8, "{i}: {}", d2[i][0]);
            assert!((d2[i][5] - 10.0).abs() < 1e-8);
        }
    }

    /// On a smooth non-polynomial signal the interior error falls as h^2.
    #[test]
    fn second_order_convergence() {
        let err = |n: usize| {
            let t: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
            let f: Vec<Coords> = t
                .iter()
                .map(|&x| [x.sin(), 0.0, 0.0, 0.0, 0.0, 0.0])
                .collect();
            let mut d = Vec::new();
            first(&t, &f, &mut d);
            (1..n - 1)
                .map(|i| (d[i][0] - t[i].cos()).abs())
                .fold(0.0, f64::max)
        };
        let ratio = err(101) / err(201);
        assert!((3.5..4.5).contains(&ratio), "ratio {ratio}");
    }
}
