//! Wrenches on the payload: the constant or sampled external wrench (checked, and read at a
//! time), and the Newton-Euler wrench a rigid body fixed to P needs.

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::description::{WrenchDescription, WrenchSeries};
use crate::ground::ceilings as c;
use crate::ground::error::{Error, Errors, Result};
use crate::ground::pose::Motion;
use crate::model::Body;

impl WrenchDescription {
    /// Every component finite and within the ceilings (force, moment, position).
    pub(crate) fn validate(&self, field: &str, e: &mut Errors) {
        e.bounded3(&format!("{field}.force_n"), self.force_n, c::FORCE_N, "N");
        e.bounded3(
            &format!("{field}.moment_n_m"),
            self.moment_n_m,
            c::MOMENT_N_M,
            "N m",
        );
        e.bounded3(
            &format!("{field}.point_m"),
            self.point_m,
            c::POSITION_M,
            "m",
        );
    }
}

impl WrenchSeries {
    /// Check lengths, order and values; at most `max` samples.
    pub(crate) fn validate(&self, field: &str, max: usize) -> Result<()> {
        let n = self.time_s.len();
        if n > max {
            return Err(Error::TooLarge(crate::FieldError::new(
                format!("{field}.time_s"),
                format!("{n} samples is more than the limit of {max}"),
            )));
        }
        let mut e = Errors::default();
        if n == 0 {
            e.push(format!("{field}.time_s"), "needs at least one sample");
        }
        if self.force_n.len() != n {
            e.push(
                format!("{field}.force_n"),
                format!("needs one force per time: {} for {n}", self.force_n.len()),
            );
        }
        if !self.moment_n_m.is_empty() && self.moment_n_m.len() != n {
            e.push(
                format!("{field}.moment_n_m"),
                format!(
                    "needs one moment per time, or none: {} for {n}",
                    self.moment_n_m.len()
                ),
            );
        }
        e.bounded3(
            &format!("{field}.point_m"),
            self.point_m,
            c::POSITION_M,
            "m",
        );
        for (i, t) in self.time_s.iter().enumerate() {
            let f = format!("{field}.time_s[{i}]");
            if !e.bounded(&f, *t, c::TIME_S, "s") {
                break;
            }
            if i > 0 && !(*t > self.time_s[i - 1]) {
                e.push(f, format!("times must strictly increase, got {t}"));
                break;
            }
        }
        for (name, v, ceiling, unit) in [
            ("force_n", &self.force_n, c::FORCE_N, "N"),
            ("moment_n_m", &self.moment_n_m, c::MOMENT_N_M, "N m"),
        ] {
            // The first bad sample is enough to name.
            let before = e.len();
            for (i, x) in v.iter().enumerate() {
                if !e.bounded3(&format!("{field}.{name}[{i}]"), *x, ceiling, unit)
                    || e.len() > before
                {
                    break;
                }
            }
        }
        e.finish(())
    }

    /// The wrench at time `t`; `cursor` remembers the last interval (times come in order).
    #[inline]
    pub fn at(&self, t: f64, cursor: &mut usize) -> WrenchDescription {
        let n = self.time_s.len();
        if *cursor >= n || self.time_s[*cursor] > t {
            *cursor = 0;
        }
        while *cursor + 1 < n && self.time_s[*cursor + 1] <= t {
            *cursor += 1;
        }
        let k = *cursor;
        let (wt, k1) = if k + 1 < n && t > self.time_s[k] {
            (
                (t - self.time_s[k]) / (self.time_s[k + 1] - self.time_s[k]),
                k + 1,
            )
        } else {
            (0.0, k)
        };
        let lerp = |v: &[[f64; 3]]| -> [f64; 3] {
            if v.is_empty() {
                return [0.0; 3];
            }
            std::array::from_fn(|j| v[k][j] + wt * (v[k1][j] - v[k][j]))
        };
        WrenchDescription {
            force_n: lerp(&self.force_n),
            moment_n_m: lerp(&self.moment_n_m),
            point_m: self.point_m,
        }
    }
}

/// [a; b] as one six-vector (force and moment, or a unit wrench).
pub(crate) fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// The wrench (at P's origin, in B) a rigid body fixed to P needs to follow motion `m` under
/// gravity `g` and the external wrench `ext` on it (Newton-Euler): F = m (a_c - g) - F_ext,
/// M = I alpha + omega x I omega + (R c) x m (a_c - g) - (R p_ext) x F_ext - M_ext.
pub(crate) fn body_wrench(
    b: &Body,
    gravity: &Vector3<f64>,
    ext: &WrenchDescription,
    m: &Motion,
) -> Vector6<f64> {
    let c = m.rotation * b.com;
    let w = m.angular_velocity;
    let a_c = m.acceleration + m.angular_acceleration.cross(&c) + w.cross(&w.cross(&c));
    let inertia: Matrix3<f64> = m.rotation * b.inertia * m.rotation.transpose();
    let force = (a_c - gravity) * b.mass_kg;
    let moment = inertia * m.angular_acceleration + w.cross(&(inertia * w)) + c.cross(&force);
    let fe = Vector3::from(ext.force_n);
    let pe = m.rotation * Vector3::from(ext.point_m);
    stack(
        &(force - fe),
        &(moment - pe.cross(&fe) - Vector3::from(ext.moment_n_m)),
    )
}
