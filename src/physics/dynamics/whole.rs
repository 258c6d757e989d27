//! The whole machine on the floor: platform and payload, every leg body and the fixed base,
//! as the floor must hold them (the base feet's balance, BRIEF section 7).

use nalgebra::{Matrix3, Vector3, Vector6};

use super::DynamicsModel;
use super::legs::{leg_accelerations, leg_motion};
use super::wrench::{body_wrench, stack};
use crate::description::WrenchDescription;
use crate::ground::pose::Motion;
use crate::model::kinematics::{self, KinematicsData};
use crate::model::{Body, Platform};

/// The whole machine at rest at the neutral pose as one body (mass and centre of mass in B;
/// no inertia): the scale of its feet's reactions.
pub(crate) fn machine_body(model: &Platform, dm: &DynamicsModel) -> Body {
    let m = model.at_rest(&model.neutral);
    let mut kin = KinematicsData::new(model);
    kinematics::inverse(model, &m, &mut kin);
    let (_, mass_kg, com) = machine_wrench(model, dm, &dm.external, &m, &kin);
    Body {
        mass_kg,
        com,
        inertia: Matrix3::zeros(),
    }
}

/// What the floor must supply to the whole machine, at B's origin in B: the sum over every
/// body (platform and payload, leg cylinders and rods, the fixed base) of m (a_c - g) and of
/// c x m (a_c - g) + dH_c/dt, less the external wrench on the payload; with the machine's
/// mass (kg) and centre of mass (m, in B).
pub(crate) fn machine_wrench(
    model: &Platform,
    dm: &DynamicsModel,
    ext: &WrenchDescription,
    m: &Motion,
    kin: &KinematicsData,
) -> (Vector6<f64>, f64, Vector3<f64>) {
    let mut w = body_wrench(&dm.body, &dm.gravity, ext, m);
    let f = Vector3::new(w[0], w[1], w[2]);
    let shift = m.position.cross(&f);
    w[3] += shift.x;
    w[4] += shift.y;
    w[5] += shift.z;
    let mut mass = dm.body.mass_kg + dm.base.mass_kg;
    let mut moment_of_mass =
        (m.position + m.rotation * dm.body.com) * dm.body.mass_kg + dm.base.com * dm.base.mass_kg;
    let base_f = -dm.gravity * dm.base.mass_kg;
    w += stack(&base_f, &dm.base.com.cross(&base_f));
    for (leg, s) in model.legs.iter().zip(&kin.legs) {
        let Some(li) = &leg.inertia else { continue };
        let lm = leg_motion(s);
        let (a1, a2) = leg_accelerations(li, s, &lm, &dm.gravity);
        let x1 = leg.base + s.unit * li.cylinder_com_m;
        let x2 = leg.base + s.unit * (s.length - li.rod_com_m);
        let (f1, f2) = (a1 * li.cylinder_mass_kg, a2 * li.rod_mass_kg);
        // Transverse inertia about each centre of mass, omega across the leg: dH/dt = I_t alpha.
        let spin = lm.alpha * li.transverse_kg_m2;
        w += stack(&(f1 + f2), &(x1.cross(&f1) + x2.cross(&f2) + spin));
        mass += li.cylinder_mass_kg + li.rod_mass_kg;
        moment_of_mass += x1 * li.cylinder_mass_kg + x2 * li.rod_mass_kg;
    }
    let com = if mass > 0.0 {
        moment_of_mass / mass
    } else {
        Vector3::zeros()
    };
    (w, mass, com)
}

#[cfg(test)]
/// Kinetic and potential energy of every body (J), for the power-balance check: platform body
/// and leg bodies from their own velocities (recomputed here from the motion, independently
/// of the force path); gas energy not included.
pub(crate) fn mechanical_energy(
    model: &Platform,
    dm: &DynamicsModel,
    m: &Motion,
    kin: &KinematicsData,
) -> f64 {
    let b = &dm.body;
    let c = m.rotation * b.com;
    let w = m.angular_velocity;
    let v_c = m.velocity + w.cross(&c);
    let inertia = m.rotation * b.inertia * m.rotation.transpose();
    let x_c = m.position + c;
    let mut e = 0.5 * b.mass_kg * v_c.norm_squared() + 0.5 * w.dot(&(inertia * w))
        - b.mass_kg * dm.gravity.dot(&x_c);
    for (leg, s) in model.legs.iter().zip(&kin.legs) {
        let Some(li) = &leg.inertia else { continue };
        let v_p = m.velocity + w.cross(&s.r);
        let du = (v_p - s.unit * s.rate) / s.length;
        let omega = s.unit.cross(&du);
        let (d1, d2) = (li.cylinder_com_m, li.rod_com_m);
        let v1 = du * d1;
        let v2 = s.unit * s.rate + du * (s.length - d2);
        let x1 = leg.base + s.unit * d1;
        let x2 = leg.base + s.unit * (s.length - d2);
        e += 0.5 * li.cylinder_mass_kg * v1.norm_squared()
            + 0.5 * li.rod_mass_kg * v2.norm_squared()
            + 0.5 * li.transverse_kg_m2 * omega.norm_squared()
            - li.cylinder_mass_kg * dm.gravity.dot(&x1)
            - li.rod_mass_kg * dm.gravity.dot(&x2);
    }
    e
}
