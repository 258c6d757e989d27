use super::*;
use crate::description::{HingeDescription, PlatformDescription};
use crate::model::Body;
use crate::model::HingeKind;
use crate::physics::dynamics::{self, DynamicsModel, STANDARD_GRAVITY};
use crate::physics::hinges::HingeModel;
use std::borrow::Cow;

const R_IN: f64 = 0.5;
const H: f64 = 1.0;

/// A hexapod with long strokes, free joints and no force limits: only the hinges bind.
fn roomy(capacity: Option<f64>) -> Platform {
    let actuator =
        capacity.map(|c| serde_json::json!({"kind": "given", "max_push_n": c, "max_pull_n": c}));
    let mut leg = serde_json::json!({
        "min_length_m": 1.0, "max_length_m": 6.0,
        "max_speed_m_s": 1.0, "max_acceleration_m_s2": 10.0
    });
    if let Some(a) = actuator {
        leg["actuator"] = a;
    }
    let d: PlatformDescription = serde_json::from_value(serde_json::json!({
        "name": "roomy",
        "symmetric": {
            "base_radius_m": 2.5, "platform_radius_m": 1.5,
            "base_pair_separation_deg": 20.0, "platform_pair_separation_deg": 20.0,
            "neutral_height_m": 3.0, "leg": leg
        },
        "singularity_limit": 1e6
    }))
    .unwrap();
    Platform::from_description(&d).unwrap()
}

fn payload() -> Body {
    Body {
        mass_kg: 2000.0,
        com: Vector3::new(0.0, 0.0, H),
        inertia: Matrix3::from_diagonal(&Vector3::new(300.0, 300.0, 200.0)),
    }
}

fn triangle(kind: HingeKind) -> Vec<HingeDescription> {
    crate::test_support::triangle(R_IN, kind)
}

fn report(model: &Platform, kind: HingeKind, options: &TipoverOptions) -> TipoverReport {
    let body = payload();
    let dm = DynamicsModel::new(model, Some(&body), STANDARD_GRAVITY, Default::default()).unwrap();
    let hm = HingeModel::new(&triangle(kind), &body, "hinges").unwrap();
    let machine = Machine {
        platform: Cow::Owned(model.clone()),
        dynamics: Some(dm),
        hinges: Some(hm),
        feet: None,
    };
    limits(&machine, options, &Budget::unlimited()).unwrap()
}

const RESTING: HingeKind = HingeKind::Resting {
    friction_coefficient: 1.5,
};

#[test]
fn static_limits_are_the_analytic_tipping_angles() {
    let model = roomy(None);
    let r = report(&model, RESTING, &TipoverOptions::default());
    // Pitch about -y moves the centre of mass towards the edge at x = -r: atan(r/h); about +y
    // towards the vertex at 2r: atan(2r/h); roll along -y or +y meets an edge at r / cos 30.
    let cases = [
        (&r.pitch_negative, (R_IN / H).atan()),
        (&r.pitch_positive, (2.0 * R_IN / H).atan()),
        (
            &r.roll_positive,
            (R_IN / (H * 30f64.to_radians().cos())).atan(),
        ),
        (
            &r.roll_negative,
            (R_IN / (H * 30f64.to_radians().cos())).atan(),
        ),
    ];
    for (d, expect) in cases {
        assert_eq!(d.status, LimitStatus::Limited, "{d:?}");
        let got = d.limit_deg.unwrap();
        assert!(
            (got - expect.to_degrees()).abs() < 1e-6,
            "{}: {got} vs {}",
            d.direction_deg,
            expect.to_degrees()
        );
        let b = d.binding.as_ref().unwrap();
        assert_eq!(
            b.kind,
            crate::physics::state::BindingKind::SupportLiftOff,
            "{d:?}"
        );
        assert!(b.text.contains("lifts off"), "{d:?}");
        assert_eq!(d.pair_reaction_angles_deg.as_ref().map(Vec::len), Some(3));
    }
    assert_eq!(r.sweep.len(), 72);
    let least = r.least_limit_deg.unwrap();
    assert!((least - (R_IN / H).atan().to_degrees()).abs() < 1e-6);
    assert!(r.operator_message.is_none());
}

#[test]
fn a_steady_acceleration_shifts_the_limit_by_its_angle() {
    let model = roomy(None);
    let a = 2.0;
    let options = TipoverOptions {
        acceleration_m_s2: [a, 0.0, 0.0],
        ..TipoverOptions::default()
    };
    let r = report(&model, RESTING, &options);
    // Accelerating along +x leans the gravito-inertial vector towards -x by atan(a / g).
    let shift = (a / STANDARD_GRAVITY).atan();
    let expect = ((R_IN / H).atan() - shift).to_degrees();
    let got = r.pitch_negative.limit_deg.unwrap();
    assert!((got - expect).abs() < 1e-6, "{got} vs {expect}");
    let expect = ((2.0 * R_IN / H).atan() + shift).to_degrees();
    let got = r.pitch_positive.limit_deg.unwrap();
    assert!((got - expect).abs() < 1e-6, "{got} vs {expect}");
}

#[test]
fn bolted_never_tips_and_statuses_are_honest() {
    let model = roomy(None);
    let r = report(&model, HingeKind::Bolted, &TipoverOptions::default());
    // Nothing binds within 60 deg on this roomy platform: the hinge never lifts off.
    for d in &r.sweep {
        assert_ne!(d.status, LimitStatus::InfeasibleLevel);
        if let Some(b) = &d.binding {
            assert!(!b.text.contains("hinge"), "{b:?}");
        }
    }
    assert!(r.sweep.iter().any(|d| d.status == LimitStatus::NotReached));
    // A sideways acceleration beyond what the resting hinges can take: infeasible at level.
    let options = TipoverOptions {
        acceleration_m_s2: [8.0, 0.0, 0.0],
        ..TipoverOptions::default()
    };
    let r = report(&model, RESTING, &options);
    assert!(
        r.sweep
            .iter()
            .all(|d| d.status == LimitStatus::InfeasibleLevel)
    );
    assert!(r.operator_message.unwrap().contains("stable equilibrium"));
    // Actuators too weak for the payload: the level pose is infeasible, naming a leg bound.
    let weak = roomy(Some(100.0));
    let r = report(&weak, HingeKind::Bolted, &TipoverOptions::default());
    assert_eq!(r.roll_positive.status, LimitStatus::InfeasibleLevel);
    let b = r.roll_positive.binding.unwrap();
    assert_eq!(
        b.kind,
        crate::physics::state::BindingKind::ActuatorCapacity,
        "{b:?}"
    );
    assert!(
        b.leg.is_some() && b.text.contains("actuator force"),
        "{b:?}"
    );
}

#[test]
fn bad_options_are_named() {
    let model = roomy(None);
    let body = payload();
    let dm = DynamicsModel::new(&model, Some(&body), STANDARD_GRAVITY, Default::default()).unwrap();
    let options = TipoverOptions {
        directions: 2,
        max_tilt_deg: 95.0,
        yaw_deg: f64::NAN,
        ..TipoverOptions::default()
    };
    let e = format!(
        "{:?}",
        limits(
            &Machine::of(&model, dm).unwrap(),
            &options,
            &Budget::unlimited()
        )
        .unwrap_err()
    );
    for f in [
        "tipover.directions",
        "tipover.max_tilt_deg",
        "tipover.yaw_deg",
    ] {
        assert!(e.contains(f), "{f} missing: {e}");
    }
}

/// The machine on three resting feet (inradius r_f around B's origin): a steady surge
/// acceleration a of the payload tips it over the edge behind when m a z_c exceeds the
/// restoring (m + M_base) g r_f (massless legs, payload centre of mass above the feet's
/// centre at height z_c).
#[test]
fn the_machine_tips_on_its_feet_where_the_moment_balance_says() {
    let r_f = 1.0;
    let base_kg = 5000.0;
    let mut d = crate::model::presets::description("flight-simulator").unwrap();
    d.symmetric.as_mut().unwrap().leg.mass = None;
    d.base_supports = Some(crate::description::BaseSupportsDescription {
        base: crate::description::BodyDescription {
            mass_kg: Some(base_kg),
            com_m: Some([0.0, 0.0, 0.5]),
            ..Default::default()
        },
        feet: crate::test_support::triangle(
            r_f,
            HingeKind::Resting {
                friction_coefficient: 2.0,
            },
        ),
    });
    let model = Platform::from_description(&d).unwrap();
    let body = payload();
    let dm = DynamicsModel::new(&model, Some(&body), STANDARD_GRAVITY, Default::default()).unwrap();
    let machine = dynamics::machine_body(&model, &dm);
    let feet = HingeModel::with_noun(
        &d.base_supports.as_ref().unwrap().feet,
        &machine,
        "feet",
        "foot",
    )
    .unwrap();
    let z_c = model.neutral[2] + H;
    let a_star = (body.mass_kg + base_kg) * STANDARD_GRAVITY * r_f / (body.mass_kg * z_c);
    for (a, feasible) in [(0.99 * a_star, true), (1.01 * a_star, false)] {
        let options = TipoverOptions {
            acceleration_m_s2: [a, 0.0, 0.0],
            ..TipoverOptions::default()
        };
        let machine = Machine {
            platform: Cow::Owned(model.clone()),
            dynamics: Some(dm.clone()),
            hinges: None,
            feet: Some(feet.clone()),
        };
        let mut t = Tipover::new(&machine, &options).unwrap();
        let got = t.evaluate(0.0, 0.0);
        assert_eq!(got.is_none(), feasible, "a = {a} (a* = {a_star}): {got:?}");
        if let Some(b) = got.map(|b| b.to_string()) {
            assert!(
                b.contains("machine on its feet") && b.contains("lifts off"),
                "{b}"
            );
        }
    }
}
