use super::*;
use proptest::prelude::*;

/// A program of `n` unknowns with symmetric bounds `cap` and weight `cap`.
fn program(n: usize, cap: f64) -> ForceProgram {
    ForceProgram {
        unknowns: (0..n)
            .map(|i| Unknown {
                name: format!("x{i}"),
                lo: -cap,
                hi: cap,
                weight: cap,
            })
            .collect(),
        cones: Vec::new(),
        cone_names: Vec::new(),
        length_m: 1.0,
    }
}

/// A well-conditioned 6 x n matrix: identity-like plus small entries from `seed`.
fn fill(d: &mut ForceData, n: usize, seed: &[f64]) {
    for i in 0..n {
        let col = Vector6::from_fn(|r, _| {
            let base = if r == i % 6 { 1.0 } else { 0.0 };
            base + 0.3 * seed[(i * 6 + r) % seed.len()]
        });
        d.set_column(i, &col);
    }
}

fn residual(d: &ForceData, n: usize) -> f64 {
    let mut r = -d.w;
    for i in 0..n {
        r += d.column(i) * d.x[i];
    }
    r.amax()
}

const SEED: [f64; 13] = [
    0.1, -0.4, 0.7, 0.2, -0.9, 0.5, 0.3, -0.2, 0.8, -0.6, 0.05, 0.45, -0.35,
];

#[test]
fn square_direct_solve_agrees_with_clarabel() {
    let p = program(6, 1000.0);
    let mut d = ForceData::new(&p);
    fill(&mut d, 6, &SEED);
    d.w = Vector6::new(100.0, -50.0, 300.0, 20.0, -10.0, 5.0);
    let o = d.solve(&p);
    assert_eq!(o.status, Status::Direct);
    assert!(residual(&d, 6) < 1e-9);
    let direct = d.x.clone();
    let o = d.solve_constrained(&p);
    assert_eq!(o.status, Status::Solved);
    for (a, b) in direct.iter().zip(&d.x) {
        assert!((a - b).abs() < 1e-5 * 1000.0, "{a} vs {b}");
    }
}

#[test]
fn square_infeasible_excess_is_the_largest_overrun_and_matches_the_relaxed_program() {
    let p = program(6, 50.0);
    let mut d = ForceData::new(&p);
    fill(&mut d, 6, &SEED);
    d.w = Vector6::new(100.0, -50.0, 300.0, 20.0, -10.0, 5.0);
    let o = d.solve(&p);
    assert_eq!(o.status, Status::Infeasible);
    let worst = d.x.iter().map(|x| x.abs() - 50.0).fold(f64::MIN, f64::max);
    assert!((o.excess - worst).abs() < 1e-9);
    assert!(!d.active.is_empty());
    let direct = o.excess;
    let o = d.solve_constrained(&p);
    assert_eq!(o.status, Status::Infeasible);
    assert!(
        (o.excess - direct).abs() < 1e-5 * direct,
        "{} vs {direct}",
        o.excess
    );
}

#[test]
fn redundant_least_excess_is_tight() {
    // Seven unknowns, tight bounds: the relaxed optimum t makes it feasible and nothing less.
    let mut p = program(7, 40.0);
    let mut d = ForceData::new(&p);
    fill(&mut d, 7, &SEED);
    d.w = Vector6::new(100.0, -50.0, 300.0, 20.0, -10.0, 5.0);
    let o = d.solve(&p);
    assert_eq!(o.status, Status::Infeasible);
    let t = o.excess;
    assert!(t > 0.0 && o.binding.is_some());
    let a = d.a.clone();
    for (cap, feasible) in [(40.0 + t * 1.001, true), (40.0 + t * 0.99, false)] {
        p = program(7, cap);
        let mut d = ForceData::new(&p);
        d.a.copy_from_slice(&a);
        d.w = Vector6::new(100.0, -50.0, 300.0, 20.0, -10.0, 5.0);
        let o = d.solve(&p);
        assert_eq!(o.status.feasible(), feasible, "cap {cap}: {o:?}");
    }
}

#[test]
fn singular_equations_are_reported_not_solved() {
    let p = program(6, 10.0);
    let mut d = ForceData::new(&p);
    fill(&mut d, 6, &SEED);
    d.set_column(3, &Vector6::zeros());
    d.w = Vector6::repeat(1.0);
    assert_eq!(d.solve(&p).status, Status::Singular);
}

#[test]
fn friction_cone_decides_between_sliding_and_holding() {
    // A block held by one resting contact under it and pushed sideways: the contact's
    // unknowns are (t1, t2, n) and the wrench rows are forces only (moments through the
    // contact are carried by a bolted 3-axis moment unknown set).
    let mut p = program(6, 1e3);
    for u in &mut p.unknowns[0..3] {
        u.lo = f64::NEG_INFINITY;
        u.hi = f64::INFINITY;
        u.weight = 1e3;
    }
    p.cones = vec![Cone::Friction {
        normal: 2,
        tangents: [0, 1],
        mu: 0.5,
    }];
    p.cone_names = vec!["contact".into()];
    let mut d = ForceData::new(&p);
    for i in 0..6 {
        let mut c = Vector6::zeros();
        c[i] = 1.0;
        d.set_column(i, &c);
    }
    d.w = Vector6::new(40.0, 0.0, 100.0, 0.0, 0.0, 0.0);
    assert_eq!(d.solve(&p).status, Status::Direct);
    d.w = Vector6::new(60.0, 0.0, 100.0, 0.0, 0.0, 0.0);
    let o = d.solve(&p);
    assert_eq!(o.status, Status::Infeasible);
    // |t| / mu - n = 120 - 100 N of normal force missing.
    assert!((o.excess - 20.0).abs() < 1e-9);
    assert_eq!(o.binding, Some(Constraint::Cone(0)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Where the least-squares point meets the bounds it is clarabel's optimum; where it does
    /// not, clarabel's answer meets them (or the program is infeasible) and costs at least as
    /// much.
    #[test]
    fn least_squares_and_solver_paths_agree(
        seed in proptest::collection::vec(-1.0f64..1.0, 13),
        w in proptest::collection::vec(-200.0f64..200.0, 6),
        n in 7usize..10,
        cap in 20.0f64..400.0,
    ) {
        let p = program(n, cap);
        let mut d = ForceData::new(&p);
        fill(&mut d, n, &seed);
        d.w = Vector6::from_column_slice(&w);
        let o = d.solve(&p);
        let cost = |x: &[f64]| x.iter().map(|v| (v / cap).powi(2)).sum::<f64>();
        prop_assume!(o.status != Status::Singular);
        let ls = d.x.clone();
        d.least_squares(&p).unwrap();
        let ls_cost = cost(&d.x);
        match o.status {
            Status::LeastSquares => {
                let o2 = d.solve_constrained(&p);
                prop_assert_eq!(o2.status, Status::Solved);
                for (a, b) in ls.iter().zip(&d.x) {
                    prop_assert!((a - b).abs() < 1e-5 * cap, "{} vs {}", a, b);
                }
            }
            Status::Solved | Status::AlmostSolved => {
                prop_assert!(ls.iter().all(|x| x.abs() <= cap * (1.0 + 1e-6)));
                prop_assert!(cost(&ls) >= ls_cost * (1.0 - 1e-6));
                d.x.copy_from_slice(&ls);
                prop_assert!(residual(&d, n) < 1e-5 * cap);
            }
            Status::Infeasible => prop_assert!(o.excess > 0.0),
            s => prop_assert!(false, "unexpected status {:?}", s),
        }
    }
}

/// The least-squares response to a unit wrench along each axis is the change of the
/// least-squares forces when that wrench is added (it is linear, so any step gives it).
#[test]
fn responses_are_the_derivative_of_the_least_squares_forces() {
    for n in [6, 9] {
        let mut p = program(n, 500.0);
        p.length_m = 2.5;
        for (i, u) in p.unknowns.iter_mut().enumerate() {
            u.weight = 100.0 + 50.0 * i as f64;
        }
        let mut d = ForceData::new(&p);
        fill(&mut d, n, &SEED);
        d.w = Vector6::new(10.0, -20.0, 30.0, 5.0, -4.0, 2.0);
        d.least_squares(&p).unwrap();
        let base = d.x.clone();
        let mut resp = vec![0.0; 6 * n];
        d.responses(&p, &mut resp);
        for k in 0..6 {
            let mut e = ForceData::new(&p);
            e.a.copy_from_slice(&d.a);
            e.w = d.w;
            e.w[k] += 7.0;
            e.least_squares(&p).unwrap();
            for i in 0..n {
                let fd = (e.x[i] - base[i]) / 7.0;
                assert!(
                    (fd - resp[6 * i + k]).abs() < 1e-9 * (1.0 + fd.abs()),
                    "n {n}, unknown {i}, axis {k}: {fd} vs {}",
                    resp[6 * i + k]
                );
            }
        }
    }
}
