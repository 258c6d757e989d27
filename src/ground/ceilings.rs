//! Physical ceilings on every number a caller sends. A value past its ceiling is refused
//! (HTTP 422, CLI exit 2) before any computation starts, so that no product of inputs can
//! overflow an f64: the largest products the physics forms (a mass times an acceleration
//! times a lever, an inertia times an angular rate squared) stay below 1e40, far from
//! f64's 1.8e308. The ceilings are generous for any motion platform (the largest reference
//! platform moves 34 t with 1.5 m legs); they bound nonsense, not machines. The README lists
//! them.

/// Any position, joint location, centre of mass, length or distance (m).
pub(crate) const POSITION_M: f64 = 1e3;
/// Any attitude angle of a pose or trajectory, unwrapped (rad): about 16 000 turns.
pub(crate) const ANGLE_RAD: f64 = 1e5;
/// Any translational speed (m/s).
pub(crate) const SPEED_M_S: f64 = 1e3;
/// Any angular rate (rad/s).
pub(crate) const ANGULAR_RATE_RAD_S: f64 = 1e3;
/// Any translational acceleration (m/s^2).
pub(crate) const ACCELERATION_M_S2: f64 = 1e5;
/// Any angular acceleration (rad/s^2).
pub(crate) const ANGULAR_ACCELERATION_RAD_S2: f64 = 1e5;
/// Gravity (m/s^2): 0 to 100.
pub(crate) const GRAVITY_M_S2: f64 = 100.0;
/// Any mass (kg): 10 000 t.
pub(crate) const MASS_KG: f64 = 1e7;
/// Any moment of inertia (kg m^2).
pub(crate) const INERTIA_KG_M2: f64 = 1e12;
/// Any force or force capacity (N).
pub(crate) const FORCE_N: f64 = 1e10;
/// Any moment (N m).
pub(crate) const MOMENT_N_M: f64 = 1e12;
/// Any pressure (Pa): 10 kbar.
pub(crate) const PRESSURE_PA: f64 = 1e9;
/// Any piston area (m^2).
pub(crate) const AREA_M2: f64 = 1e2;
/// Any gas or oil volume (m^3).
pub(crate) const VOLUME_M3: f64 = 1e4;
/// Any volume flow (m^3/s).
pub(crate) const FLOW_M3_S: f64 = 1e2;
/// Any time stamp (s), about 30 years.
pub(crate) const TIME_S: f64 = 1e9;
/// Shortest step between two samples (s): 1 us.
pub(crate) const MIN_TIME_STEP_S: f64 = 1e-6;
/// Any angular frequency of a sinusoid (rad/s).
pub(crate) const OMEGA_RAD_S: f64 = 1e6;
/// Any friction coefficient (dimensionless).
pub(crate) const FRICTION_COEFFICIENT: f64 = 1e2;
/// Any bulk modulus (Pa): steel is 1.6e11.
pub(crate) const BULK_MODULUS_PA: f64 = 1e12;
/// Any stiffness (N/m).
pub(crate) const STIFFNESS_N_M: f64 = 1e13;
/// Any viscous coefficient (N s/m).
pub(crate) const VISCOUS_N_S_M: f64 = 1e10;
/// Shortest length that scales rotations or smooths friction (m, m/s).
pub(crate) const MIN_SCALE: f64 = 1e-9;
/// Largest singularity limit: condition numbers are reported up to 1e12 (numerically
/// singular), so a limit must stay well below that to mean anything.
pub(crate) const SINGULARITY_LIMIT: f64 = 1e9;
/// Longest name a caller may give to a platform, leg, hinge or group (characters).
pub(crate) const NAME_CHARS: usize = 128;

/// The longest a name is echoed in an error message (characters).
pub(crate) const ECHO_CHARS: usize = 64;
