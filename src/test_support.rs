//! Helpers shared by the unit tests.

use crate::pose::Coords;

/// A smooth trajectory q(t) = q0 + a sin(w t + p), with exact first and second derivatives.
pub fn smooth(q0: &Coords, a: &Coords, w: &Coords, p: &Coords, t: f64) -> (Coords, Coords, Coords) {
    let mut q = [0.0; 6];
    let mut qd = [0.0; 6];
    let mut qdd = [0.0; 6];
    for i in 0..6 {
        let x = w[i] * t + p[i];
        q[i] = q0[i] + a[i] * x.sin();
        qd[i] = a[i] * w[i] * x.cos();
        qdd[i] = -a[i] * w[i] * w[i] * x.sin();
    }
    (q, qd, qdd)
}
