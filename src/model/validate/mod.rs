//! A platform description validated into the immutable `model::Platform`: every field error
//! named at once (the `Errors` collector), the symmetric layout expanded, actuators, masses,
//! friction, gas groups, supply and bodies resolved, and the neutral pose checked to lie
//! inside every stroke and far from a singularity. Runs once per platform (presets once per
//! process), never per sample.

mod body;
mod layout;
mod leg;
mod parts;

use nalgebra::Vector3;

use crate::description::{LegDescription, PlatformDescription, PoseDescription};
use crate::ground::ceilings as c;
use crate::ground::conditioning;
use crate::ground::error::{Error, Errors, Result};
use crate::ground::pose::rotation;
use crate::model::kinematics::{self, KinematicsData};
use crate::model::{Leg, MAX_LEGS, Mobility, Platform};

pub(crate) use layout::{expand, on_circle};

impl Platform {
    /// Validate a description into a model; all problems are reported together.
    pub fn from_description(desc: &PlatformDescription) -> Result<Platform> {
        let mut errs = Errors::default();
        validate_name(&desc.name, "name", &mut errs);
        singularity_limit(desc.singularity_limit, &mut errs);
        let supply = desc
            .hydraulic_supply
            .as_ref()
            .map(|h| parts::supply(h, &mut errs));
        let gas_groups = parts::gas_groups(&desc.gas_groups, &mut errs);
        let (body, base) = parts::bodies(desc, &mut errs);
        let (leg_descs, first_explicit) = leg_descriptions(desc, &mut errs)?;
        let path = |i: usize| {
            if i < first_explicit {
                "symmetric.leg".to_string()
            } else {
                format!("legs[{}]", i - first_explicit)
            }
        };
        let mobility = desc.pivot.as_ref().and_then(|p| parts::pivot(p, &mut errs));
        let neutral = parts::neutral_pose(desc, &leg_descs, mobility.as_ref(), &mut errs);
        let legs: Vec<Leg> = leg_descs
            .iter()
            .enumerate()
            .filter_map(|(i, ld)| leg::leg(ld, i, &path(i), &gas_groups, &mut errs))
            .collect();
        errs_so_far(&mut errs)?;
        check_duplicates(&legs, &path, &mut errs);
        let mobility = mobility.unwrap_or(Mobility::Free);
        let lc = characteristic_length(desc, &legs, &mobility, &mut errs);
        errs_so_far(&mut errs)?;
        let mut model = Platform {
            name: desc.name.clone(),
            actuated: (0..legs.len()).filter(|&i| legs[i].actuated).collect(),
            legs,
            neutral,
            mobility,
            singularity_limit: desc.singularity_limit,
            characteristic_length_m: lc,
            body,
            gas_groups,
            supply,
            base,
            description: desc.clone(),
        };
        model.resolve_joint_axes(&leg_descs);
        check_neutral(&model, &path)?;
        model.description = canonical(desc, leg_descs, &model);
        Ok(model)
    }

    /// Joints without a given axis take the leg's direction at the neutral pose.
    fn resolve_joint_axes(&mut self, descs: &[LegDescription]) {
        let r0 = rotation(self.neutral[3], self.neutral[4], self.neutral[5]);
        let t0 = self.at_rest(&self.neutral).position;
        for (leg, d) in self.legs.iter_mut().zip(descs) {
            let u = (t0 + r0 * leg.platform - leg.base).normalize();
            if d.base_joint.axis.is_none() {
                leg.base_joint.axis = u;
            }
            if d.platform_joint.axis.is_none() {
                leg.platform_joint.axis = r0.transpose() * u;
            }
        }
    }
}

/// The errors collected so far, if any, as the answer.
fn errs_so_far(errs: &mut Errors) -> Result<()> {
    match std::mem::take(errs).into_error() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

fn singularity_limit(limit: f64, errs: &mut Errors) {
    if limit.is_finite() && limit <= 1.0 {
        errs.push(
            "singularity_limit",
            format!("must be greater than 1 (a condition number is at least 1), got {limit}"),
        );
    } else {
        errs.bounded("singularity_limit", limit, c::SINGULARITY_LIMIT, "");
    }
}

/// The generated legs of the symmetric layout, then the explicit ones, and where the
/// explicit ones start.
fn leg_descriptions(
    desc: &PlatformDescription,
    errs: &mut Errors,
) -> Result<(Vec<LegDescription>, usize)> {
    let mut legs = Vec::new();
    if let Some(l) = &desc.symmetric
        && layout::validate_layout(l, errs)
    {
        legs.extend(layout::expand(l));
    }
    let first_explicit = legs.len();
    legs.extend(desc.legs.iter().cloned());
    if legs.is_empty() {
        errs.push(
            "legs",
            "a platform needs legs: give `legs`, `symmetric`, or both",
        );
    }
    if legs.len() > MAX_LEGS {
        // Validation is quadratic in the legs and the check linear: refuse before either.
        return Err(Error::invalid(
            "legs",
            format!("{} legs is more than the limit of {MAX_LEGS}", legs.len()),
        ));
    }
    Ok((legs, first_explicit))
}

/// The given length, or the mean distance of the platform joints from P's origin (from the
/// pivot's centre for a pivoted platform).
fn characteristic_length(
    desc: &PlatformDescription,
    legs: &[Leg],
    mobility: &Mobility,
    errs: &mut Errors,
) -> f64 {
    let lc = match desc.characteristic_length_m {
        Some(v) => {
            errs.positive_bounded("characteristic_length_m", v, c::POSITION_M, "m");
            v
        }
        None => {
            let c = mobility.pivot().map_or(Vector3::zeros(), |p| *p.1);
            legs.iter().map(|l| (l.platform - c).norm()).sum::<f64>() / legs.len() as f64
        }
    };
    if !(lc > 1e-9) {
        errs.push(
            "characteristic_length_m",
            "the platform joints all sit at P's origin: give characteristic_length_m",
        );
    }
    lc
}

/// The neutral pose must lie inside every stroke, and be far from singular.
fn check_neutral(model: &Platform, path: &dyn Fn(usize) -> String) -> Result<()> {
    let mut errs = Errors::default();
    let m = model.at_rest(&model.neutral);
    let mut d = KinematicsData::new(model);
    kinematics::inverse(model, &m, &mut d);
    for (i, (leg, s)) in model.legs.iter().zip(&d.legs).enumerate() {
        if !(s.length >= leg.min_length_m && s.length <= leg.max_length_m) {
            errs.push(
                "neutral_pose",
                format!(
                    "leg {} ({}, {}) is {:.6} m long at the neutral pose, outside its length \
                     range [{}, {}] m",
                    i + 1,
                    leg.name,
                    path(i),
                    s.length,
                    leg.min_length_m,
                    leg.max_length_m
                ),
            );
        }
    }
    let k = model.free_count();
    if model.actuated.len() < k {
        errs.push(
            "legs",
            format!(
                "{} actuated legs cannot drive {} free degrees of freedom",
                model.actuated.len(),
                k
            ),
        );
    } else if errs.is_empty() {
        let kappa = kinematics::condition_number(model, &m, &mut d);
        if kappa > model.singularity_limit {
            errs.push(
                "neutral_pose",
                format!(
                    "the platform is singular at its neutral pose: condition number {} exceeds \
                     the limit {} (check for parallel or coincident legs)",
                    conditioning::format(kappa),
                    model.singularity_limit
                ),
            );
        }
    }
    errs.finish(())
}

/// The canonical description: every leg explicit, the neutral pose written out.
fn canonical(
    desc: &PlatformDescription,
    legs: Vec<LegDescription>,
    model: &Platform,
) -> PlatformDescription {
    let n = model.neutral;
    PlatformDescription {
        symmetric: None,
        legs,
        neutral_pose: Some(PoseDescription {
            x_m: n[0],
            y_m: n[1],
            z_m: n[2],
            roll_deg: n[3].to_degrees(),
            pitch_deg: n[4].to_degrees(),
            yaw_deg: n[5].to_degrees(),
        }),
        ..desc.clone()
    }
}

/// A caller's name: not empty, and short enough to echo in every report line.
fn validate_name(name: &str, field: &str, errs: &mut Errors) {
    if name.trim().is_empty() {
        errs.push(field, "must not be empty");
    } else if name.chars().count() > c::NAME_CHARS {
        errs.push(
            field,
            format!(
                "'{}' is longer than {} characters",
                crate::ground::error::truncate(name, c::ECHO_CHARS),
                c::NAME_CHARS
            ),
        );
    }
}

/// Two legs with the same two joint centres are one leg described twice; two legs of one
/// name would make every report ambiguous about which leg broke a limit.
fn check_duplicates(legs: &[Leg], path: &dyn Fn(usize) -> String, errs: &mut Errors) {
    const TOL_M: f64 = 1e-9;
    for i in 0..legs.len() {
        for j in 0..i {
            if legs[i].name == legs[j].name {
                errs.push(
                    format!("{}.name", path(i)),
                    format!(
                        "leg {} is named '{}' like leg {}: every leg needs a name of its own",
                        i + 1,
                        crate::ground::error::truncate(&legs[i].name, c::ECHO_CHARS),
                        j + 1
                    ),
                );
            }
            if (legs[i].base - legs[j].base).norm() < TOL_M
                && (legs[i].platform - legs[j].platform).norm() < TOL_M
            {
                errs.push(
                    format!("{}.base_joint_m", path(i)),
                    format!(
                        "leg {} ({}) has the same base and platform joints as leg {} ({}): \
                         coincident legs",
                        i + 1,
                        legs[i].name,
                        j + 1,
                        legs[j].name
                    ),
                );
            }
        }
    }
}
