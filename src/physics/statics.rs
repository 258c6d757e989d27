//! The quasi-static balance of one pose with an acceleration, at rest: the question the
//! tip-over search, the motion envelope and the workspace scan ask a pose again and again
//! (does it hold, and if not, what binds first?), answered by the one per-state evaluation
//! (`state::first_binding`) on a workspace kept across the calls.

use crate::ground::pose::Coords;
use crate::model::kinematics::KinematicsData;
use crate::physics::machine::Machine;
use crate::physics::state::{self, Binding, StateData};

/// The balance of a machine's poses, with its workspace (the Data).
pub struct Statics<'a> {
    machine: &'a Machine,
    data: StateData,
    /// Poses evaluated so far.
    pub evaluations: usize,
}

impl<'a> Statics<'a> {
    /// The balance of `machine`'s poses: kinematic limits only when it has no dynamics.
    pub fn new(machine: &'a Machine) -> Self {
        Self {
            machine,
            data: StateData::new(machine),
            evaluations: 0,
        }
    }

    /// The pose `q` (absolute, SI) at zero velocity with accelerations `qdd` (a steady
    /// translation, or the start of a motion): None when every limit holds, else the first
    /// broken one; with `detail`, an infeasible force program is solved in full to name its
    /// binding constraint.
    pub fn evaluate(&mut self, q: &Coords, qdd: &Coords, detail: bool) -> Option<Binding> {
        self.evaluations += 1;
        let m = self.machine.platform.motion(q, &[0.0; 6], qdd);
        state::first_binding(self.machine, &m, detail, &mut self.data)
    }

    /// The kinematics of the last pose evaluated.
    pub(crate) fn kinematics(&self) -> &KinematicsData {
        &self.data.kin
    }

    /// The leg forces of the last pose evaluated (N; empty without dynamics).
    pub(crate) fn forces(&self) -> &[f64] {
        self.data.dynamics.as_ref().map_or(&[], |d| &d.forces)
    }
}
