use super::*;
use crate::description::{ActuatorDescription, WrenchDescription};
use crate::ground::pose::Coords;
use crate::model::Mobility;
use crate::model::kinematics;
use crate::model::presets;
use crate::model::presets::payloads;
use crate::test_support::smooth;
use nalgebra::Matrix3;
use proptest::prelude::*;

fn payload(mass: f64, com: [f64; 3], diag: [f64; 3]) -> Body {
    Body {
        mass_kg: mass,
        com: Vector3::from(com),
        inertia: Matrix3::from_diagonal(&Vector3::from(diag)),
    }
}

fn model_with_gas(name: &str) -> Platform {
    let mut d = presets::description(name).unwrap();
    if name == "hexapod-6x3" && d.gas_groups.is_empty() {
        d.gas_groups.push(crate::description::GasGroupDescription {
            name: "reservoir".into(),
            volume_m3: 1.5,
            pressure_pa: 14.01325e5,
            polytropic_exponent: 1.4,
            ambient_pressure_pa: 101_325.0,
        });
    }
    Platform::from_description(&d).unwrap()
}

struct Eval {
    forces: Vec<f64>,
    rates: Vec<f64>,
    energy: f64,
}

fn eval(model: &Platform, dm: &DynamicsModel, q: &Coords, qd: &Coords, qdd: &Coords) -> Eval {
    let m = model.motion(q, qd, qdd);
    let mut kin = KinematicsData::new(model);
    kinematics::inverse(model, &m, &mut kin);
    let mut out = DynamicsData::new(model, dm);
    inverse(model, dm, &m, &kin, &mut out).unwrap();
    Eval {
        forces: out.forces.clone(),
        rates: kin.legs.iter().map(|s| s.rate).collect(),
        energy: mechanical_energy(model, dm, &m, &kin),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    /// Power balance: with friction off, sum_i f_i l'_i (actuators and gas springs) equals
    /// dE/dt of every body, E from the bodies' own velocities and heights, differentiated
    /// numerically (fourth-order central differences).
    #[test]
    fn power_balance(
        preset in prop::sample::select(vec!["hexapod-6x3", "hexapod-6x3-driven-pneumatics", "flight-simulator", "hydraulic-natural-frequency"]),
        amp in prop::array::uniform6(-1.0f64..1.0),
        w in prop::array::uniform6(0.3f64..4.0),
        ph in prop::array::uniform6(0.0f64..std::f64::consts::TAU),
        t in 0.0f64..3.0,
    ) {
        let model = model_with_gas(preset);
        let stroke = model.legs[0].stroke_m();
        let scale = [0.08 * stroke, 0.08 * stroke, 0.08 * stroke, 0.06, 0.06, 0.06];
        let a: Coords = std::array::from_fn(|i| amp[i] * scale[i]);
        let body = payload(2000.0, [0.1, -0.2, 0.8], [900.0, 1100.0, 700.0]);
        let dm = DynamicsModel::new(&model, Some(&body), STANDARD_GRAVITY, WrenchDescription::default()).unwrap();
        let (q, qd, qdd) = smooth(&model.neutral, &a, &w, &ph, t);
        let now = eval(&model, &dm, &q, &qd, &qdd);
        let power: f64 = now.forces.iter().zip(&now.rates).map(|(f, r)| f * r).sum();
        let h = 1e-3;
        let e = |dt: f64| {
            let (q, qd, qdd) = smooth(&model.neutral, &a, &w, &ph, t + dt);
            eval(&model, &dm, &q, &qd, &qdd).energy
        };
        let de = (-e(2.0 * h) + 8.0 * e(h) - 8.0 * e(-h) + e(-2.0 * h)) / (12.0 * h);
        let scale: f64 = now.forces.iter().zip(&now.rates).map(|(f, r)| (f * r).abs()).sum::<f64>() + 1.0;
        prop_assert!((power - de).abs() <= 1e-6 * scale, "{preset}: power {power} vs dE/dt {de} (scale {scale})");
    }
}

/// At rest the legs carry the weight: sum f_i u_i = m g up, and the moments balance about
/// the centre of mass.
#[test]
fn static_pose_carries_the_weight() {
    let model = presets::platform("flight-simulator").unwrap();
    let mut d = presets::description("flight-simulator").unwrap();
    for l in d.symmetric.as_mut().unwrap().leg.mass.iter_mut() {
        l.cylinder.mass_kg = 0.0;
        l.rod.mass_kg = 0.0;
        l.cylinder.inertia_transverse_kg_m2 = 0.0;
        l.rod.inertia_transverse_kg_m2 = 0.0;
    }
    let massless = Platform::from_description(&d).unwrap();
    let body = payload(14_000.0, [0.3, 0.1, 1.2], [2e4, 3e4, 2.5e4]);
    for (p, legs_have_mass) in [(&massless, false), (&model, true)] {
        let dm = DynamicsModel::new(
            p,
            Some(&body),
            STANDARD_GRAVITY,
            WrenchDescription::default(),
        )
        .unwrap();
        let mut q = p.neutral;
        q[3] = 4f64.to_radians();
        q[5] = -7f64.to_radians();
        let m = p.motion(&q, &[0.0; 6], &[0.0; 6]);
        let mut kin = KinematicsData::new(p);
        kinematics::inverse(p, &m, &mut kin);
        let mut out = DynamicsData::new(p, &dm);
        inverse(p, &dm, &m, &kin, &mut out).unwrap();
        let total: Vector3<f64> = kin
            .legs
            .iter()
            .zip(&out.forces)
            .map(|(s, f)| s.unit * *f)
            .sum();
        if !legs_have_mass {
            let c = m.rotation * body.com;
            assert!((total - Vector3::new(0.0, 0.0, 14_000.0 * STANDARD_GRAVITY)).norm() < 1e-6);
            let moment: Vector3<f64> = kin
                .legs
                .iter()
                .zip(&out.forces)
                .map(|(s, f)| (s.r - c).cross(&s.unit) * *f)
                .sum();
            assert!(moment.norm() < 1e-6, "{moment}");
        } else {
            // The legs' own weight is partly carried by the base joints: the legs push less
            // than the payload plus legs weigh, more than the payload alone.
            assert!(
                total.z > 14_000.0 * STANDARD_GRAVITY
                    && total.z < (14_000.0 + 6.0 * 210.0) * STANDARD_GRAVITY,
                "{total}"
            );
        }
    }
}

/// Two-body legs with vanishing masses give the massless forces.
#[test]
fn vanishing_leg_masses_give_massless_forces() {
    let with = |scale: f64| {
        let mut d = presets::description("hydraulic-natural-frequency").unwrap();
        if let Some(m) = d.symmetric.as_mut().unwrap().leg.mass.as_mut() {
            for p in [&mut m.cylinder, &mut m.rod] {
                p.mass_kg *= scale;
                p.inertia_transverse_kg_m2 *= scale;
            }
        }
        if scale == 0.0 {
            d.symmetric.as_mut().unwrap().leg.mass = None;
        }
        Platform::from_description(&d).unwrap()
    };
    let body = payload(500.0, [0.0, 0.0, 0.4], [60.0, 60.0, 90.0]);
    let q0 = with(0.0).neutral;
    let (q, qd, qdd) = smooth(
        &q0,
        &[0.1, 0.05, 0.1, 0.05, 0.03, 0.04],
        &[2.0, 1.0, 3.0, 2.5, 1.5, 1.0],
        &[0.3; 6],
        0.7,
    );
    let reference = {
        let m = with(0.0);
        let dm = DynamicsModel::new(
            &m,
            Some(&body),
            STANDARD_GRAVITY,
            WrenchDescription::default(),
        )
        .unwrap();
        assert_eq!(DynamicsModel::massless_legs(&m).len(), 6);
        eval(&m, &dm, &q, &qd, &qdd).forces
    };
    // The forces are linear in the leg masses: the gap to massless shrinks with them.
    let gap = |scale: f64| {
        let m = with(scale);
        let dm = DynamicsModel::new(
            &m,
            Some(&body),
            STANDARD_GRAVITY,
            WrenchDescription::default(),
        )
        .unwrap();
        let f = eval(&m, &dm, &q, &qd, &qdd).forces;
        f.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let full = gap(1.0);
    assert!(full > 100.0, "550 kg legs matter: {full}");
    for scale in [1e-3, 1e-6, 1e-9] {
        let g = gap(scale);
        assert!(
            (g / full - scale).abs() < 1e-6 * scale + 1e-12,
            "scale {scale}: {g} vs {full}"
        );
    }
}

/// The two-DOF platform: the moment balance about the fixed pivot, from the angular momentum
/// about it (the paper's eqs. 7-9), holds at every sample of the reference circle.
#[test]
fn two_dof_moment_balance_about_the_pivot() {
    let model = presets::platform("two-dof-universal").unwrap();
    // Platform 4.52 kg at 260 mm above the cross, load 17.32 kg at 421.1 mm (Table 1), in P
    // whose origin is 207.9 mm above the cross.
    // The preset carries the platform (4.52 kg); the load is the payload preset.
    let load =
        Body::from_description(&payloads::get("two-dof-load").unwrap().body, "payload").unwrap();
    let dm = DynamicsModel::new(&model, Some(&load), 9.81, WrenchDescription::default()).unwrap();
    let body = dm.body;
    assert!((body.mass_kg - (4.52 + 17.32)).abs() < 1e-12);
    let Mobility::Universal {
        center_base,
        center_platform,
    } = model.mobility.clone()
    else {
        panic!()
    };
    let theta = 10f64.to_radians();
    for i in 0..200 {
        let t = i as f64 * 0.01;
        // alpha, beta of the tilt circle and their derivatives by central differences.
        let ab = |t: f64| {
            let phi = std::f64::consts::PI * (1.0 + t);
            let a = (theta.sin() * phi.cos()).asin();
            (a, (theta.sin() * phi.sin() / a.cos()).asin())
        };
        let h = 1e-4;
        let (a, b) = ab(t);
        let (ap, bp) = ab(t + h);
        let (am, bm) = ab(t - h);
        let q = [0.0, 0.0, model.neutral[2], a, b, 0.0];
        let qd = [
            0.0,
            0.0,
            0.0,
            (ap - am) / (2.0 * h),
            (bp - bm) / (2.0 * h),
            0.0,
        ];
        let qdd = [
            0.0,
            0.0,
            0.0,
            (ap - 2.0 * a + am) / (h * h),
            (bp - 2.0 * b + bm) / (h * h),
            0.0,
        ];
        let m = model.motion(&q, &qd, &qdd);
        let mut kin = KinematicsData::new(&model);
        kinematics::inverse(&model, &m, &mut kin);
        let mut out = DynamicsData::new(&model, &dm);
        inverse(&model, &dm, &m, &kin, &mut out).unwrap();
        // dH_O/dt = I_O alpha + omega x I_O omega, I_O about the pivot (parallel axis).
        let d = m.rotation * (body.com - center_platform);
        let i_c = m.rotation * body.inertia * m.rotation.transpose();
        let i_o = i_c + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * body.mass_kg;
        let w = m.angular_velocity;
        let dh = i_o * m.angular_acceleration + w.cross(&(i_o * w));
        let pivot = center_base;
        let mut moment = d.cross(&(dm.gravity * body.mass_kg));
        for (leg, (s, f)) in model.legs.iter().zip(kin.legs.iter().zip(&out.forces)) {
            let joint = m.position + s.r;
            let _ = leg;
            moment += (joint - pivot).cross(&(s.unit * *f));
        }
        let (axes, _) = model.mobility.axes(&m);
        moment += axes[0].cross(&axes[1]).normalize() * out.reaction_torque;
        assert!(
            (moment - dh).norm() < 1e-9 * (1.0 + dh.norm()),
            "t = {t}: {moment} vs {dh}"
        );
        // And the forces: the pivot takes what the actuators do not.
        let total: Vector3<f64> = kin
            .legs
            .iter()
            .zip(&out.forces)
            .map(|(s, f)| s.unit * *f)
            .sum::<Vector3<f64>>()
            + out.reaction_force;
        let a_c = m.angular_acceleration.cross(&d) + w.cross(&w.cross(&d));
        assert!((total - (a_c - dm.gravity) * body.mass_kg).norm() < 1e-9 * body.mass_kg * 10.0);
    }
}

#[test]
fn friction_adds_to_the_actuator_force() {
    let mut d = presets::description("flight-simulator").unwrap();
    d.symmetric.as_mut().unwrap().leg.friction = Some(crate::description::FrictionDescription {
        coulomb_n: 500.0,
        viscous_n_s_m: 2000.0,
        smoothing_m_s: 0.01,
    });
    let with = Platform::from_description(&d).unwrap();
    let without = presets::platform("flight-simulator").unwrap();
    let body = payload(10_000.0, [0.0, 0.0, 1.0], [1e4, 1e4, 1e4]);
    let (q, qd, qdd) = smooth(
        &without.neutral,
        &[0.0, 0.0, 0.2, 0.0, 0.0, 0.0],
        &[1.0; 6],
        &[0.0; 6],
        0.0,
    );
    let f1 = eval(
        &with,
        &DynamicsModel::new(&with, Some(&body), STANDARD_GRAVITY, Default::default()).unwrap(),
        &q,
        &qd,
        &qdd,
    );
    let f0 = eval(
        &without,
        &DynamicsModel::new(&without, Some(&body), STANDARD_GRAVITY, Default::default()).unwrap(),
        &q,
        &qd,
        &qdd,
    );
    for i in 0..6 {
        let r = f1.rates[i];
        let expected = 500.0 * (r / 0.01).tanh() + 2000.0 * r;
        assert!((f1.forces[i] - f0.forces[i] - expected).abs() < 1e-6, "{i}");
    }
}

/// The pre-charge zeroes the static load on the six hydraulic legs of the 6x3 platform
/// (radial gas springs and a centred payload leave one common force to cancel), and it grows
/// with the payload as Figure 21 of the report does.
#[test]
fn precharge_cancels_the_static_hydraulic_load() {
    let model = presets::platform("hexapod-6x3").unwrap();
    let at = |mass: f64| {
        let body = payload(mass, [0.0, 0.0, -1.8175], [3.6773e6, 3.6748e6, 5.5416e6]);
        let dm = DynamicsModel::new(
            &model,
            Some(&body),
            STANDARD_GRAVITY,
            WrenchDescription::default(),
        )
        .unwrap();
        let p = precharge(&model, &dm, 0).unwrap();
        let mut trial = dm.clone();
        trial.gas[0].pressure_pa = p.pressure_pa;
        let m = model.motion(&model.neutral, &[0.0; 6], &[0.0; 6]);
        let mut kin = KinematicsData::new(&model);
        kinematics::inverse(&model, &m, &mut kin);
        let mut out = DynamicsData::new(&model, &trial);
        inverse(&model, &trial, &m, &kin, &mut out).unwrap();
        for &i in &model.actuated {
            assert!(out.forces[i].abs() < 1e-6, "leg {i}: {}", out.forces[i]);
        }
        assert!(p.residual_force_n < 1e-6);
        p.pressure_pa
    };
    let (light, heavy) = (at(25_000.0), at(40_000.0));
    assert!(heavy > light * 1.3, "{light} {heavy}");
}

/// The real programs: the two-DOF platform's square system (2 actuators + 4 pivot reactions)
/// and the 6x3 platform with driven pneumatics (9 actuators) give the same forces by their
/// direct or least-squares path as by clarabel, along a smooth motion.
#[test]
fn direct_and_least_squares_forces_agree_with_clarabel_on_the_presets() {
    for (name, payload_mass, unknowns) in [
        ("two-dof-universal", 4.52, 6),
        ("hexapod-6x3-driven-pneumatics", 33_870.0, 9),
    ] {
        let model = presets::platform(name).unwrap();
        let body = payload(payload_mass, [0.0, 0.0, 0.05], [0.01, 0.01, 0.01]);
        let dm = DynamicsModel::new(
            &model,
            Some(&body),
            STANDARD_GRAVITY,
            WrenchDescription::default(),
        )
        .unwrap();
        assert_eq!(dm.program.len(), unknowns);
        let stroke = model.legs[0].stroke_m();
        let free = model.free_dofs();
        let a: Coords = std::array::from_fn(|i| {
            let s = if i < 3 { 0.05 * stroke } else { 0.05 };
            if free[i] { s } else { 0.0 }
        });
        let mut kin = KinematicsData::new(&model);
        let mut out = DynamicsData::new(&model, &dm);
        for k in 0..20 {
            let (q, qd, qdd) = smooth(
                &model.neutral,
                &a,
                &[1.0, 1.3, 0.7, 1.1, 0.9, 1.7],
                &[0.0; 6],
                0.1 * k as f64,
            );
            let m = model.motion(&q, &qd, &qdd);
            kinematics::inverse(&model, &m, &mut kin);
            inverse(&model, &dm, &m, &kin, &mut out).unwrap();
            let o = distribute(&model, &dm, &kin, &mut out);
            let expected = if unknowns == 6 {
                crate::physics::feasibility::Status::Direct
            } else {
                crate::physics::feasibility::Status::LeastSquares
            };
            assert_eq!(o.status, expected, "{name} at {k}");
            let direct = out.program.x.clone();
            let o = out.program.solve_constrained(&dm.program);
            assert_eq!(
                o.status,
                crate::physics::feasibility::Status::Solved,
                "{name} at {k}"
            );
            let scale = direct.iter().fold(1.0f64, |a, b| a.max(b.abs()));
            for (x, y) in direct.iter().zip(&out.program.x) {
                assert!((x - y).abs() < 1e-6 * scale, "{name} at {k}: {x} vs {y}");
            }
        }
    }
}

/// With capacities that the least-squares split breaks but a redistribution meets, the
/// redundant platform's forces come from clarabel, stay within every capacity and still
/// balance the wrench.
#[test]
fn redundant_platform_redistributes_within_capacity() {
    let mut d = presets::description("hexapod-6x3-driven-pneumatics").unwrap();
    // Hydraulic legs weakened so that they need the pneumatic legs' help.
    if let Some(ActuatorDescription::Hydraulic {
        supply_pressure_pa, ..
    }) = d.symmetric.as_mut().unwrap().leg.actuator.as_mut()
    {
        *supply_pressure_pa = 12e5;
    }
    let model = Platform::from_description(&d).unwrap();
    let body = payload(33_870.0, [0.0, 0.0, -1.8175], [1e5, 1e5, 1e5]);
    let dm = DynamicsModel::new(
        &model,
        Some(&body),
        STANDARD_GRAVITY,
        WrenchDescription::default(),
    )
    .unwrap();
    let m = model.motion(&model.neutral, &[0.0; 6], &[0.0; 6]);
    let mut kin = KinematicsData::new(&model);
    kinematics::inverse(&model, &m, &mut kin);
    let mut out = DynamicsData::new(&model, &dm);
    inverse(&model, &dm, &m, &kin, &mut out).unwrap();
    let ls = out.forces.clone();
    let caps: Vec<(f64, f64)> = model.legs.iter().map(|l| l.capacity_n().unwrap()).collect();
    assert!(
        ls.iter().zip(&caps).any(|(f, c)| *f > c.0),
        "the least-squares split must break a capacity for this test: {ls:?}"
    );
    let o = distribute(&model, &dm, &kin, &mut out);
    assert!(o.status.feasible(), "{o:?}");
    assert!(o.iterations > 0);
    let mut wrench = Vector6::zeros();
    for (k, &i) in model.actuated.iter().enumerate() {
        let f = out.forces[i];
        assert!(f <= caps[i].0 * (1.0 + 1e-6) && -f <= caps[i].1 * (1.0 + 1e-6));
        wrench += out.program.column(k) * f;
    }
    assert!((wrench - out.wrench).norm() < 1e-4 * out.wrench.norm());
}

/// Linear momentum and angular momentum about B's origin of every moving body.
fn momentum(
    model: &Platform,
    dm: &DynamicsModel,
    q: &Coords,
    qd: &Coords,
) -> (Vector3<f64>, Vector3<f64>) {
    let m = model.motion(q, qd, &[0.0; 6]);
    let mut kin = KinematicsData::new(model);
    kinematics::inverse(model, &m, &mut kin);
    let b = &dm.body;
    let rc = m.rotation * b.com;
    let v_c = m.velocity + m.angular_velocity.cross(&rc);
    let inertia = m.rotation * b.inertia * m.rotation.transpose();
    let mut p = v_c * b.mass_kg;
    let mut h = (m.position + rc).cross(&(v_c * b.mass_kg)) + inertia * m.angular_velocity;
    for (i, (leg, s)) in model.legs.iter().zip(&kin.legs).enumerate() {
        let Some(li) = &model.legs[i].inertia else {
            continue;
        };
        let v_p = m.velocity + m.angular_velocity.cross(&s.r);
        let du = (v_p - s.unit * s.rate) / s.length;
        let omega = s.unit.cross(&du);
        let v1 = du * li.cylinder_com_m;
        let v2 = s.unit * s.rate + du * (s.length - li.rod_com_m);
        let x1 = leg.base + s.unit * li.cylinder_com_m;
        let x2 = leg.base + s.unit * (s.length - li.rod_com_m);
        p += v1 * li.cylinder_mass_kg + v2 * li.rod_mass_kg;
        h += x1.cross(&(v1 * li.cylinder_mass_kg))
            + x2.cross(&(v2 * li.rod_mass_kg))
            + omega * li.transverse_kg_m2;
    }
    (p, h)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// The floor wrench is the rate of change of the whole machine's momentum less gravity:
    /// F = dP/dt - M g, M_O = dH_O/dt - (M c) x g, with P and H from the bodies' velocities
    /// differenced at fourth order (an independent path from the accelerations).
    #[test]
    fn machine_wrench_is_the_momentum_rate(
        amp in prop::array::uniform6(-1.0f64..1.0),
        w in prop::array::uniform6(0.3f64..3.0),
        ph in prop::array::uniform6(0.0f64..std::f64::consts::TAU),
        t in 0.0f64..3.0,
    ) {
        let mut d = presets::description("hexapod-6x3").unwrap();
        d.base_supports = Some(crate::description::BaseSupportsDescription {
            base: crate::description::BodyDescription {
                mass_kg: Some(20_000.0),
                com_m: Some([0.3, -0.2, 0.5]),
                ..Default::default()
            },
            feet: Vec::new(),
        });
        let model = Platform::from_description(&d).unwrap();
        let body = payload(33_870.0, [0.0, 0.0, -1.8], [3e6, 3e6, 5e6]);
        let dm = DynamicsModel::new(&model, Some(&body), STANDARD_GRAVITY, WrenchDescription::default()).unwrap();
        let a: Coords = std::array::from_fn(|i| amp[i] * if i < 3 { 0.2 } else { 0.08 });
        let (q, qd, qdd) = smooth(&model.neutral, &a, &w, &ph, t);
        let m = model.motion(&q, &qd, &qdd);
        let mut kin = KinematicsData::new(&model);
        kinematics::inverse(&model, &m, &mut kin);
        let (wrench, mass, com) = machine_wrench(&model, &dm, &dm.external, &m, &kin);
        let h = 1e-3;
        let at = |dt: f64| {
            let (q, qd, _) = smooth(&model.neutral, &a, &w, &ph, t + dt);
            momentum(&model, &dm, &q, &qd)
        };
        let (p2, p1, m1, m2) = (at(2.0 * h), at(h), at(-h), at(-2.0 * h));
        let dp = (-p2.0 + p1.0 * 8.0 - m1.0 * 8.0 + m2.0) / (12.0 * h);
        let dh = (-p2.1 + p1.1 * 8.0 - m1.1 * 8.0 + m2.1) / (12.0 * h);
        let f = dp - dm.gravity * mass;
        let mo = dh - (com * mass).cross(&dm.gravity);
        let scale = mass * STANDARD_GRAVITY;
        prop_assert!((f - Vector3::new(wrench[0], wrench[1], wrench[2])).norm() < 1e-6 * scale,
            "force {f} vs {wrench}");
        prop_assert!((mo - Vector3::new(wrench[3], wrench[4], wrench[5])).norm() < 1e-6 * scale * 5.0,
            "moment {mo} vs {wrench}");
    }
}
