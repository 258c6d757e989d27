use nalgebra::{Matrix3, Vector3};

use super::*;
use crate::model::presets;
use crate::model::{Body, LegStiffness};
use crate::physics::dynamics::DynamicsModel;

fn payload(mass_kg: f64) -> Body {
    Body {
        mass_kg,
        com: Vector3::zeros(),
        inertia: Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3, 1e-3)),
    }
}

/// Six vertical massless legs of stiffness k under a point mass m: heave at sqrt(6k/m)/2pi,
/// and no horizontal stiffness at all (vertical legs cannot hold a sideways push).
#[test]
fn vertical_legs_under_a_point_mass() {
    let mut model = presets::get("wood-pneumatic-0.4").unwrap().clone();
    let h = model.neutral[2];
    let k = 2.0e6;
    for leg in &mut model.legs {
        leg.base = Vector3::new(leg.platform.x, leg.platform.y, 0.0);
        leg.min_length_m = h - 0.1;
        leg.max_length_m = h + 0.1;
        leg.inertia = None;
        leg.stiffness = Some(LegStiffness::Given(k));
        leg.actuator.gas_spring = None;
    }
    model.body = Body::NONE;
    let m = 250.0;
    let dm = DynamicsModel::new(&model, Some(&payload(m)), 0.0, Default::default()).unwrap();
    let (modal, mut data) = Modal::new(&model, &dm).unwrap();
    let modes = modal.modes(&model.neutral, &mut data).unwrap();
    let heave = modes.iter().find(|md| md.dominant == Dof::Heave).unwrap();
    let want = (6.0 * k / m).sqrt() / (2.0 * std::f64::consts::PI);
    assert!(
        (heave.frequency_hz - want).abs() < 1e-9 * want,
        "{} vs {want}",
        heave.frequency_hz
    );
    for d in [Dof::Surge, Dof::Sway] {
        let md = modes.iter().find(|md| md.dominant == d).unwrap();
        assert!(md.frequency_hz < 1e-3, "{d:?}: {}", md.frequency_hz);
    }
}

/// A threefold-symmetric platform with a payload on its axis has equal surge/sway and equal
/// roll/pitch frequencies (the paper's pattern: two pairs and two singles).
#[test]
fn symmetric_platforms_pair_their_modes() {
    for name in ["hydraulic-natural-frequency", "hexapod-6x3"] {
        let model = presets::get(name).unwrap();
        let dm =
            DynamicsModel::new(model, Some(&payload(1000.0)), 0.0, Default::default()).unwrap();
        let (modal, mut data) = Modal::new(model, &dm).unwrap();
        let f: Vec<f64> = modal
            .modes(&model.neutral, &mut data)
            .unwrap()
            .iter()
            .map(|m| m.frequency_hz)
            .collect();
        let pairs = f
            .windows(2)
            .filter(|w| (w[1] - w[0]).abs() < 1e-6 * w[1])
            .count();
        assert_eq!(pairs, 2, "{name}: {f:?}");
    }
}

/// The oil stiffness equals the finite difference of the cylinder force under the exact
/// pressure law dp = -beta dV / V, and K_q the finite difference of the generalised force
/// J^T f of those springs under a small pose change at the neutral pose (where f = 0, so no
/// geometric term enters).
#[test]
fn stiffness_is_the_derivative_of_the_spring_forces() {
    let model = presets::get("hydraulic-natural-frequency").unwrap();
    let dm = DynamicsModel::new(model, Some(&payload(1000.0)), 0.0, Default::default()).unwrap();
    let (modal, mut data) = Modal::new(model, &dm).unwrap();
    let zero = [0.0; 6];
    let mut kin = KinematicsData::new(model);
    kinematics::inverse(model, &model.at_rest(&model.neutral), &mut kin);
    let s0: Vec<f64> = kin
        .legs
        .iter()
        .zip(&model.legs)
        .map(|(s, l)| s.length - l.min_length_m)
        .collect();
    // Each leg's force from its own two chambers, zero at s0.
    let force = |i: usize, s: f64| -> f64 {
        let Some(LegStiffness::Oil {
            bulk_pa,
            bore_m2,
            annulus_m2,
            dead_bore_m3,
            dead_annulus_m3,
        }) = model.legs[i].stiffness
        else {
            panic!("oil")
        };
        let full = model.legs[i].stroke_m();
        let v1 = |s: f64| dead_bore_m3 + bore_m2 * s;
        let v2 = |s: f64| dead_annulus_m3 + annulus_m2 * (full - s);
        let p1 = -bulk_pa * (v1(s) / v1(s0[i])).ln();
        let p2 = -bulk_pa * (v2(s) / v2(s0[i])).ln();
        p1 * bore_m2 - p2 * annulus_m2
    };
    let mut generalised = |q: &Coords| -> Vector6<f64> {
        kinematics::inverse(model, &model.motion(q, &zero, &zero), &mut kin);
        let mut w = Vector6::zeros();
        for (i, (s, l)) in kin.legs.iter().zip(&model.legs).enumerate() {
            w += Vector6::from(kinematics::jacobian_row(s)) * force(i, s.length - l.min_length_m);
        }
        w
    };
    kinematics::inverse(model, &model.at_rest(&model.neutral), &mut data.kin);
    let k = modal.stiffness(&mut data);
    let eps = 1e-6;
    for j in 0..6 {
        let (mut a, mut b) = (model.neutral, model.neutral);
        a[j] -= eps;
        b[j] += eps;
        let col = -(generalised(&b) - generalised(&a)) / (2.0 * eps);
        for i in 0..6 {
            let scale = k.abs().max();
            assert!(
                (col[i] - k[(i, j)]).abs() < 1e-6 * scale,
                "K[{i}][{j}]: {} vs {}",
                k[(i, j)],
                col[i]
            );
        }
    }
}

/// A shared gas reservoir couples its legs: K_l[i][j] = n p A_i A_j / V, the derivative of
/// the gas forces that `dynamics` computes from p V^n = const.
#[test]
fn gas_reservoirs_couple_their_legs() {
    let model = presets::get("hexapod-6x3").unwrap();
    let dm = DynamicsModel::new(model, Some(&payload(1000.0)), 0.0, Default::default()).unwrap();
    let (modal, mut data) = Modal::new(model, &dm).unwrap();
    kinematics::inverse(model, &model.at_rest(&model.neutral), &mut data.kin);
    let with_gas = modal.stiffness(&mut data);
    // The same without the oil: only the gas part is left.
    let mut no_oil = model.clone();
    for l in &mut no_oil.legs {
        if l.actuator.gas_spring.is_none() {
            l.stiffness = Some(LegStiffness::Given(0.0));
        }
    }
    let gas_only = Modal {
        model: &no_oil,
        dm: &dm,
    }
    .stiffness(&mut data);
    assert!((with_gas - gas_only).norm() > 0.0);
    // K_l by central differences of the gas forces over each leg's stroke (the pressures
    // from p V^n = const, as the inverse dynamics computes them), then J^T K_l J.
    let mut kin = KinematicsData::new(&no_oil);
    kinematics::inverse(&no_oil, &no_oil.at_rest(&no_oil.neutral), &mut kin);
    let mut p = vec![0.0; dm.gas.len()];
    let mut forces = |kin: &KinematicsData| -> Vec<f64> {
        crate::physics::dynamics::gas_pressures(&no_oil, &dm, kin, &mut p);
        no_oil
            .legs
            .iter()
            .map(|l| {
                l.actuator.gas_spring.map_or(0.0, |g| {
                    let k = g.group.unwrap();
                    dm.gas[k].force(p[k], g.area_m2)
                })
            })
            .collect()
    };
    let eps = 1e-6;
    let n = no_oil.legs.len();
    let mut kl = nalgebra::DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        let (mut a, mut b) = (kin.clone(), kin.clone());
        a.legs[j].length -= eps;
        b.legs[j].length += eps;
        let (fa, fb) = (forces(&a), forces(&b));
        for i in 0..n {
            kl[(i, j)] = -(fb[i] - fa[i]) / (2.0 * eps);
        }
    }
    let jac = nalgebra::DMatrix::from_fn(n, 6, |i, k| kinematics::jacobian_row(&kin.legs[i])[k]);
    let kq = jac.transpose() * kl * jac;
    for i in 0..6 {
        for j in 0..6 {
            let d = (kq[(i, j)] - gas_only[(i, j)]).abs();
            assert!(
                d < 1e-5 * gas_only.abs().max(),
                "K[{i}][{j}]: {} vs {}",
                gas_only[(i, j)],
                kq[(i, j)]
            );
        }
    }
}

/// The large hydraulic hexapod at its initial pose against Wang et al. (their Table 1 and
/// their model's frequencies, [19.8487 42.1804 28.9790 41.1035 42.1804 19.8487] Hz). Its
/// cylinders are not printed: the bore was chosen for the lowest pair (19.85 Hz), so that
/// pair is a fit; the pattern (a pair, two singles, a pair, in this order) and the other
/// frequencies' ratios to the lowest are the comparison (within 7 %).
#[test]
fn the_large_hexapod_follows_the_paper() {
    let model = presets::get("hydraulic-natural-frequency").unwrap();
    let dm = DynamicsModel::new(model, None, 0.0, Default::default()).unwrap();
    let (modal, mut data) = Modal::new(model, &dm).unwrap();
    let f: Vec<f64> = modal
        .modes(&model.neutral, &mut data)
        .unwrap()
        .iter()
        .map(|m| m.frequency_hz)
        .collect();
    assert!(
        (f[0] - 19.8487).abs() < 0.01 && (f[1] - f[0]).abs() < 1e-6 * f[0],
        "{f:?}"
    );
    assert!((f[5] - f[4]).abs() < 1e-6 * f[4], "{f:?}");
    for (got, paper) in f[2..5].iter().zip([28.9790, 41.1035, 42.1804]) {
        let (r, rp) = (got / f[0], paper / 19.8487);
        assert!(
            (r / rp - 1.0).abs() < 0.07,
            "ratio {r} against the paper's {rp}"
        );
    }
}

/// Energy shares read as proportions on every preset, at neutral and tilted off it with an
/// off-axis payload (where DOF couple): each in [0, 1], summing to 1; and where no term
/// is negative they are the plain ratios phi_k (M phi)_k / phi^T M phi.
#[test]
fn energy_shares_are_proportions() {
    let heavy = Body {
        mass_kg: 2000.0,
        com: Vector3::new(0.3, -0.2, 0.8),
        inertia: Matrix3::from_diagonal(&Vector3::new(900.0, 1200.0, 700.0)),
    };
    let mut checked = 0;
    for name in presets::NAMES {
        let model = presets::get(name).unwrap();
        let Ok(dm) = DynamicsModel::new(model, Some(&heavy), 9.81, Default::default()) else {
            continue;
        };
        let Ok((modal, mut data)) = Modal::new(model, &dm) else {
            continue;
        };
        let mut q = model.neutral;
        q[3] += 0.05;
        q[4] -= 0.04;
        for q in [model.neutral, q] {
            let Ok(modes) = modal.modes(&q, &mut data) else {
                continue;
            };
            for m in modes {
                let sum: f64 = m.energy_share.iter().sum();
                assert!((sum - 1.0).abs() < 1e-12, "{name}: {:?}", m.energy_share);
                assert!(
                    m.energy_share.iter().all(|s| (0.0..=1.0).contains(s)),
                    "{name}: {:?}",
                    m.energy_share
                );
                checked += 1;
            }
        }
    }
    // Two poses of each preset with legs stiff enough for modes (two of them today).
    assert!(checked >= 24, "only {checked} modes were computed");
    let terms = [0.5, 0.3, -0.01, 0.21, 0.0, 0.0];
    let s = energy_shares(&terms);
    assert_eq!(s[2], 0.0);
    assert!((s[0] - 0.5 / 1.01).abs() < 1e-15 && (s.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    let plain = energy_shares(&[0.25, 0.25, 0.5, 0.0, 0.0, 0.0]);
    assert_eq!(plain, [0.25, 0.25, 0.5, 0.0, 0.0, 0.0]);
}
