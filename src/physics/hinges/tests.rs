use super::*;
use crate::physics::dynamics::STANDARD_GRAVITY;
use nalgebra::Rotation3;

/// The payload's reactions at motion `m`.
fn reactions(
    hm: &HingeModel,
    gravity: &Vector3<f64>,
    ext: &WrenchDescription,
    m: &Motion,
    out: &mut HingeData,
) -> Outcome {
    balance(hm, &Load::payload(hm, gravity, ext, m), out)
}

const R_IN: f64 = 0.5;
const H: f64 = 1.0;
const MASS: f64 = 1000.0;

fn triangle(kind: HingeKind) -> Vec<HingeDescription> {
    crate::test_support::triangle(R_IN, kind)
}

fn payload() -> Body {
    Body {
        mass_kg: MASS,
        com: Vector3::new(0.0, 0.0, H),
        inertia: Matrix3::from_diagonal(&Vector3::new(100.0, 120.0, 80.0)),
    }
}

fn at_rest(rotation: Matrix3<f64>) -> Motion {
    Motion {
        position: Vector3::zeros(),
        rotation,
        velocity: Vector3::zeros(),
        angular_velocity: Vector3::zeros(),
        acceleration: Vector3::zeros(),
        angular_acceleration: Vector3::zeros(),
    }
}

fn g() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -STANDARD_GRAVITY)
}

/// Tilt by `deg` about +y: the payload leans towards +x... the edge at x = -R_IN rises and
/// the centre of mass moves towards the vertex at +x; about -y it moves towards that edge.
fn tilt_about_y(deg: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::y_axis(), deg.to_radians()).matrix()
}

#[test]
fn resting_payload_tips_over_the_edge_at_atan_r_over_h() {
    let hm = HingeModel::new(
        &triangle(HingeKind::Resting {
            friction_coefficient: 0.9,
        }),
        &payload(),
        "hinges",
    )
    .unwrap();
    let mut d = HingeData::new(&hm);
    let limit = (R_IN / H).atan().to_degrees();
    // Rotation about -y by theta tips the top towards -x, over the edge at x = -R_IN.
    for (deg, feasible) in [(limit - 0.01, true), (limit + 0.01, false)] {
        let m = at_rest(tilt_about_y(-deg));
        let o = reactions(&hm, &g(), &WrenchDescription::default(), &m, &mut d);
        assert_eq!(o.status.feasible(), feasible, "{deg}: {o:?}");
        if !feasible {
            let (_, how) =
                crate::physics::state::support_break(&hm, o.binding.unwrap(), &d.program.x);
            assert_eq!(how, crate::physics::state::SupportBreak::LiftsOff);
        }
        // Force-angle measure: atan(r/h) - tilt for a point over the edge.
        let theta = d.stability_rad.unwrap().to_degrees();
        assert!(
            (theta - (limit - deg)).abs() < 1e-9,
            "{theta} vs {}",
            limit - deg
        );
    }
}

#[test]
fn reactions_balance_gravity_and_moments() {
    let hm = HingeModel::new(&triangle(HingeKind::Bolted), &payload(), "hinges").unwrap();
    let mut d = HingeData::new(&hm);
    let mut m = at_rest(tilt_about_y(10.0));
    m.acceleration = Vector3::new(2.0, -1.0, 0.5);
    m.angular_velocity = Vector3::new(0.1, 0.2, -0.3);
    m.angular_acceleration = Vector3::new(0.5, 0.0, 1.0);
    let o = reactions(&hm, &g(), &WrenchDescription::default(), &m, &mut d);
    assert_eq!(o.status, Status::LeastSquares);
    let w =
        crate::physics::dynamics::body_wrench(&hm.payload, &g(), &WrenchDescription::default(), &m);
    let mut f = Vector3::zeros();
    let mut mo = Vector3::zeros();
    for (h, r) in hm.hinges.iter().zip(&d.reactions) {
        let rb = m.rotation * r;
        f += rb;
        mo += (m.rotation * h.position).cross(&rb);
    }
    assert!((f - Vector3::new(w[0], w[1], w[2])).norm() < 1e-6);
    assert!((mo - Vector3::new(w[3], w[4], w[5])).norm() < 1e-6);
    // A bolted payload holds at any tilt.
    let m = at_rest(tilt_about_y(80.0));
    let o = reactions(&hm, &g(), &WrenchDescription::default(), &m, &mut d);
    assert!(o.status.feasible());
}

#[test]
fn sideways_acceleration_tips_where_the_gravito_inertial_vector_leaves_the_triangle() {
    let hm = HingeModel::new(
        &triangle(HingeKind::Resting {
            friction_coefficient: 2.0,
        }),
        &payload(),
        "hinges",
    )
    .unwrap();
    let mut d = HingeData::new(&hm);
    // Level; accelerating along +x throws the gravito-inertial vector towards -x, over the
    // edge at x = -R_IN when a / g > R_IN / H.
    let a_limit = STANDARD_GRAVITY * R_IN / H;
    for (a, feasible) in [(a_limit * 0.999, true), (a_limit * 1.001, false)] {
        let mut m = at_rest(Matrix3::identity());
        m.acceleration = Vector3::new(a, 0.0, 0.0);
        let o = reactions(&hm, &g(), &WrenchDescription::default(), &m, &mut d);
        assert_eq!(o.status.feasible(), feasible, "a = {a}: {o:?}");
    }
}

#[test]
fn low_friction_slides_before_it_tips() {
    let hm = HingeModel::new(
        &triangle(HingeKind::Resting {
            friction_coefficient: 0.2,
        }),
        &payload(),
        "hinges",
    )
    .unwrap();
    let mut d = HingeData::new(&hm);
    // tan(12 deg) = 0.21 > mu: the total tangential load exceeds mu times the normal load.
    let m = at_rest(tilt_about_y(-12.0));
    let o = reactions(&hm, &g(), &WrenchDescription::default(), &m, &mut d);
    assert!(o.status.infeasible(), "{o:?}");
    let (_, how) = crate::physics::state::support_break(&hm, o.binding.unwrap(), &d.program.x);
    assert_eq!(how, crate::physics::state::SupportBreak::Slides);
    let m = at_rest(tilt_about_y(-10.0));
    assert!(
        reactions(&hm, &g(), &WrenchDescription::default(), &m, &mut d)
            .status
            .feasible()
    );
}

/// The paper's three hinges with known reaction directions (its eqs. 8 and 17-19): the
/// reaction magnitudes from Cramer's rule equal the general program's.
#[test]
fn paper_force_balance_matches_the_general_program() {
    let (alpha, beta, gamma) = (70f64.to_radians(), 110f64.to_radians(), 100f64.to_radians());
    let (roll, pitch, yaw) = (5f64.to_radians(), -3f64.to_radians(), 20f64.to_radians());
    let p = 12_000.0 * STANDARD_GRAVITY;
    // Eq. 8, the paper's (x, y up, z) cabin axes.
    let s3 = 3f64.sqrt() / 2.0;
    let d1 = [s3 * alpha.cos(), alpha.sin(), -0.5 * alpha.cos()];
    let d2 = [-s3 * beta.cos(), beta.sin(), -0.5 * beta.cos()];
    let d3 = [0.0, gamma.sin(), gamma.cos()];
    // Weight in cabin axes: A33 P_acs = (0, -P, 0) (eqs. 9-12), roll gamma, pitch psi, yaw theta.
    let (g_, s_, t_) = (roll, pitch, yaw);
    let a33 = Matrix3::new(
        t_.cos() * s_.cos(),
        t_.sin(),
        -t_.cos() * s_.sin(),
        -g_.cos() * t_.sin() * s_.cos() + g_.sin() * s_.sin(),
        t_.cos() * g_.cos(),
        g_.cos() * t_.sin() * s_.sin() + g_.sin() * s_.cos(),
        g_.sin() * t_.sin() * s_.cos() + g_.cos() * s_.sin(),
        -g_.sin() * t_.cos(),
        -s_.sin() * t_.sin() * g_.sin() + s_.cos() * g_.cos(),
    );
    let p_acs = a33.lu().solve(&Vector3::new(0.0, -p, 0.0)).unwrap();
    // Eq. 19 by Cramer's rule.
    let m = Matrix3::new(
        d1[0], d2[0], d3[0], d1[1], d2[1], d3[1], d1[2], d2[2], d3[2],
    );
    let rhs = -p_acs;
    let det = m.determinant();
    let cramer: Vec<f64> = (0..3)
        .map(|k| {
            let mut mk = m;
            mk.set_column(k, &rhs);
            mk.determinant() / det
        })
        .collect();
    // The same balance in our z-up frame (x, y, z)_paper -> (x, -z, y), as a program whose
    // three reaction magnitudes are joined by three free torques (the paper leaves the
    // moment balance to its eq. 23).
    let to_ours = |v: [f64; 3]| Vector3::new(v[0], -v[2], v[1]);
    let program = ForceProgram {
        unknowns: (0..6)
            .map(|i| Unknown {
                name: format!("u{i}"),
                lo: f64::NEG_INFINITY,
                hi: f64::INFINITY,
                weight: p,
            })
            .collect(),
        cones: Vec::new(),
        cone_names: Vec::new(),
        length_m: 1.0,
    };
    let mut d = ForceData::new(&program);
    for (i, dir) in [d1, d2, d3].into_iter().enumerate() {
        let u = to_ours(dir);
        d.set_column(i, &Vector6::new(u.x, u.y, u.z, 0.0, 0.0, 0.0));
    }
    for k in 0..3 {
        let mut c = Vector6::zeros();
        c[3 + k] = 1.0;
        d.set_column(3 + k, &c);
    }
    let w = to_ours([-rhs.x, -rhs.y, -rhs.z]);
    d.w = -Vector6::new(w.x, w.y, w.z, 0.0, 0.0, 0.0);
    let o = d.solve(&program);
    assert_eq!(o.status, Status::Direct, "{o:?}");
    for k in 0..3 {
        assert!(
            (d.x[k] - cramer[k]).abs() < 1e-9 * p,
            "R{}: {} vs {}",
            k + 1,
            d.x[k],
            cramer[k]
        );
    }
    let direct = d.x.clone();
    assert!(d.solve_constrained(&program).status.feasible());
    for k in 0..3 {
        assert!((d.x[k] - direct[k]).abs() < 1e-5 * p);
    }
}

#[test]
fn bad_hinges_are_named() {
    let mut h = triangle(HingeKind::Resting {
        friction_coefficient: 0.0,
    });
    h[1].normal_p = [0.0, 0.0, 0.0];
    h[2].position_m = [f64::NAN, 0.0, 0.0];
    let e = HingeModel::new(&h, &payload(), "dynamics.hinges").unwrap_err();
    let text = format!("{e:?}");
    for f in [
        "dynamics.hinges[0].friction_coefficient",
        "dynamics.hinges[1].normal_p",
        "dynamics.hinges[2].position_m",
    ] {
        assert!(text.contains(f), "{f} missing in {text}");
    }
    // Collinear hinges cannot hold a moment about their line.
    let line: Vec<HingeDescription> = (0..3)
        .map(|k| HingeDescription::new([k as f64, 0.0, 0.0], HingeKind::Bolted))
        .collect();
    assert!(HingeModel::new(&line, &payload(), "h").is_err());
    // Too few, too many, or no payload to hold.
    let many: Vec<HingeDescription> = (0..MAX_HINGES + 1)
        .map(|k| HingeDescription::new([k as f64, (k * k) as f64, 0.0], HingeKind::Bolted))
        .collect();
    for (h, body) in [
        (&many[..], payload()),
        (&many[..2], payload()),
        (&many[..3], Body::NONE),
    ] {
        let e = format!(
            "{:?}",
            HingeModel::new(h, &body, "dynamics.hinges").unwrap_err()
        );
        assert!(e.contains("dynamics.hinges"), "{e}");
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]
    /// The quick certificates never call a feasible balance infeasible, and `decide` agrees
    /// with the full solve everywhere.
    #[test]
    fn quick_decisions_agree_with_the_solver(
        tilt in -60.0f64..60.0,
        axis in 0.0f64..std::f64::consts::TAU,
        ax in -8.0f64..8.0,
        ay in -8.0f64..8.0,
        alpha in -3.0f64..3.0,
    ) {
        let hm = HingeModel::new(
            &triangle(HingeKind::Resting { friction_coefficient: 0.6 }),
            &payload(),
            "hinges",
        )
        .unwrap();
        let u = nalgebra::Unit::new_normalize(Vector3::new(axis.cos(), axis.sin(), 0.0));
        let mut m = at_rest(*Rotation3::from_axis_angle(&u, tilt.to_radians()).matrix());
        m.acceleration = Vector3::new(ax, ay, 0.0);
        m.angular_acceleration = Vector3::new(0.0, 0.0, alpha);
        let w = crate::physics::dynamics::body_wrench(&hm.payload, &g(), &WrenchDescription::default(), &m);
        let rt = m.rotation.transpose();
        let quick = certainly_infeasible(
            &hm,
            &(rt * Vector3::new(w[0], w[1], w[2])),
            &(rt * Vector3::new(w[3], w[4], w[5])),
        );
        let mut d = HingeData::new(&hm);
        let full = reactions(&hm, &g(), &WrenchDescription::default(), &m, &mut d);
        let load = Load {
            wrench: w,
            frame: m.rotation,
            com: hm.payload.com,
        };
        let decided = decide(&hm, &load, &mut d);
        proptest::prop_assume!(!matches!(full.status, Status::MaxIterations | Status::AlmostSolved | Status::AlmostInfeasible));
        if quick {
            proptest::prop_assert!(full.status.infeasible(), "certificate but {:?}", full);
        }
        proptest::prop_assert_eq!(decided.feasible(), full.status.feasible(), "{:?} vs {:?}", decided, full);
    }
}
