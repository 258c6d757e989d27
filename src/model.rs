//! The validated, immutable platform model (Pinocchio's Model). Built once from a
//! `PlatformDescription`; every computation reads it and none changes it.

use nalgebra::Vector3;

use crate::ceilings as c;
use crate::conditioning;
use crate::description::*;
use crate::error::{Error, Errors, FieldError, Result};
use crate::kinematics::{self, KinematicsData};
use crate::layout;
use crate::pose::{Coords, Motion, rotation};

/// Most legs a platform may have (a 6x3 hexapod has 9; redundant machines a few more).
pub const MAX_LEGS: usize = 64;

/// A leg-end joint, ready for the hot loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub kind: JointKind,
    /// Unit reference axis (in B for a base joint, in P for a platform joint).
    pub axis: Vector3<f64>,
    /// Largest allowed angle to the reference axis (rad), if monitored.
    pub max_angle_rad: Option<f64>,
}

/// One validated leg. Lengths are between joint centres.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    pub name: String,
    /// b_i in B (m).
    pub base: Vector3<f64>,
    /// p_i in P (m).
    pub platform: Vector3<f64>,
    pub min_length_m: f64,
    pub max_length_m: f64,
    /// Stroke kept free at the retracted end (m).
    pub stroke_margin_retracted_m: f64,
    /// Stroke kept free at the extended end (m).
    pub stroke_margin_extended_m: f64,
    pub max_speed_m_s: f64,
    pub max_acceleration_m_s2: f64,
    pub base_joint: Joint,
    pub platform_joint: Joint,
    /// Driven (counts towards the DOF and the singularity check) or passive (gas spring).
    pub actuated: bool,
    pub actuator: Option<ActuatorDescription>,
    pub mass: Option<LegMassDescription>,
    pub friction: Option<FrictionDescription>,
}

impl Leg {
    /// Full mechanical stroke (m).
    pub fn stroke_m(&self) -> f64 {
        self.max_length_m - self.min_length_m
    }

    /// Push and pull capacity (N) of the actuator block (BRIEF section 5), when it has one:
    /// hydraulic F_push = p_s A_bore - p_t A_annulus, F_pull = p_s A_annulus - p_t A_bore;
    /// pneumatic likewise with head and rod areas and the exhaust pressure; electric and given
    /// directly. Gas springs have none (their force follows from the pose).
    pub fn capacity_n(&self) -> Option<(f64, f64)> {
        // Supply on the push (pull) side, return on the other: p_s A_1 - p_r A_2 and back.
        let two_chamber = |p_s: f64, a_push: f64, p_r: f64, a_pull: f64| {
            Some((p_s * a_push - p_r * a_pull, p_s * a_pull - p_r * a_push))
        };
        match self.actuator.as_ref()? {
            ActuatorDescription::Hydraulic {
                bore_area_m2,
                annulus_area_m2,
                supply_pressure_pa,
                tank_pressure_pa,
                ..
            } => two_chamber(
                *supply_pressure_pa,
                *bore_area_m2,
                *tank_pressure_pa,
                *annulus_area_m2,
            ),
            ActuatorDescription::Pneumatic {
                head_area_m2,
                rod_area_m2,
                supply_pressure_pa,
                exhaust_pressure_pa,
            } => two_chamber(
                *supply_pressure_pa,
                *head_area_m2,
                *exhaust_pressure_pa,
                *rod_area_m2,
            ),
            ActuatorDescription::Electric {
                max_push_n,
                max_pull_n,
                ..
            }
            | ActuatorDescription::Given {
                max_push_n,
                max_pull_n,
            } => Some((*max_push_n, *max_pull_n)),
            ActuatorDescription::GasSpring { .. } => None,
        }
    }

    /// Push and pull capacity (N) at leg rate `rate` (m/s): `capacity_n` capped by an
    /// electric actuator's force-speed curve.
    #[inline]
    pub fn capacity_at(&self, rate: f64) -> Option<(f64, f64)> {
        let (push, pull) = self.capacity_n()?;
        match &self.actuator {
            Some(ActuatorDescription::Electric {
                force_speed_curve: c,
                ..
            }) if !c.is_empty() => {
                let cap = curve_at(c, rate.abs());
                Some((push.min(cap), pull.min(cap)))
            }
            _ => Some((push, pull)),
        }
    }

    /// Whether the capacity depends on speed.
    pub fn speed_dependent(&self) -> bool {
        matches!(&self.actuator, Some(ActuatorDescription::Electric { force_speed_curve, .. }) if !force_speed_curve.is_empty())
    }

    /// `capacity_at(rate)` for a leg whose capacity depends on speed; None for the others,
    /// whose constant `capacity_n` holds.
    #[inline]
    pub fn derated_capacity(&self, rate: f64) -> Option<(f64, f64)> {
        if self.speed_dependent() {
            self.capacity_at(rate)
        } else {
            None
        }
    }

    /// Usable stroke range [margin_retracted, stroke - margin_extended] (m).
    pub fn usable_stroke_m(&self) -> (f64, f64) {
        (
            self.stroke_margin_retracted_m,
            self.stroke_m() - self.stroke_margin_extended_m,
        )
    }
}

/// How the platform may move.
#[derive(Debug, Clone, PartialEq)]
pub enum Mobility {
    /// Six degrees of freedom.
    Free,
    /// One platform point fixed to the base by a universal or spherical joint.
    Pivot {
        kind: PivotKind,
        center_base: Vector3<f64>,
        center_platform: Vector3<f64>,
    },
}

/// The validated platform.
#[derive(Debug, Clone)]
pub struct Platform {
    pub name: String,
    pub legs: Vec<Leg>,
    /// Indices of the actuated legs.
    pub actuated: Vec<usize>,
    /// Neutral pose, absolute generalised coordinates (m, rad).
    pub neutral: Coords,
    pub mobility: Mobility,
    pub singularity_limit: f64,
    pub characteristic_length_m: f64,
    /// The description with every generated leg written out.
    pub description: PlatformDescription,
}

impl Platform {
    /// Which of the six coordinates the caller may move.
    pub fn free_dofs(&self) -> [bool; 6] {
        match &self.mobility {
            Mobility::Free => [true; 6],
            Mobility::Pivot {
                kind: PivotKind::Universal,
                ..
            } => [false, false, false, true, true, false],
            Mobility::Pivot {
                kind: PivotKind::Spherical,
                ..
            } => [false, false, false, true, true, true],
        }
    }

    /// Number of free coordinates.
    pub fn free_count(&self) -> usize {
        self.free_dofs().iter().filter(|f| **f).count()
    }

    /// The motion state of coordinates and derivatives; a pivot imposes the translation.
    pub fn motion(&self, q: &Coords, qd: &Coords, qdd: &Coords) -> Motion {
        let mut m = Motion::from_coords(q, qd, qdd);
        if let Mobility::Pivot {
            center_base,
            center_platform,
            ..
        } = &self.mobility
        {
            m.pin(center_base, center_platform);
        }
        m
    }

    /// Unit axes (in B) spanning the pivot's angular velocities, and how many there are (none
    /// for a free platform). An array, not a vector: the hot loop calls this per sample.
    pub fn pivot_axes(&self, m: &Motion) -> ([Vector3<f64>; 3], usize) {
        match &self.mobility {
            Mobility::Free => ([Vector3::zeros(); 3], 0),
            Mobility::Pivot {
                kind: PivotKind::Universal,
                ..
            } => {
                // omega = pitch' y + roll' Ry(pitch) x: the second column of R is not it,
                // but R x with yaw = 0 is Ry(pitch) x (Rx leaves x alone).
                let x = m.rotation * Vector3::x();
                ([x, Vector3::y(), Vector3::zeros()], 2)
            }
            Mobility::Pivot {
                kind: PivotKind::Spherical,
                ..
            } => ([Vector3::x(), Vector3::y(), Vector3::z()], 3),
        }
    }

    /// Scaled-Jacobian condition number at a pose at rest.
    pub fn condition_number_at(&self, q: &Coords) -> f64 {
        let m = self.motion(q, &[0.0; 6], &[0.0; 6]);
        let mut d = KinematicsData::new(self);
        kinematics::inverse(self, &m, &mut d);
        kinematics::condition_number(self, &m, &mut d)
    }

    /// Validate a description into a model; all problems are reported together.
    pub fn from_description(desc: &PlatformDescription) -> Result<Platform> {
        let mut errs = Errors::default();
        validate_name(&desc.name, "name", &mut errs);
        if desc.singularity_limit.is_finite() && desc.singularity_limit <= 1.0 {
            errs.push(
                "singularity_limit",
                format!(
                    "must be greater than 1 (a condition number is at least 1), got {}",
                    desc.singularity_limit
                ),
            );
        } else {
            errs.bounded(
                "singularity_limit",
                desc.singularity_limit,
                c::SINGULARITY_LIMIT,
                "",
            );
        }
        if let Some(h) = &desc.hydraulic_supply {
            validate_supply(h, &mut errs);
        }

        let mut leg_descs = Vec::new();
        if let Some(layout) = &desc.symmetric {
            if validate_layout(layout, &mut errs) {
                leg_descs.extend(layout::expand(layout));
            }
        }
        let first_explicit = leg_descs.len();
        leg_descs.extend(desc.legs.iter().cloned());
        if leg_descs.is_empty() {
            errs.push(
                "legs",
                "a platform needs legs: give `legs`, `symmetric`, or both",
            );
        }
        if leg_descs.len() > MAX_LEGS {
            // Validation is quadratic in the legs and the check linear: refuse before either.
            return Err(Error::invalid(
                "legs",
                format!(
                    "{} legs is more than the limit of {MAX_LEGS}",
                    leg_descs.len()
                ),
            ));
        }
        let path = |i: usize| {
            if i < first_explicit {
                "symmetric.leg".to_string()
            } else {
                format!("legs[{}]", i - first_explicit)
            }
        };

        let mobility = desc
            .pivot
            .as_ref()
            .and_then(|p| validate_pivot(p, &mut errs));
        let neutral = neutral_pose(desc, mobility.as_ref(), &mut errs);

        let mut legs = Vec::with_capacity(leg_descs.len());
        for (i, ld) in leg_descs.iter().enumerate() {
            if let Some(leg) = validate_leg(ld, i, &path(i), &mut errs) {
                legs.push(leg);
            }
        }
        if !errs.is_empty() {
            return Err(errs.into_error().expect("errors were pushed"));
        }
        check_duplicates(&legs, &path, &mut errs);

        let mobility = mobility.unwrap_or(Mobility::Free);
        let actuated: Vec<usize> = (0..legs.len()).filter(|&i| legs[i].actuated).collect();
        let lc = match desc.characteristic_length_m {
            Some(v) => {
                errs.positive_bounded("characteristic_length_m", v, c::POSITION_M, "m");
                v
            }
            None => {
                let c = match &mobility {
                    Mobility::Pivot {
                        center_platform, ..
                    } => *center_platform,
                    Mobility::Free => Vector3::zeros(),
                };
                legs.iter().map(|l| (l.platform - c).norm()).sum::<f64>() / legs.len() as f64
            }
        };
        if !(lc > 1e-9) {
            errs.push(
                "characteristic_length_m",
                "the platform joints all sit at P's origin: give characteristic_length_m",
            );
        }
        if !errs.is_empty() {
            return Err(errs.into_error().expect("errors were pushed"));
        }
        let mut model = Platform {
            name: desc.name.clone(),
            legs,
            actuated,
            neutral,
            mobility,
            singularity_limit: desc.singularity_limit,
            characteristic_length_m: lc,
            description: desc.clone(),
        };
        model.resolve_joint_axes(&leg_descs);
        model.check_neutral(&path)?;
        // The canonical description lists every leg explicitly.
        model.description.symmetric = None;
        model.description.legs = leg_descs;
        model.description.neutral_pose = Some(PoseDescription {
            x_m: neutral[0],
            y_m: neutral[1],
            z_m: neutral[2],
            roll_deg: neutral[3].to_degrees(),
            pitch_deg: neutral[4].to_degrees(),
            yaw_deg: neutral[5].to_degrees(),
        });
        Ok(model)
    }

    /// Joints without a given axis take the leg's direction at the neutral pose.
    fn resolve_joint_axes(&mut self, descs: &[LegDescription]) {
        let r0 = rotation(self.neutral[3], self.neutral[4], self.neutral[5]);
        let t0 = self.motion(&self.neutral, &[0.0; 6], &[0.0; 6]).position;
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

    /// The neutral pose must lie inside every stroke, and be far from singular.
    fn check_neutral(&self, path: &dyn Fn(usize) -> String) -> Result<()> {
        let mut errs = Errors::default();
        let m = self.motion(&self.neutral, &[0.0; 6], &[0.0; 6]);
        let mut d = KinematicsData::new(self);
        kinematics::inverse(self, &m, &mut d);
        for (i, (leg, s)) in self.legs.iter().zip(&d.legs).enumerate() {
            if !(s.length >= leg.min_length_m && s.length <= leg.max_length_m) {
                errs.push(
                    "neutral_pose",
                    format!(
                        "leg {} ({}, {}) is {:.6} m long at the neutral pose, outside its \
                         length range [{}, {}] m",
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
        let k = self.free_count();
        if self.actuated.len() < k {
            errs.push(
                "legs",
                format!(
                    "{} actuated legs cannot drive {} free degrees of freedom",
                    self.actuated.len(),
                    k
                ),
            );
        } else if errs.is_empty() {
            let kappa = kinematics::condition_number(self, &m, &mut d);
            if kappa > self.singularity_limit {
                errs.push(
                    "neutral_pose",
                    format!(
                        "the platform is singular at its neutral pose: condition number {} \
                         exceeds the limit {} (check for parallel or coincident legs)",
                        conditioning::format(kappa),
                        self.singularity_limit
                    ),
                );
            }
        }
        errs.finish(())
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
                crate::error::truncate(name, c::ECHO_CHARS),
                c::NAME_CHARS
            ),
        );
    }
}

/// Pumps and accumulators: positive volumes and pressures within the ceilings, and a
/// pre-charge below the supply pressure (else the accumulators hold no oil).
fn validate_supply(h: &HydraulicSupplyDescription, errs: &mut Errors) {
    let f = |x: &str| format!("hydraulic_supply.{x}");
    errs.non_negative_bounded(
        &f("pump_flow_m3_s"),
        h.pump_flow_m3_s,
        c::FLOW_M3_S,
        "m^3/s",
    );
    let supply_ok = errs.positive_bounded(
        &f("supply_pressure_pa"),
        h.supply_pressure_pa,
        c::PRESSURE_PA,
        "Pa",
    );
    errs.positive_bounded(
        &f("accumulator_volume_m3"),
        h.accumulator_volume_m3,
        c::VOLUME_M3,
        "m^3",
    );
    let pre_ok = errs.positive_bounded(&f("precharge_pa"), h.precharge_pa, c::PRESSURE_PA, "Pa");
    if supply_ok && pre_ok && h.precharge_pa >= h.supply_pressure_pa {
        errs.push(
            f("precharge_pa"),
            format!(
                "must be below the supply pressure ({} Pa), got {} Pa: the accumulators would \
                 hold no oil",
                h.supply_pressure_pa, h.precharge_pa
            ),
        );
    }
    if let Some(p) = h.min_pressure_pa {
        errs.non_negative_bounded(&f("min_pressure_pa"), p, c::PRESSURE_PA, "Pa");
    }
}

fn validate_layout(l: &SymmetricLayout, errs: &mut Errors) -> bool {
    let mut ok = errs.positive_bounded(
        "symmetric.base_radius_m",
        l.base_radius_m,
        c::POSITION_M,
        "m",
    );
    ok &= errs.positive_bounded(
        "symmetric.platform_radius_m",
        l.platform_radius_m,
        c::POSITION_M,
        "m",
    );
    ok &= errs.positive_bounded(
        "symmetric.neutral_height_m",
        l.neutral_height_m,
        c::POSITION_M,
        "m",
    );
    ok &= errs.bounded(
        "symmetric.base_pair_center_deg",
        l.base_pair_center_deg,
        360.0,
        "deg",
    );
    if let Some(p) = &l.name_prefix {
        if p.chars().count() > c::NAME_CHARS {
            validate_name(p, "symmetric.name_prefix", errs);
            ok = false;
        }
    }
    for (f, v) in [
        (
            "symmetric.base_pair_separation_deg",
            l.base_pair_separation_deg,
        ),
        (
            "symmetric.platform_pair_separation_deg",
            l.platform_pair_separation_deg,
        ),
    ] {
        if errs.non_negative(f, v) && v >= 120.0 {
            errs.push(f, format!("must be below 120 deg, got {v}"));
            ok = false;
        }
    }
    if l.leg.base_joint_m.is_some() || l.leg.platform_joint_m.is_some() {
        errs.push(
            "symmetric.leg",
            "the layout places the joints: remove base_joint_m and platform_joint_m",
        );
        ok = false;
    }
    ok
}

fn validate_pivot(p: &PivotDescription, errs: &mut Errors) -> Option<Mobility> {
    let ok = errs.bounded3("pivot.center_base_m", p.center_base_m, c::POSITION_M, "m")
        & errs.bounded3(
            "pivot.center_platform_m",
            p.center_platform_m,
            c::POSITION_M,
            "m",
        );
    ok.then(|| Mobility::Pivot {
        kind: p.kind,
        center_base: Vector3::from(p.center_base_m),
        center_platform: Vector3::from(p.center_platform_m),
    })
}

/// The neutral pose in absolute coordinates (m, rad).
fn neutral_pose(desc: &PlatformDescription, pivot: Option<&Mobility>, errs: &mut Errors) -> Coords {
    let given = desc.neutral_pose;
    let p = match (given, &desc.symmetric) {
        (Some(p), _) => p,
        (None, Some(l)) => PoseDescription {
            z_m: l.neutral_height_m,
            ..Default::default()
        },
        (None, None) if desc.pivot.is_some() => PoseDescription::default(),
        (None, None) => {
            errs.push(
                "neutral_pose",
                "required when the platform has no symmetric layout",
            );
            PoseDescription::default()
        }
    };
    for (f, v) in [
        ("neutral_pose.x_m", p.x_m),
        ("neutral_pose.y_m", p.y_m),
        ("neutral_pose.z_m", p.z_m),
    ] {
        errs.bounded(f, v, c::POSITION_M, "m");
    }
    for (f, v) in [
        ("neutral_pose.roll_deg", p.roll_deg),
        ("neutral_pose.pitch_deg", p.pitch_deg),
        ("neutral_pose.yaw_deg", p.yaw_deg),
    ] {
        errs.bounded(f, v, 360.0, "deg");
    }
    let mut q = [
        p.x_m,
        p.y_m,
        p.z_m,
        p.roll_deg.to_radians(),
        p.pitch_deg.to_radians(),
        p.yaw_deg.to_radians(),
    ];
    if let Some(Mobility::Pivot {
        kind,
        center_base,
        center_platform,
    }) = pivot
    {
        if *kind == PivotKind::Universal && q[5] != 0.0 {
            errs.push(
                "neutral_pose.yaw_deg",
                "a universal pivot allows no yaw: must be 0",
            );
        }
        // The pivot fixes the translation; a given one must agree with it.
        let t = center_base - rotation(q[3], q[4], q[5]) * center_platform;
        if given.is_some() {
            let dt = (t - Vector3::new(q[0], q[1], q[2])).norm();
            if (p.x_m, p.y_m, p.z_m) != (0.0, 0.0, 0.0) && dt > 1e-9 {
                errs.push(
                    "neutral_pose",
                    format!(
                        "the pivot places P's origin at [{:.6}, {:.6}, {:.6}] m; the given \
                         position is {dt:.3e} m away (omit x_m, y_m, z_m to take the pivot's)",
                        t.x, t.y, t.z
                    ),
                );
            }
        }
        q[0] = t.x;
        q[1] = t.y;
        q[2] = t.z;
    }
    q
}

fn joint(d: &JointDescription, field: &str, errs: &mut Errors) -> Joint {
    let max_angle_rad = d.max_angle_deg.map(|a| {
        let f = format!("{field}.max_angle_deg");
        if errs.positive(&f, a) && a >= 180.0 {
            errs.push(f, format!("must be below 180 deg, got {a}"));
        }
        a.to_radians()
    });
    let axis = match d.axis {
        Some(a) => {
            let f = format!("{field}.axis");
            let v = Vector3::from(a);
            if errs.bounded3(&f, a, c::POSITION_M, "") && v.norm() < 1e-12 {
                errs.push(f, "must not be the zero vector");
            }
            v.normalize()
        }
        None => Vector3::z(),
    };
    Joint {
        kind: d.kind,
        axis,
        max_angle_rad,
    }
}

fn validate_leg(d: &LegDescription, index: usize, path: &str, errs: &mut Errors) -> Option<Leg> {
    let f = |name: &str| format!("{path}.{name}");
    let before = errs.len();
    if let Some(name) = &d.name {
        validate_name(name, &f("name"), errs);
    }
    let base = match d.base_joint_m {
        Some(b) => {
            errs.bounded3(&f("base_joint_m"), b, c::POSITION_M, "m");
            Vector3::from(b)
        }
        None => {
            errs.push(f("base_joint_m"), "required");
            Vector3::zeros()
        }
    };
    let platform = match d.platform_joint_m {
        Some(p) => {
            errs.bounded3(&f("platform_joint_m"), p, c::POSITION_M, "m");
            Vector3::from(p)
        }
        None => {
            errs.push(f("platform_joint_m"), "required");
            Vector3::zeros()
        }
    };
    let lengths_ok = errs.positive_bounded(&f("min_length_m"), d.min_length_m, c::POSITION_M, "m")
        & errs.positive_bounded(&f("max_length_m"), d.max_length_m, c::POSITION_M, "m");
    if lengths_ok && d.min_length_m >= d.max_length_m {
        errs.push(
            f("min_length_m"),
            format!(
                "must be less than max_length_m ({} m), got {} m",
                d.max_length_m, d.min_length_m
            ),
        );
    }
    let margins_ok = errs.non_negative_bounded(
        &f("stroke_margin_retracted_m"),
        d.stroke_margin_retracted_m,
        c::POSITION_M,
        "m",
    ) & errs.non_negative_bounded(
        &f("stroke_margin_extended_m"),
        d.stroke_margin_extended_m,
        c::POSITION_M,
        "m",
    );
    let stroke = d.max_length_m - d.min_length_m;
    if lengths_ok && margins_ok && stroke > 0.0 {
        let margins = d.stroke_margin_retracted_m + d.stroke_margin_extended_m;
        if margins >= stroke {
            errs.push(
                f("stroke_margin_retracted_m"),
                format!("the two margins ({margins} m) leave no usable stroke of the {stroke} m"),
            );
        }
    }
    errs.positive_bounded(&f("max_speed_m_s"), d.max_speed_m_s, c::SPEED_M_S, "m/s");
    errs.positive_bounded(
        &f("max_acceleration_m_s2"),
        d.max_acceleration_m_s2,
        c::ACCELERATION_M_S2,
        "m/s^2",
    );
    let base_joint = joint(&d.base_joint, &f("base_joint"), errs);
    let platform_joint = joint(&d.platform_joint, &f("platform_joint"), errs);
    if let Some(a) = &d.actuator {
        validate_actuator(a, &f("actuator"), errs);
    }
    if let Some(m) = &d.mass {
        for (part, p) in [("cylinder", &m.cylinder), ("rod", &m.rod)] {
            let pf = f(&format!("mass.{part}"));
            errs.non_negative_bounded(&format!("{pf}.mass_kg"), p.mass_kg, c::MASS_KG, "kg");
            errs.non_negative_bounded(
                &format!("{pf}.com_from_joint_m"),
                p.com_from_joint_m,
                c::POSITION_M,
                "m",
            );
            for (name, v) in [
                ("inertia_axial_kg_m2", p.inertia_axial_kg_m2),
                ("inertia_transverse_kg_m2", p.inertia_transverse_kg_m2),
            ] {
                errs.non_negative_bounded(&format!("{pf}.{name}"), v, c::INERTIA_KG_M2, "kg m^2");
            }
        }
    }
    if let Some(fr) = &d.friction {
        let pf = f("friction");
        errs.non_negative_bounded(&format!("{pf}.coulomb_n"), fr.coulomb_n, c::FORCE_N, "N");
        errs.non_negative_bounded(
            &format!("{pf}.viscous_n_s_m"),
            fr.viscous_n_s_m,
            c::VISCOUS_N_S_M,
            "N s/m",
        );
        if errs.positive_bounded(
            &format!("{pf}.smoothing_m_s"),
            fr.smoothing_m_s,
            c::SPEED_M_S,
            "m/s",
        ) && fr.smoothing_m_s < c::MIN_SCALE
        {
            errs.push(
                format!("{pf}.smoothing_m_s"),
                format!("must be at least {} m/s", c::MIN_SCALE),
            );
        }
    }
    if errs.len() != before {
        return None;
    }
    Some(Leg {
        name: d.name.clone().unwrap_or_else(|| format!("L{}", index + 1)),
        base,
        platform,
        min_length_m: d.min_length_m,
        max_length_m: d.max_length_m,
        stroke_margin_retracted_m: d.stroke_margin_retracted_m,
        stroke_margin_extended_m: d.stroke_margin_extended_m,
        max_speed_m_s: d.max_speed_m_s,
        max_acceleration_m_s2: d.max_acceleration_m_s2,
        base_joint,
        platform_joint,
        actuated: d
            .actuator
            .as_ref()
            .is_none_or(ActuatorDescription::is_actuated),
        actuator: d.actuator.clone(),
        mass: d.mass.clone(),
        friction: d.friction.clone(),
    })
}

/// Most points of a force-speed curve.
pub const MAX_CURVE_POINTS: usize = 64;

/// Piecewise-linear value of `curve` ([x, y] with increasing x) at `x`, flat outside.
fn curve_at(curve: &[[f64; 2]], x: f64) -> f64 {
    let k = curve.partition_point(|p| p[0] <= x);
    if k == 0 {
        return curve[0][1];
    }
    if k == curve.len() {
        return curve[k - 1][1];
    }
    let (a, b) = (curve[k - 1], curve[k]);
    a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
}

fn validate_curve(curve: &[[f64; 2]], path: &str, errs: &mut Errors) {
    if curve.len() > MAX_CURVE_POINTS {
        errs.push(
            path,
            format!("at most {MAX_CURVE_POINTS} points, got {}", curve.len()),
        );
        return;
    }
    for (i, p) in curve.iter().enumerate() {
        let f = format!("{path}[{i}]");
        if !(errs.non_negative_bounded(&f, p[0], c::SPEED_M_S, "m/s")
            && errs.non_negative_bounded(&f, p[1], c::FORCE_N, "N"))
        {
            continue;
        }
        if i > 0 && !(p[0] > curve[i - 1][0]) {
            errs.push(
                f,
                format!(
                    "speeds must increase: {} m/s after {} m/s",
                    p[0],
                    curve[i - 1][0]
                ),
            );
        }
    }
}

fn validate_actuator(a: &ActuatorDescription, path: &str, errs: &mut Errors) {
    let f = |name: &str| format!("{path}.{name}");
    let mut area = |name: &str, v: f64| errs.positive_bounded(&f(name), v, c::AREA_M2, "m^2");
    match a {
        ActuatorDescription::Hydraulic {
            bore_area_m2,
            annulus_area_m2,
            ..
        } => {
            area("bore_area_m2", *bore_area_m2);
            area("annulus_area_m2", *annulus_area_m2);
        }
        ActuatorDescription::Pneumatic {
            head_area_m2,
            rod_area_m2,
            ..
        } => {
            area("head_area_m2", *head_area_m2);
            area("rod_area_m2", *rod_area_m2);
        }
        ActuatorDescription::GasSpring { area_m2, group } => {
            area("area_m2", *area_m2);
            if let Some(g) = group {
                validate_name(g, &f("group"), errs);
            }
        }
        _ => {}
    }
    let mut pressure = |name: &str, v: f64, positive: bool| {
        let field = f(name);
        if positive {
            errs.positive_bounded(&field, v, c::PRESSURE_PA, "Pa")
        } else {
            errs.non_negative_bounded(&field, v, c::PRESSURE_PA, "Pa")
        }
    };
    match a {
        ActuatorDescription::Hydraulic {
            supply_pressure_pa,
            tank_pressure_pa,
            no_load_flow_m3_s,
            ..
        } => {
            pressure("supply_pressure_pa", *supply_pressure_pa, true);
            pressure("tank_pressure_pa", *tank_pressure_pa, false);
            if let Some(q) = no_load_flow_m3_s {
                errs.positive_bounded(&f("no_load_flow_m3_s"), *q, c::FLOW_M3_S, "m^3/s");
            }
        }
        ActuatorDescription::Pneumatic {
            supply_pressure_pa,
            exhaust_pressure_pa,
            ..
        } => {
            pressure("supply_pressure_pa", *supply_pressure_pa, true);
            pressure("exhaust_pressure_pa", *exhaust_pressure_pa, false);
        }
        ActuatorDescription::Electric {
            max_push_n,
            max_pull_n,
            force_speed_curve,
        } => {
            errs.non_negative_bounded(&f("max_push_n"), *max_push_n, c::FORCE_N, "N");
            errs.non_negative_bounded(&f("max_pull_n"), *max_pull_n, c::FORCE_N, "N");
            validate_curve(force_speed_curve, &f("force_speed_curve"), errs);
        }
        ActuatorDescription::Given {
            max_push_n,
            max_pull_n,
        } => {
            errs.non_negative_bounded(&f("max_push_n"), *max_push_n, c::FORCE_N, "N");
            errs.non_negative_bounded(&f("max_pull_n"), *max_pull_n, c::FORCE_N, "N");
        }
        ActuatorDescription::GasSpring { .. } => {}
    }
}

/// Two legs with the same two joint centres are one leg described twice; a leg whose joints
/// coincide has no direction.
fn check_duplicates(legs: &[Leg], path: &dyn Fn(usize) -> String, errs: &mut Errors) {
    const TOL_M: f64 = 1e-9;
    for i in 0..legs.len() {
        for j in 0..i {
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

impl FieldError {
    /// Convenience for tests.
    pub fn is_about(&self, field: &str) -> bool {
        self.field == field
    }
}

impl From<FieldError> for Error {
    fn from(e: FieldError) -> Self {
        Error::Invalid(vec![e])
    }
}
