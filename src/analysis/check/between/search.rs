//! Branch and bound on a limit's excess over a step, shared by the leg limits and the
//! condition number: a part whose bound cannot beat what is known is dropped, the others
//! are split at their midpoint, where the motion is evaluated.

use super::{MAX_DEPTH, MAX_EVALS, Outcome, PEAK_TOLERANCE};

/// A part of a step: its time span and how often it was split.
pub(super) trait Part: Copy {
    fn span(&self) -> (f64, f64);
    fn depth(&self) -> u32;
}

/// What the motion is at a midpoint: (value, excess) there, and the two halves.
pub(super) type Split<P> = ((f64, f64), P, P);

/// The worst excess above `floor` (>= 0) over `root`, found by evaluating midpoints
/// (`split`) of the parts whose `bound` may beat it; the peak is located to
/// `PEAK_TOLERANCE` of its excess. Undecided when a part that may break the limit is left
/// at `MAX_DEPTH`, after `MAX_EVALS`, or when the search's `evals_left` runs out.
pub(super) fn branch_and_bound<P: Part>(
    stack: &mut Vec<P>,
    root: P,
    floor: f64,
    evals_left: &mut usize,
    mut bound: impl FnMut(&P) -> f64,
    mut split: impl FnMut(&P, f64) -> Split<P>,
) -> Outcome {
    // (time, value, excess) of the worst midpoint; (time, bound) of the worst part left.
    let mut best: Option<(f64, f64, f64)> = None;
    let mut undecided: Option<(f64, f64)> = None;
    let mut evals = 0;
    stack.clear();
    stack.push(root);
    while let Some(n) = stack.pop() {
        let b = bound(&n);
        if b <= best.map_or(floor, |w| w.2 * (1.0 + PEAK_TOLERANCE)) {
            continue;
        }
        let (ta, tb) = n.span();
        let tm = 0.5 * (ta + tb);
        let spent = evals >= MAX_EVALS || *evals_left == 0;
        if n.depth() >= MAX_DEPTH || spent || tm <= ta || tm >= tb {
            if undecided.is_none_or(|u| !(b <= u.1)) {
                undecided = Some((tm, b));
            }
            continue;
        }
        evals += 1;
        *evals_left -= 1;
        let ((value, excess), left, right) = split(&n, tm);
        if excess > floor && best.is_none_or(|w| excess > w.2) {
            best = Some((tm, value, excess));
        }
        stack.push(left);
        stack.push(right);
    }
    match (best, undecided) {
        (Some((t, v, e)), _) => Outcome::Violated(t, v, e),
        // Undecided only matters where the samples are within the limit.
        (None, Some((t, b))) if floor <= 0.0 => Outcome::Undecided(t, b),
        _ => Outcome::Within,
    }
}
