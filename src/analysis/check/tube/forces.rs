//! The force limits in the tube (docs/certification.md, "Forces in the tube"). Each actuated
//! leg's push and pull are widened over every acceleration of the tube, at the commanded
//! pose and velocity, and over the leg's own rate range (its friction and force-speed
//! curve). At a fixed pose and velocity the wrench the motion needs is affine in the
//! platform's acceleration, W = M_q xi' + h, so a change d xi' changes it by M_q d xi'
//! exactly; and with S the force program's right inverse (`ForceData::responses`,
//! A S = 1), f + S M_q d xi' balances the changed wrench. So when every leg keeps its
//! capacity with |(S M_q d xi')_i| at its largest, a distribution within the capacities
//! exists for every acceleration in the tube.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::super::intervals::ViolationKind;
use super::report::Least;
use super::{Tube, TubeUse};
use crate::ground::pose::Motion;
use crate::model::{Leg, Platform};
use crate::physics::dynamics::{self, DynamicsModel};
use crate::physics::state::StateData;

/// The two force limits the tube widens, in the order of `ForceTube::least`.
pub const FORCE_KINDS: [ViolationKind; 2] = [ViolationKind::ForcePush, ViolationKind::ForcePull];

/// The tube's accelerations and rates as they reach the leg forces, with what it has
/// measured so far.
pub(in crate::analysis::check) struct ForceTube {
    tube: Tube,
    /// e_a (m/s^2).
    accel_m_s2: f64,
    /// Sum |rho_j| / lambda_min(G) (1/m): |d alpha| <= this times e_a (`angular_reach`).
    angular_per_accel: f64,
    /// The platform joints' centroid in P (m).
    centroid_p: Vector3<f64>,
    /// Scratch for the program's responses (6 per unknown).
    responses: Vec<f64>,
    /// Per leg, this sample's bound on |d f| from the tube's accelerations (N).
    force_n: Vec<f64>,
    /// Per leg, this sample's rate allowance (m/s).
    rate_m_s: Vec<f64>,
    /// Per leg, push and pull: (margin left in the tube, allowance, time), the least kept.
    least: Vec<[Least; 2]>,
}

/// One leg limit's worst value in the tube (N, as the monitor's value: the force for push,
/// minus it for pull) and its limit there, beside the commanded ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::analysis::check) struct Worst {
    pub value: f64,
    pub limit: f64,
    /// The commanded margin: the commanded limit less the commanded value (N).
    pub commanded_margin: f64,
}

impl ForceTube {
    pub fn new(tube: &Tube, model: &Platform, dm: &DynamicsModel) -> Self {
        let (centroid_p, angular_per_accel) = angular_reach(model);
        let n = model.legs.len();
        Self {
            tube: tube.clone(),
            accel_m_s2: tube.acceleration_m_s2,
            angular_per_accel,
            centroid_p,
            responses: vec![0.0; 6 * dm.program.unknowns.len()],
            force_n: vec![0.0; n],
            rate_m_s: vec![0.0; n],
            least: vec![[(f64::INFINITY, 0.0, 0.0); 2]; n],
        }
    }

    /// This sample's widening, from its evaluated state `state` (forces solved) of motion `m`.
    /// The joints' accelerations within e_a of the commanded ones bound the body's:
    /// |d a_c| <= e_a at the joints' centroid c and |d alpha| <= B = `angular_per_accel` e_a;
    /// with d a_P = d a_c + c x d alpha, d W = M_q T [d a_c; d alpha], T = [[1, [c]x], [0, 1]],
    /// and row g_i = (S_i M_q T) gives |d f_i| <= e_a |g_i,lin| + B |g_i,ang|.
    pub fn set_state(
        &mut self,
        model: &Platform,
        dm: &DynamicsModel,
        m: &Motion,
        state: &StateData,
    ) {
        for (i, s) in state.kin.legs.iter().enumerate() {
            self.rate_m_s[i] = self.tube.at(i, s).rate_m_s;
        }
        self.force_n.iter_mut().for_each(|f| *f = 0.0);
        let Some(dd) = state.dynamics.as_ref().filter(|_| self.accel_m_s2 > 0.0) else {
            return;
        };
        let mq = dynamics::mass_matrix(model, &dm.body, &m.rotation, &state.kin);
        let c = m.rotation * self.centroid_p;
        let mut t = Matrix6::identity();
        t.fixed_view_mut::<3, 3>(0, 3).copy_from(&c.cross_matrix());
        let mqt = mq * t;
        dd.program.responses(&dm.program, &mut self.responses);
        let (ea, b) = (self.accel_m_s2, self.accel_m_s2 * self.angular_per_accel);
        for (k, &i) in model.actuated.iter().enumerate() {
            let row = nalgebra::RowVector6::from_row_slice(&self.responses[6 * k..6 * k + 6]);
            let g = row * mqt;
            let lin = Vector3::new(g[0], g[1], g[2]).norm();
            let ang = Vector3::new(g[3], g[4], g[5]).norm();
            let raw = ea * lin + if ang == 0.0 { 0.0 } else { b * ang };
            // Slack for rounding: the program's solve and the mass matrix round apart.
            let bound = raw * (1.0 + 1e-9) + 1e-12 * (dd.forces[i].abs() + raw);
            self.force_n[i] = if bound >= 0.0 { bound } else { f64::INFINITY };
        }
    }

    /// Leg `i`'s push and pull in the tube at this sample (`set_state`), from its commanded
    /// force `f` (N), rate (m/s) and capacity there `cap` (N): the force widened by its
    /// allowance and the friction's spread over the rate range, against the least capacity
    /// over it. A tube of no width gives the commanded values to the bit.
    pub fn worst(&self, leg: &Leg, i: usize, f: f64, rate: f64, cap: (f64, f64)) -> [Worst; 2] {
        let (by, df) = (self.rate_m_s[i], self.force_n[i]);
        let (rise, fall) = leg.friction.map_or((0.0, 0.0), |fr| fr.spread(rate, by));
        let least = leg.least_capacity(rate, by).unwrap_or(cap);
        [
            Worst {
                value: f + (df + rise),
                limit: least.0.min(cap.0),
                commanded_margin: cap.0 - f,
            },
            Worst {
                value: -f + (df + fall),
                limit: least.1.min(cap.1),
                commanded_margin: cap.1 + f,
            },
        ]
    }

    /// Note leg `i`'s limit `j` (`FORCE_KINDS`) at `t`.
    pub fn note(&mut self, i: usize, j: usize, w: &Worst, t: f64) {
        let margin = w.limit - w.value;
        let slot = &mut self.least[i][j];
        if margin < slot.0 {
            *slot = (margin, w.commanded_margin - margin, t);
        }
    }

    /// Per force limit, the leg and sample where the tube left the least margin.
    pub fn uses(&self, model: &Platform) -> Vec<TubeUse> {
        let mut out = Vec::new();
        for (j, &kind) in FORCE_KINDS.iter().enumerate() {
            let least = (self.least.iter().enumerate())
                .filter(|(_, l)| l[j].0 < f64::INFINITY)
                .min_by(|a, b| a.1[j].0.total_cmp(&b.1[j].0));
            let Some((i, l)) = least else { continue };
            let (margin, allowance, time_s) = l[j];
            let commanded = margin + allowance;
            out.push(TubeUse {
                kind,
                leg: i + 1,
                leg_name: model.legs[i].name.clone(),
                time_s,
                margin_commanded: commanded,
                allowance,
                margin_in_tube: margin,
                share: (commanded > 0.0).then(|| allowance / commanded),
                unit: "N",
            });
        }
        out
    }
}

/// The platform joints' centroid c in P and B = sum |rho_j| / lambda_min(G) (1/m), with
/// rho_j = p_j - c and G = sum (|rho_j|^2 1 - rho_j rho_j^T). For a rigid change of the
/// acceleration field, d a_j = d a_c + d alpha x rho_j, so sum rho_j x d a_j = G d alpha
/// (sum rho_j = 0) and d a_c is the mean of the d a_j: |d a_j| <= e_a at every joint gives
/// |d a_c| <= e_a and |d alpha| <= B e_a. A pivot's centre joins the joints (it does not
/// move at all). Points on one line bound no rotation (infinite).
fn angular_reach(model: &Platform) -> (Vector3<f64>, f64) {
    let pivot = model.mobility.pivot().map(|(_, c)| *c);
    let points: Vec<Vector3<f64>> = (model.legs.iter().map(|l| l.platform))
        .chain(pivot)
        .collect();
    let c = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let mut g = Matrix3::zeros();
    let mut reach = 0.0;
    for p in &points {
        let rho = p - c;
        g += Matrix3::identity() * rho.norm_squared() - rho * rho.transpose();
        reach += rho.norm();
    }
    let least = g.symmetric_eigenvalues().min();
    if least > 1e-12 * g.trace() {
        (c, reach / least)
    } else {
        (c, f64::INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::model::presets;
    use crate::physics::machine::Machine;
    use crate::physics::state::{self, Ask, Distribution};

    /// `preset` carrying a 2 t payload 0.4 m above and 0.1 m beside P's origin (its rotation
    /// matters), under standard gravity.
    fn loaded(preset: &str) -> Machine {
        let model = presets::get(preset).unwrap();
        let body = crate::model::Body {
            mass_kg: 2000.0,
            com: Vector3::new(0.1, 0.0, 0.4),
            inertia: Matrix3::from_diagonal(&Vector3::new(800.0, 900.0, 1200.0)),
        };
        let dm = DynamicsModel::new(model, Some(&body), 9.80665, Default::default()).unwrap();
        Machine::of(model, dm).unwrap()
    }

    /// The least-squares leg forces of `machine` in motion `m`.
    fn forces(machine: &Machine, m: &Motion, d: &mut StateData) -> Vec<f64> {
        let ask = Ask {
            forces: Some(Distribution::LeastSquares),
            supports: false,
        };
        state::evaluate(machine, m, ask, d).unwrap();
        d.dynamics.as_ref().unwrap().forces.clone()
    }

    /// The tube's force allowances at the commanded motion `m`, with e_a = `ea`.
    fn allowances(machine: &Machine, m: &Motion, ea: f64) -> (ForceTube, Vec<f64>) {
        let model = &machine.platform;
        let dm = machine.dynamics.as_ref().unwrap();
        let te = super::super::TrackingError {
            acceleration_m_s2: Some(ea),
            ..Default::default()
        };
        let mut ft = ForceTube::new(&Tube::new(&te, model).unwrap(), model, dm);
        let mut d = StateData::new(machine);
        let f = forces(machine, m, &mut d);
        ft.set_state(model, dm, m, &d);
        (ft, f)
    }

    fn motion(preset: &str, q: [f64; 6], qd: [f64; 6], qdd: [f64; 6]) -> Motion {
        let model = presets::get(preset).unwrap();
        let q: [f64; 6] = std::array::from_fn(|k| model.neutral[k] + q[k]);
        model.motion(&q, &qd, &qdd)
    }

    /// The platform's motion `m` with its acceleration changed by d a (of P's origin) and
    /// d alpha.
    fn accelerated(m: &Motion, da: Vector3<f64>, dalpha: Vector3<f64>) -> Motion {
        Motion {
            acceleration: m.acceleration + da,
            angular_acceleration: m.angular_acceleration + dalpha,
            ..*m
        }
    }

    fn coords(scale: f64) -> impl Strategy<Value = [f64; 6]> {
        prop::array::uniform6(-scale..scale)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// Any rigid change of the platform's acceleration whose joints move by at most e_a
        /// changes every actuated leg's force (the whole inverse dynamics evaluated again)
        /// by at most its allowance.
        #[test]
        fn the_force_allowance_bounds_every_acceleration_in_the_tube(
            preset in prop::sample::select(presets::NAMES.to_vec()),
            q in coords(0.03), qd in coords(0.2), qdd in coords(2.0),
            da in prop::array::uniform3(-1.0..1.0f64),
            dalpha in prop::array::uniform3(-1.0..1.0f64),
            ea in 0.01..5.0f64,
        ) {
            let machine = loaded(preset);
            let model = &machine.platform;
            let m = motion(preset, q, qd, qdd);
            let (da, dalpha) = (Vector3::from(da), Vector3::from(dalpha));
            let joints = model.legs.iter().map(|l| (da + dalpha.cross(&(m.rotation * l.platform))).norm());
            let worst = joints.fold(0.0, f64::max);
            prop_assume!(worst > 1e-9);
            let s = ea / worst;
            let (ft, f) = allowances(&machine, &m, ea);
            let mut d = StateData::new(&machine);
            let changed = forces(&machine, &accelerated(&m, da * s, dalpha * s), &mut d);
            for &i in &model.actuated {
                let df = (changed[i] - f[i]).abs();
                prop_assert!(df <= ft.force_n[i], "leg {i}: |df| {df} > {}", ft.force_n[i]);
            }
        }
    }

    /// The allowance is the forces' sensitivity to the acceleration taken at its worst over
    /// |d a_c| <= e_a and |d alpha| <= B e_a: finite differences of the whole inverse
    /// dynamics (exact for an affine map) along the six axes give the same rows g_i.
    #[test]
    fn the_force_allowance_is_the_inverse_dynamics_sensitivity() {
        for preset in presets::NAMES {
            let machine = loaded(preset);
            let model = &machine.platform;
            let m = motion(
                preset,
                [0.01, -0.02, 0.02, 0.01, 0.0, -0.01],
                [0.1; 6],
                [1.0; 6],
            );
            let ea = 0.7;
            let (ft, f) = allowances(&machine, &m, ea);
            let c = m.rotation * ft.centroid_p;
            let mut d = StateData::new(&machine);
            let axes: Vec<Vec<f64>> = (0..6)
                .map(|k| {
                    let e = Vector3::ith(k % 3, 1.0);
                    let (da, dalpha) = if k < 3 {
                        (e, Vector3::zeros())
                    } else {
                        (c.cross(&e), e)
                    };
                    forces(&machine, &accelerated(&m, da, dalpha), &mut d)
                })
                .collect();
            for &i in &model.actuated {
                let g: Vec<f64> = axes.iter().map(|a| a[i] - f[i]).collect();
                let norm = |s: &[f64]| s.iter().map(|v| v * v).sum::<f64>().sqrt();
                let want = ea * norm(&g[..3]) + ea * ft.angular_per_accel * norm(&g[3..]);
                let got = ft.force_n[i];
                assert!(
                    (got - want).abs() <= 1e-6 * (want + f[i].abs() + 1.0),
                    "{preset} leg {i}: allowance {got}, differences give {want}"
                );
                assert!(got >= want, "{preset} leg {i}: {got} < {want}");
            }
        }
    }

    /// Joints on a circle of radius r (in a plane) bound the rotation by 2 e_a / r: G's least
    /// eigenvalue is n r^2 / 2 and sum |rho_j| = n r.
    #[test]
    fn joints_on_a_circle_bound_the_rotation_by_two_over_the_radius() {
        let mut model = presets::get("flight-simulator").unwrap().clone();
        let r = 1.3;
        let n = model.legs.len();
        for (j, l) in model.legs.iter_mut().enumerate() {
            let a = std::f64::consts::TAU * j as f64 / n as f64;
            l.platform = Vector3::new(0.2 + r * a.cos(), -0.1 + r * a.sin(), 0.3);
        }
        let (c, b) = angular_reach(&model);
        assert!((c - Vector3::new(0.2, -0.1, 0.3)).norm() < 1e-12, "{c}");
        assert!((b - 2.0 / r).abs() < 1e-12, "{b}");
        for l in model.legs.iter_mut() {
            l.platform = Vector3::new(l.platform.x, 0.0, 0.0);
        }
        assert_eq!(angular_reach(&model).1, f64::INFINITY);
    }

    /// Over a rate range the least capacity and the friction's rise and fall hold against a
    /// dense sampling of the range, and they are reached (to the sampling's step); a range
    /// of no width gives the commanded capacity and no spread, to the bit.
    #[test]
    fn the_rate_range_bounds_the_capacity_and_the_friction() {
        let mut leg = presets::get("hexapod-6x3").unwrap().legs[0].clone();
        leg.actuator.capacity = Some((9e4, 7e4));
        leg.actuator.speed_curve = vec![[0.1, 1e5], [0.3, 6e4], [0.35, 8e4], [0.6, 3e4]];
        let fr = crate::model::Friction {
            coulomb_n: 800.0,
            viscous_n_s_m: 2000.0,
            smoothing_m_s: 0.02,
        };
        let ranges = [
            (0.32, 0.02),
            (0.3, 0.04),
            (-0.2, 0.25),
            (0.01, 0.03),
            (0.5, 0.0),
            (0.0, 1.0),
        ];
        for (rate, by) in ranges {
            let least = leg.least_capacity(rate, by).unwrap();
            let (rise, fall) = fr.spread(rate, by);
            let (mut cap, mut up, mut down) = ((f64::INFINITY, f64::INFINITY), 0.0f64, 0.0f64);
            for k in 0..=20_000 {
                let r = rate - by + 2.0 * by * k as f64 / 20_000.0;
                let c = leg.capacity_at(r).unwrap();
                cap = (cap.0.min(c.0), cap.1.min(c.1));
                up = up.max(fr.force(r) - fr.force(rate));
                down = down.max(fr.force(rate) - fr.force(r));
            }
            assert!(
                least.0 <= cap.0 && least.1 <= cap.1,
                "{rate} {by}: {least:?} {cap:?}"
            );
            assert!(
                cap.0 - least.0 < 1.0 && cap.1 - least.1 < 1.0,
                "{least:?} {cap:?}"
            );
            assert!(
                rise >= up && fall >= down && rise - up < 1e-6 && fall - down < 1e-6,
                "{rate} {by}: {rise} {up} {fall} {down}"
            );
        }
        assert_eq!(leg.least_capacity(0.32, 0.0), leg.capacity_at(0.32));
        assert_eq!(fr.spread(0.32, 0.0), (0.0, 0.0));
        assert!(fr.spread(0.1, f64::INFINITY).0.is_infinite());
    }

    /// A tube of no width widens nothing: the worst push and pull are the commanded force
    /// and capacity, to the bit.
    #[test]
    fn a_tube_of_no_width_widens_no_force() {
        let machine = loaded("hexapod-6x3");
        let model = &machine.platform;
        let m = motion("hexapod-6x3", [0.0; 6], [0.2; 6], [2.0; 6]);
        let (ft, f) = allowances(&machine, &m, 0.0);
        for &i in &model.actuated {
            let [push, pull] = ft.worst(&model.legs[i], i, f[i], 0.3, (5e4, 4e4));
            assert_eq!((push.value, push.limit), (f[i], 5e4));
            assert_eq!((pull.value, pull.limit), (-f[i], 4e4));
        }
    }
}
