//! Payload hinge reactions and the force-angle stability measure (BRIEF section 7).
//!
//! Kinetostatics (d'Alembert): at each sample the payload needs the wrench
//! W = [m (a_c - g) - F_ext; I alpha + omega x I omega + c x m (a_c - g) - M_ext] at P's origin,
//! and its m >= 3 hinges must supply it: sum_j [r_j; h_j x r_j] = W with r_j the force the
//! platform puts on the payload at hinge j (position h_j). Each hinge is
//! - bolted: any direction, |r_j| <= capacity when given;
//! - resting: unilateral along its normal n_j with Coulomb friction, |r_t| <= mu r_n
//!   (a second-order cone), |r_j| <= capacity when given;
//! - bipod: in the plane of its two struts (normal given), |r_j| <= capacity when given.
//!
//! The reactions are the `feasibility` program's least-norm answer; the solver is only
//! called where a cone binds. With three resting hinges in a plane the normal reactions are
//! statically determinate (three equations: F_n, and the two tilting moments), so the lift-off
//! margin does not depend on the objective.
//!
//! Force-angle stability (Papadopoulos and Rey 1996): over the support polygon of the resting
//! hinges, for each edge axis a_i with l_i the normal from the centre of mass to the edge,
//! f_i* = (1 - a a^T) f_r + (l_i^ x (a a^T) n_r) / |l_i| and theta_i = sigma_i
//! acos(f_i*^ . l_i^), sigma_i = +1 when (l_i^ x f_i*^) . a_i > 0 (f points inside). The
//! measure is min_i theta_i: zero at the onset of tip-over, negative beyond.

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::description::{HingeDescription, WrenchDescription};
use crate::ground::error::{Errors, Result};
use crate::ground::pose::Motion;
use crate::model::HingeKind;
use crate::model::kinematics::KinematicsData;
use crate::model::{Body, Platform};
use crate::physics::dynamics::{self, DynamicsModel};
use crate::physics::feasibility::{Cone, ForceData, ForceProgram, Outcome, Status, Unknown};

/// Most hinges of one payload.
pub(crate) const MAX_HINGES: usize = 16;

/// One validated hinge.
#[derive(Debug, Clone, PartialEq)]
pub struct Hinge {
    pub name: String,
    pub position: Vector3<f64>,
    pub kind: HingeKind,
    pub normal: Vector3<f64>,
    /// Unit directions (in P) of the hinge's unknowns: (t1, t2, n) for bolted and resting,
    /// two in-plane directions for a bipod.
    pub basis: Vec<Vector3<f64>>,
    /// Index of its first unknown.
    pub first: usize,
}

/// The hinges of a payload, validated, with their force program (the Model).
#[derive(Debug, Clone)]
pub struct HingeModel {
    pub payload: Body,
    pub hinges: Vec<Hinge>,
    pub program: ForceProgram,
    /// Support polygon of the resting hinges, counter-clockwise about `support_normal`, in P.
    pub support: Vec<Vector3<f64>>,
    pub support_normal: Vector3<f64>,
    /// Every hinge resting on one plane with one normal: the largest friction coefficient,
    /// for the quick infeasibility certificates of `decide`.
    pub planar_mu: Option<f64>,
}

/// One support checked under `f`; `None` when its directions are missing (errors pushed).
/// Its `first` unknown is set when it joins a program (`add_unknowns`).
fn hinge(d: &HingeDescription, name: String, f: &str, e: &mut Errors) -> Option<Hinge> {
    use crate::ground::ceilings as c;
    e.bounded3(&format!("{f}.position_m"), d.position_m, c::POSITION_M, "m");
    e.bounded3(&format!("{f}.normal_p"), d.normal_p, c::POSITION_M, "");
    if d.name
        .as_ref()
        .is_some_and(|n| n.chars().count() > c::NAME_CHARS)
    {
        e.push(
            format!("{f}.name"),
            format!("longer than {} characters", c::NAME_CHARS),
        );
    }
    let normal = nonzero(d.normal_p, &format!("{f}.normal_p"), e)?;
    if let Some(cap) = d.capacity_n {
        e.positive_bounded(&format!("{f}.capacity_n"), cap, c::FORCE_N, "N");
    }
    let kind = d.kind(f, e);
    let (t1, t2) = tangents(&normal);
    let basis = match kind {
        HingeKind::Bolted => vec![t1, t2, normal],
        HingeKind::Resting {
            friction_coefficient: mu,
        } => {
            if !(mu.is_finite() && mu > 0.0 && mu <= c::FRICTION_COEFFICIENT) {
                e.push(
                    format!("{f}.friction_coefficient"),
                    format!(
                        "a resting hinge needs a friction coefficient > 0 and at most {}: a \
                         frictionless one cannot hold any lateral load",
                        c::FRICTION_COEFFICIENT
                    ),
                );
            }
            vec![t1, t2, normal]
        }
        HingeKind::Bipod { plane_normal_p } => {
            e.bounded3(
                &format!("{f}.plane_normal_p"),
                plane_normal_p,
                c::POSITION_M,
                "",
            );
            let (a, b) = tangents(&nonzero(plane_normal_p, &format!("{f}.plane_normal_p"), e)?);
            vec![a, b]
        }
    };
    Some(Hinge {
        name,
        position: Vector3::from(d.position_m),
        kind,
        normal,
        basis,
        first: 0,
    })
}

/// `v` as a unit vector, or an error when it is (numerically) zero.
fn nonzero(v: [f64; 3], field: &str, e: &mut Errors) -> Option<Vector3<f64>> {
    let v = Vector3::from(v);
    if v.norm() > 1e-9 {
        Some(v.normalize())
    } else {
        e.push(field, "must be a non-zero vector".to_string());
        None
    }
}

/// The hinge's unknowns (one per basis direction, weighted by the held weight, from
/// `h.first` on), its friction cone when it rests and its capacity cone when it has one.
fn add_unknowns(h: &mut Hinge, capacity: Option<f64>, weight: f64, p: &mut ForceProgram) {
    let first = p.unknowns.len();
    h.first = first;
    for k in 0..h.basis.len() {
        p.unknowns.push(Unknown {
            name: format!("{} component {}", h.name, k + 1),
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
            weight,
        });
    }
    if let HingeKind::Resting {
        friction_coefficient,
    } = h.kind
    {
        p.cones.push(Cone::Friction {
            normal: first + 2,
            tangents: [first, first + 1],
            mu: friction_coefficient.max(1e-12),
        });
        p.cone_names.push(h.name.clone());
    }
    if let Some(cap) = capacity {
        p.cones.push(Cone::Norm {
            first,
            len: h.basis.len(),
            cap,
        });
        p.cone_names.push(h.name.clone());
    }
}

/// Two unit vectors completing `n` to a right-handed frame (t1, t2, n).
fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = n.cross(&helper).normalize();
    (t1, n.cross(&t1))
}

impl HingeModel {
    /// Validate hinges for `payload`; `field` is the request path of the hinge list.
    pub fn new(desc: &[HingeDescription], payload: &Body, field: &str) -> Result<Self> {
        Self::with_noun(desc, payload, field, "hinge")
    }

    /// `new`, naming unnamed supports `{noun} k` (e.g. `foot 2`).
    pub(crate) fn with_noun(
        desc: &[HingeDescription],
        payload: &Body,
        field: &str,
        noun: &str,
    ) -> Result<Self> {
        let mut e = Errors::default();
        if desc.len() < 3 || desc.len() > MAX_HINGES {
            e.push(
                field,
                format!(
                    "needs 3 to {MAX_HINGES} supports ({noun}s), not {}",
                    desc.len()
                ),
            );
        }
        if payload.mass_kg <= 0.0 {
            e.push(
                field,
                format!("{noun}s hold a body: give a payload with a positive mass"),
            );
        }
        let weight = (payload.mass_kg * dynamics::STANDARD_GRAVITY).max(1.0);
        let mut program = ForceProgram {
            unknowns: Vec::new(),
            cones: Vec::new(),
            cone_names: Vec::new(),
            length_m: 0.0,
        };
        let mut hinges = Vec::new();
        for (j, d) in desc.iter().enumerate() {
            let name = d
                .name
                .clone()
                .unwrap_or_else(|| format!("{noun} {}", j + 1));
            if let Some(mut h) = hinge(d, name, &format!("{field}[{j}]"), &mut e) {
                add_unknowns(&mut h, d.capacity_n, weight, &mut program);
                hinges.push(h);
            }
        }
        program.length_m = hinges
            .iter()
            .map(|h| (h.position - payload.com).norm())
            .fold(0.0, f64::max)
            .max(1e-3);
        let (support, support_normal) = support_polygon(&hinges);
        let planar_mu = planar(&hinges, &support_normal, program.length_m);
        let model = HingeModel {
            payload: *payload,
            hinges,
            program,
            support,
            support_normal,
            planar_mu,
        };
        if e.is_empty() && model.is_degenerate() {
            e.push(
                field,
                "the hinges cannot hold the payload against every wrench (all on one line, or \
                 bipods and resting hinges that leave a direction free)"
                    .to_string(),
            );
        }
        e.finish(model)
    }

    /// The hinge columns span fewer than six wrench directions.
    fn is_degenerate(&self) -> bool {
        let mut d = ForceData::new(&self.program);
        self.set_columns(&mut d);
        d.w = Vector6::repeat(1.0);
        d.least_squares(&self.program).is_err()
    }

    /// Columns of the hinge unknowns in the supports' own frame: [d; h x d].
    fn set_columns(&self, d: &mut ForceData) {
        for h in &self.hinges {
            for (k, u) in h.basis.iter().enumerate() {
                let c = h.position.cross(u);
                d.set_column(h.first + k, &Vector6::new(u.x, u.y, u.z, c.x, c.y, c.z));
            }
        }
    }
}

/// Resting hinges' convex hull in the plane across their mean normal, counter-clockwise
/// about it (monotone chain); empty with fewer than three.
fn support_polygon(hinges: &[Hinge]) -> (Vec<Vector3<f64>>, Vector3<f64>) {
    let resting: Vec<&Hinge> = hinges
        .iter()
        .filter(|h| matches!(h.kind, HingeKind::Resting { .. }))
        .collect();
    let n = resting
        .iter()
        .map(|h| h.normal)
        .sum::<Vector3<f64>>()
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::z);
    if resting.len() < 3 {
        return (Vec::new(), n);
    }
    let (e1, e2) = tangents(&n);
    let mut pts: Vec<(f64, f64, Vector3<f64>)> = resting
        .iter()
        .map(|h| (h.position.dot(&e1), h.position.dot(&e2), h.position))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let cross = |o: &(f64, f64, _), a: &(f64, f64, _), b: &(f64, f64, _)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64, Vector3<f64>)> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64, Vector3<f64>)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        return (Vec::new(), n);
    }
    (hull.into_iter().map(|p| p.2).collect(), n)
}

/// The largest friction coefficient when every hinge rests, with one normal, on one plane.
fn planar(hinges: &[Hinge], n: &Vector3<f64>, length: f64) -> Option<f64> {
    let first = hinges.first()?.position;
    let mut mu_max: f64 = 0.0;
    for h in hinges {
        let HingeKind::Resting {
            friction_coefficient,
        } = h.kind
        else {
            return None;
        };
        if (h.normal - n).norm() > 1e-9 || (h.position - first).dot(n).abs() > 1e-9 * length {
            return None;
        }
        mu_max = mu_max.max(friction_coefficient);
    }
    Some(mu_max)
}

/// Per-call workspace and per-sample result of the hinge balance (the Data).
#[derive(Debug)]
pub struct HingeData {
    pub program: ForceData,
    /// Reaction on the payload per hinge, in P (N).
    pub reactions: Vec<Vector3<f64>>,
    /// Force-angle stability measure (rad; < 0: tipping), when a support polygon exists.
    pub stability_rad: Option<f64>,
}

impl HingeData {
    pub fn new(hm: &HingeModel) -> Self {
        let mut program = ForceData::new(&hm.program);
        // The balance is written in the supports' own frame (P for hinges, B for feet), where
        // the columns [d; h x d] never change: set once, factorised once.
        hm.set_columns(&mut program);
        Self {
            program,
            reactions: vec![Vector3::zeros(); hm.hinges.len()],
            stability_rad: None,
        }
    }

    /// The wrench `w` (in B, at the frame's origin) in the supports' frame at attitude `r`,
    /// set as the program's right-hand side.
    #[inline]
    fn local(&mut self, w: &Vector6<f64>, r: &Matrix3<f64>) -> Vector6<f64> {
        let rt = r.transpose();
        let f = rt * Vector3::new(w[0], w[1], w[2]);
        let m = rt * Vector3::new(w[3], w[4], w[5]);
        let wl = Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
        self.program.w = wl;
        wl
    }
}

/// What a set of supports must hold at one instant: the wrench (in B, at the origin of the
/// supports' frame), that frame's attitude, and the held body's centre of mass in it (for the
/// force-angle measure). The payload's hinges sit in P; the base's feet in B.
#[derive(Debug, Clone, Copy)]
pub struct Load {
    pub wrench: Vector6<f64>,
    pub frame: Matrix3<f64>,
    pub com: Vector3<f64>,
}

impl Load {
    /// The payload on its hinges at motion `m` (its Newton-Euler wrench, at P's origin).
    #[inline]
    pub fn payload(
        hm: &HingeModel,
        gravity: &Vector3<f64>,
        ext: &WrenchDescription,
        m: &Motion,
    ) -> Self {
        Self {
            wrench: dynamics::body_wrench(&hm.payload, gravity, ext, m),
            frame: m.rotation,
            com: hm.payload.com,
        }
    }

    /// The whole machine on its feet (every body, at B's origin).
    #[inline]
    pub fn machine(
        model: &Platform,
        dm: &DynamicsModel,
        ext: &WrenchDescription,
        m: &Motion,
        kin: &KinematicsData,
    ) -> Self {
        let (wrench, _, com) = dynamics::machine_wrench(model, dm, ext, m, kin);
        Self {
            wrench,
            frame: Matrix3::identity(),
            com,
        }
    }
}

/// The supports' reactions for `load` (in their own frame) and the force-angle measure.
pub(crate) fn balance(hm: &HingeModel, load: &Load, out: &mut HingeData) -> Outcome {
    let w = out.local(&load.wrench, &load.frame);
    let com = &load.com;
    let o = out.program.solve(&hm.program);
    for (h, r) in hm.hinges.iter().zip(out.reactions.iter_mut()) {
        *r = h
            .basis
            .iter()
            .enumerate()
            .map(|(k, d)| d * out.program.x[h.first + k])
            .sum();
    }
    out.stability_rad = force_angle(hm, &w, com);
    o
}

/// Proof that no reactions exist, for hinges resting on one plane with one normal n: the
/// whole body slides (|F_t| > mu_max F_n, or F_n < 0), or it tips about an edge (p, a) of
/// the support polygon. Normal reactions at points left of a push with a moment
/// a . ((h - p) x n) n_h >= 0 about the edge, and tangential ones have none about it, so the
/// supports' moment about every edge, a . (M - p x F), must be >= 0. Wrench (F, M) at the
/// frame's origin, in the supports' frame.
fn certainly_infeasible(hm: &HingeModel, f: &Vector3<f64>, m: &Vector3<f64>) -> bool {
    let Some(mu) = hm.planar_mu else {
        return false;
    };
    let tol = 1e-9 * hm.program.unknowns[0].weight;
    let n = hm.support_normal;
    let f_n = f.dot(&n);
    let f_t = (f - n * f_n).norm();
    if f_n < -tol || f_t > mu * f_n + tol {
        return true;
    }
    let k = hm.support.len();
    (0..k).any(|i| {
        let (p, q) = (hm.support[i], hm.support[(i + 1) % k]);
        let a = (q - p).normalize();
        a.dot(&(m - p.cross(f))) < -tol * hm.program.length_m
    })
}

/// `balance` as a yes/no answer (`ForceData::decide`), without reactions or measure.
pub(crate) fn decide(hm: &HingeModel, load: &Load, out: &mut HingeData) -> Status {
    let w = out.local(&load.wrench, &load.frame);
    let f = Vector3::new(w[0], w[1], w[2]);
    let m = Vector3::new(w[3], w[4], w[5]);
    if certainly_infeasible(hm, &f, &m) {
        return Status::Infeasible;
    }
    out.program.decide(&hm.program)
}

/// Normal and tangential parts of hinge j's reaction (N).
pub fn split(h: &Hinge, r: &Vector3<f64>) -> (f64, f64) {
    let n = r.dot(&h.normal);
    (n, (r - h.normal * n).norm())
}

/// Papadopoulos-Rey force-angle measure (rad) of the needed wrench `w` (in the supports'
/// frame).
fn force_angle(hm: &HingeModel, w: &Vector6<f64>, com: &Vector3<f64>) -> Option<f64> {
    let k = hm.support.len();
    if k < 3 {
        return None;
    }
    // Non-support forces on the body = minus what the supports must supply (local frame).
    let f_r = -Vector3::new(w[0], w[1], w[2]);
    let m_o = -Vector3::new(w[3], w[4], w[5]);
    let c = *com;
    let n_r = m_o - c.cross(&f_r);
    let mut best = (f64::INFINITY, 1.0, 1.0);
    for i in 0..k {
        let (p, q) = (hm.support[i], hm.support[(i + 1) % k]);
        let a = (q - p).normalize();
        let rel = q - c;
        let l = rel - a * a.dot(&rel);
        let ln = l.norm();
        if ln < 1e-12 {
            return Some(0.0);
        }
        let f = f_r - a * a.dot(&f_r);
        let ni = a * a.dot(&n_r);
        let fs = f + l.cross(&ni) / (ln * ln);
        let fn_ = fs.norm();
        if fn_ < 1e-12 {
            return Some(0.0);
        }
        let (lh, fh) = (l / ln, fs / fn_);
        let sigma = if lh.cross(&fh).dot(&a) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        // sigma (1 - cos) orders the edges as theta = sigma acos(cos) does: one arc cosine
        // per call, for the least.
        let c = fh.dot(&lh).clamp(-1.0, 1.0);
        if sigma * (1.0 - c) < best.0 {
            best = (sigma * (1.0 - c), sigma, c);
        }
    }
    Some(best.1 * best.2.acos())
}

#[cfg(test)]
mod tests;
