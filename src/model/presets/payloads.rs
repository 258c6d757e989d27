//! Payload presets: the papers' payloads, with their sources and assumptions.

use crate::description::{BodyDescription, HingeDescription};
use crate::model::HingeKind;

/// Names of the payload presets.
pub const NAMES: [&str; 4] = [
    "6x3-top-assembly",
    "two-dof-load",
    "wood-plate-50kg",
    "flight-simulator-cabin",
];

/// A payload preset: its description, source and assumptions.
pub struct PayloadPreset {
    pub name: &'static str,
    pub source: &'static str,
    pub assumptions: &'static [&'static str],
    pub body: BodyDescription,
    /// How the payload is mounted, when the preset says (used when a request gives none).
    pub hinges: Vec<HingeDescription>,
}

fn body(mass_kg: f64, com_m: [f64; 3], diag: [f64; 3]) -> BodyDescription {
    BodyDescription {
        mass_kg: Some(mass_kg),
        com_m: Some(com_m),
        inertia_kg_m2: Some([
            [diag[0], 0.0, 0.0],
            [0.0, diag[1], 0.0],
            [0.0, 0.0, diag[2]],
        ]),
        parts: Vec::new(),
    }
}

pub fn get(name: &str) -> Option<PayloadPreset> {
    Some(match name {
        "6x3-top-assembly" => PayloadPreset {
            name: "6x3-top-assembly",
            source: "hydraulic-pneumatic-6x3 report: top assembly (cradle 25 t + top plate 8.87 t) \
                     33 870 kg, top_cg 1.8175 m, top_inertia diag(3.6773, 3.6748, 5.5416) 1e6 kg m^2",
            assumptions: &[
                "the centre of mass is 1.8175 m below the top plate (z = -1.8175 m in P): the \
                 report says the pendulum mass puts it below the plate, while its load case LC1 \
                 writes +1.8175 m",
                "top_inertia is taken as about the centre of mass, in P axes, as printed",
            ],
            body: body(
                33_870.0,
                [0.0, 0.0, -1.8175],
                [3.6773e6, 3.6748e6, 5.5416e6],
            ),
            hinges: Vec::new(),
        },
        "two-dof-load" => PayloadPreset {
            name: "two-dof-load",
            source: "two-dof-universal-joint-manipulator, Table 1: m_L = 17.32 kg at l_L = 421.1 mm \
                     above the cross, I_1L = 53.6e-3, I_3L = 45.8e-3 kg m^2",
            assumptions: &[
                "P's origin is 207.9 mm above the cross (the preset's), so the load's \
                            centre of mass is at z = 0.2132 m in P",
            ],
            body: body(
                17.32,
                [0.0, 0.0, 0.4211 - 0.2079],
                [53.6e-3, 53.6e-3, 45.8e-3],
            ),
            hinges: Vec::new(),
        },
        "wood-plate-50kg" => PayloadPreset {
            name: "wood-plate-50kg",
            source: "pneumatic-stewart-wood-processing: upper platform 50 kg",
            assumptions: &[
                "a uniform disc of the platform radius 0.4 m at P's origin: \
                            I = m r^2 / 4 transverse, m r^2 / 2 axial",
            ],
            body: body(50.0, [0.0; 3], [2.0, 2.0, 4.0]),
            hinges: Vec::new(),
        },
        "flight-simulator-cabin" => PayloadPreset {
            name: "flight-simulator-cabin",
            source: "flight-simulator-stable-equilibrium: a cabin hinged to the moving platform \
                     at three upper hinges on an equilateral triangle, each above one actuator \
                     pair; the paper gives no masses or dimensions",
            assumptions: &[
                "a typical full-flight-simulator cabin: 12 000 kg, centre of mass 1.5 m above \
                 P's origin, inertia of a 4 x 4 x 3 m box (25 000, 25 000, 32 000 kg m^2)",
                "three resting hinges (the cabin sits on them, friction coefficient 0.5) on the \
                 flight-simulator preset's platform pairs: radius 1.6 m at 60, 180 and 300 deg",
            ],
            body: body(12_000.0, [0.0, 0.0, 1.5], [25_000.0, 25_000.0, 32_000.0]),
            hinges: [60.0f64, 180.0, 300.0]
                .iter()
                .enumerate()
                .map(|(k, deg)| {
                    let (s, c) = deg.to_radians().sin_cos();
                    let mut h = HingeDescription::new(
                        [1.6 * c, 1.6 * s, 0.0],
                        HingeKind::Resting {
                            friction_coefficient: 0.5,
                        },
                    );
                    h.name = Some(format!("U{}", k + 1));
                    h
                })
                .collect(),
        },
        _ => return None,
    })
}
