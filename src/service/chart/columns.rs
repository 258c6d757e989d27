//! Min/max decimation per pixel column: a trace of 60 000 samples drawn 1 100 px wide keeps,
//! per column, its least and its greatest sample (in time order), so no one-sample spike is
//! lost and the drawn envelope is the true one.

/// Points of one unbroken run of a trace (NaN samples break a trace into runs).
pub type Run = Vec<(f64, f64)>;

/// The open bin: its number, its least and greatest points, its last point.
#[derive(Clone, Copy)]
struct Bin {
    n: usize,
    lo: (f64, f64),
    hi: (f64, f64),
    last: (f64, f64),
}

/// `points` (x increasing) decimated to at most two points per each of `columns` equal bins
/// of [x0, x1], plus the first and last point of every run. Non-finite y values break the
/// trace; points outside [x0, x1] are dropped.
pub fn min_max(
    points: impl IntoIterator<Item = (f64, f64)>,
    (x0, x1): (f64, f64),
    columns: usize,
) -> Vec<Run> {
    let width = (x1 - x0).max(f64::MIN_POSITIVE);
    let bin_of = |x: f64| (((x - x0) / width) * columns as f64).floor().max(0.0) as usize;
    let mut runs = Vec::new();
    let mut run: Run = Vec::new();
    let mut bin: Option<Bin> = None;
    for (x, y) in points {
        if !(x >= x0 && x <= x1) {
            continue;
        }
        if !y.is_finite() {
            flush(&mut run, bin.take(), true);
            if !run.is_empty() {
                runs.push(std::mem::take(&mut run));
            }
            continue;
        }
        let b = bin_of(x).min(columns.saturating_sub(1));
        match &mut bin {
            Some(open) if open.n == b => {
                if y < open.lo.1 {
                    open.lo = (x, y);
                }
                if y > open.hi.1 {
                    open.hi = (x, y);
                }
                open.last = (x, y);
            }
            _ => {
                flush(&mut run, bin.take(), false);
                if run.is_empty() {
                    run.push((x, y));
                }
                bin = Some(Bin {
                    n: b,
                    lo: (x, y),
                    hi: (x, y),
                    last: (x, y),
                });
            }
        }
    }
    flush(&mut run, bin, true);
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// A closed bin's least and greatest points in time order (and its last point when the run
/// ends there), without repeating the run's last point.
fn flush(run: &mut Run, bin: Option<Bin>, end: bool) {
    let Some(Bin { lo, hi, last, .. }) = bin else {
        return;
    };
    let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
    for p in [a, b].into_iter().chain(end.then_some(last)) {
        if run.last() != Some(&p) {
            run.push(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_one_sample_spike_survives() {
        let pts: Vec<_> = (0..60_000)
            .map(|i| {
                let x = i as f64 * 1e-3;
                (x, if i == 31_337 { 5.0 } else { (x * 3.0).sin() })
            })
            .collect();
        let runs = min_max(pts.iter().copied(), (0.0, 60.0), 1_100);
        assert_eq!(runs.len(), 1);
        let r = &runs[0];
        assert!(r.len() <= 2 * 1_100 + 2, "{} points", r.len());
        assert!(r.contains(&(31.337, 5.0)));
        assert_eq!(r.first(), Some(&(0.0, 0.0)));
        assert_eq!(r.last(), pts.last());
    }

    #[test]
    fn nan_breaks_the_trace() {
        let pts = [
            (0.0, 1.0),
            (1.0, 2.0),
            (2.0, f64::NAN),
            (3.0, 4.0),
            (4.0, 5.0),
        ];
        let runs = min_max(pts, (0.0, 4.0), 100);
        assert_eq!(
            runs,
            vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(3.0, 4.0), (4.0, 5.0)]]
        );
    }

    proptest! {
        /// Per column, the decimated trace holds exactly the column's extremes, and nothing
        /// that was not a sample.
        #[test]
        fn extremes_kept_per_column(ys in prop::collection::vec(-1e3f64..1e3, 2..2_000),
                                    columns in 1usize..300) {
            let n = ys.len();
            let pts: Vec<_> = ys.iter().enumerate().map(|(i, &y)| (i as f64, y)).collect();
            let x1 = (n - 1) as f64;
            let runs = min_max(pts.iter().copied(), (0.0, x1), columns);
            prop_assert_eq!(runs.len(), 1);
            let kept = &runs[0];
            prop_assert!(kept.len() <= 2 * columns + 2);
            for p in kept {
                prop_assert!(pts.contains(p));
            }
            let gmax = ys.iter().cloned().fold(f64::MIN, f64::max);
            let gmin = ys.iter().cloned().fold(f64::MAX, f64::min);
            let kmax = kept.iter().map(|p| p.1).fold(f64::MIN, f64::max);
            let kmin = kept.iter().map(|p| p.1).fold(f64::MAX, f64::min);
            prop_assert_eq!(gmax, kmax);
            prop_assert_eq!(gmin, kmin);
            // And per column: its greatest and least sample are among the kept points.
            let col = |x: f64| ((x / x1.max(f64::MIN_POSITIVE)) * columns as f64).floor() as usize;
            for c in 0..columns {
                let inside = |p: &&(f64, f64)| col(p.0).min(columns - 1) == c;
                let all: Vec<_> = pts.iter().filter(inside).collect();
                if all.is_empty() {
                    continue;
                }
                let hi = all.iter().map(|p| p.1).fold(f64::MIN, f64::max);
                let lo = all.iter().map(|p| p.1).fold(f64::MAX, f64::min);
                let k: Vec<_> = kept.iter().filter(inside).collect();
                prop_assert!(k.iter().any(|p| p.1 == hi) && k.iter().any(|p| p.1 == lo));
            }
            prop_assert!(kept.windows(2).all(|w| w[0].0 <= w[1].0));
        }
    }
}
