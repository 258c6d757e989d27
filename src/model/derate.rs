//! Request-level derating of a platform's limits: a what-if ("does it pass with 10 % less
//! speed?") without editing the description. The derated platform is another validated
//! model; every analysis reads its limits as it reads the described ones.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::Platform;
use crate::ground::error::{Errors, Result};

/// How much to take off the described limits (`options.derate`). Every field is optional.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Derate {
    /// Stroke kept free at each end of every leg, beyond its described margins (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke_m: Option<f64>,
    /// Factor on every leg's speed limit, in (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Factor on every leg's acceleration limit, in (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<f64>,
    /// Factor on every actuator's push and pull capacity (and force-speed curve), in (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<f64>,
    /// Taken off every monitored joint-angle limit (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_angle_deg: Option<f64>,
}

impl Derate {
    /// Factors in (0, 1] (derating never raises a limit), amounts finite and >= 0.
    fn validate(&self, field: &str, errors: &mut Errors) {
        for (name, f) in [
            ("speed", self.speed),
            ("acceleration", self.acceleration),
            ("force", self.force),
        ] {
            let Some(f) = f else { continue };
            if !(f > 0.0 && f <= 1.0) {
                errors.push(
                    format!("{field}.{name}"),
                    format!("must be a factor in (0, 1] (derating never raises a limit), got {f}"),
                );
            }
        }
        for (name, v) in [
            ("stroke_m", self.stroke_m),
            ("joint_angle_deg", self.joint_angle_deg),
        ] {
            if let Some(v) = v {
                errors.non_negative(&format!("{field}.{name}"), v);
            }
        }
    }
}

impl Platform {
    /// This platform with the limits `d` takes off; errors name fields under `field`.
    pub fn derated(&self, d: &Derate, field: &str) -> Result<Platform> {
        let mut errors = Errors::default();
        d.validate(field, &mut errors);
        std::mem::take(&mut errors).finish(())?;
        let mut p = self.clone();
        let angle = d.joint_angle_deg.unwrap_or(0.0).to_radians();
        for leg in &mut p.legs {
            let s = d.stroke_m.unwrap_or(0.0);
            let (lo, hi) = leg.usable_stroke_m;
            leg.usable_stroke_m = (lo + s, hi - s);
            leg.stroke_margin_retracted_m += s;
            leg.stroke_margin_extended_m += s;
            if lo + s >= hi - s && errors.is_empty() {
                errors.push(
                    format!("{field}.stroke_m"),
                    format!(
                        "leaves leg {} no usable stroke (its usable stroke is {:.4} m)",
                        leg.name,
                        hi - lo
                    ),
                );
            }
            leg.max_speed_m_s *= d.speed.unwrap_or(1.0);
            leg.max_acceleration_m_s2 *= d.acceleration.unwrap_or(1.0);
            if let Some(f) = d.force {
                leg.actuator.capacity = leg
                    .actuator
                    .capacity
                    .map(|(push, pull)| (push * f, pull * f));
                leg.actuator
                    .speed_curve
                    .iter_mut()
                    .for_each(|pt| pt[1] *= f);
            }
            for joint in [&mut leg.base_joint, &mut leg.platform_joint] {
                let Some(max) = joint.max_angle_rad.filter(|_| angle > 0.0) else {
                    continue;
                };
                if max - angle <= 0.0 {
                    errors.push(
                        format!("{field}.joint_angle_deg"),
                        format!(
                            "leaves a joint of leg {} no angle (its limit is {:.3} deg)",
                            leg.name,
                            max.to_degrees()
                        ),
                    );
                    continue;
                }
                joint.max_angle_rad = Some(max - angle);
                joint.max_angle_cos = (max - angle).cos();
            }
        }
        errors.finish(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets;

    fn six_by_three() -> Platform {
        presets::get("hexapod-6x3").unwrap().clone()
    }

    #[test]
    fn no_derating_is_the_same_platform() {
        let p = six_by_three();
        let q = p.derated(&Derate::default(), "derate").unwrap();
        for (a, b) in p.legs.iter().zip(&q.legs) {
            assert_eq!(a, b);
        }
    }

    #[test]
    fn each_limit_comes_down_by_what_was_asked() {
        let p = six_by_three();
        let d = Derate {
            stroke_m: Some(0.01),
            speed: Some(0.9),
            acceleration: Some(0.5),
            force: Some(0.8),
            joint_angle_deg: None,
        };
        let q = p.derated(&d, "derate").unwrap();
        for (a, b) in p.legs.iter().zip(&q.legs) {
            assert_eq!(b.usable_stroke_m.0, a.usable_stroke_m.0 + 0.01);
            assert_eq!(b.usable_stroke_m.1, a.usable_stroke_m.1 - 0.01);
            assert_eq!(b.max_speed_m_s, a.max_speed_m_s * 0.9);
            assert_eq!(b.max_acceleration_m_s2, a.max_acceleration_m_s2 * 0.5);
            assert_eq!(
                b.actuator.capacity,
                a.actuator.capacity.map(|(u, l)| (u * 0.8, l * 0.8))
            );
        }
    }

    #[test]
    fn a_derating_that_raises_or_empties_a_limit_is_refused_by_field() {
        let p = six_by_three();
        let refused = |d: Derate| p.derated(&d, "options.derate").unwrap_err().to_string();
        let e = refused(Derate {
            speed: Some(1.2),
            force: Some(0.0),
            ..Default::default()
        });
        assert!(e.contains("options.derate.speed"), "{e}");
        assert!(e.contains("options.derate.force"), "{e}");
        let e = refused(Derate {
            stroke_m: Some(10.0),
            ..Default::default()
        });
        assert!(
            e.contains("options.derate.stroke_m") && e.contains("no usable stroke"),
            "{e}"
        );
        let e = refused(Derate {
            joint_angle_deg: Some(-1.0),
            ..Default::default()
        });
        assert!(e.contains("options.derate.joint_angle_deg"), "{e}");
    }
}
