//! What frequencies a sampled motion holds: the amplitude spectrum of each DOF's
//! acceleration (Hann window, FFT), and the frequency below which 99 % of its energy lies.
//! The acceleration weighs fast content as the platform's structure feels it (a force).

use rustfft::{FftPlanner, num_complex::Complex};

use super::Trajectory;

/// Share of the acceleration energy below the content frequency.
const ENERGY_SHARE: f64 = 0.99;

/// One DOF's spectrum: amplitudes (m/s^2 or rad/s^2) at `frequencies_hz`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    pub frequencies_hz: Vec<f64>,
    pub amplitudes: [Vec<f64>; 6],
}

/// The spectra of `tr`'s accelerations, on the mean step (uneven grids are treated as even:
/// a few percent of jitter smears, it does not shift).
pub fn spectrum(tr: &Trajectory) -> Option<Spectrum> {
    let n = tr.len();
    if n < 8 {
        return None;
    }
    let dt = tr.duration_s() / (n - 1) as f64;
    let fft = FftPlanner::<f64>::new().plan_fft_forward(n);
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / (n - 1) as f64).cos())
        .collect();
    let gain: f64 = window.iter().sum::<f64>() / 2.0;
    let half = n / 2 + 1;
    let amplitudes = std::array::from_fn(|k| {
        let mut buf: Vec<Complex<f64>> = (0..n)
            .map(|i| Complex::new(tr.qdd[i][k] * window[i], 0.0))
            .collect();
        fft.process(&mut buf);
        buf[..half].iter().map(|c| c.norm() / gain).collect()
    });
    let frequencies_hz = (0..half).map(|j| j as f64 / (n as f64 * dt)).collect();
    Some(Spectrum {
        frequencies_hz,
        amplitudes,
    })
}

/// The highest of the DOF's 99 %-energy frequencies (Hz), over the DOF that move.
pub fn content_hz(s: &Spectrum) -> Option<f64> {
    s.amplitudes
        .iter()
        .filter_map(|a| {
            let total: f64 = a.iter().skip(1).map(|x| x * x).sum();
            if !(total > 0.0) {
                return None;
            }
            let mut acc = 0.0;
            a.iter().enumerate().skip(1).find_map(|(j, x)| {
                acc += x * x;
                (acc >= ENERGY_SHARE * total).then(|| s.frequencies_hz[j])
            })
        })
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 Hz sinusoid with a fifth of its acceleration at 12 Hz: the peak sits at 3 Hz and
    /// the content reaches 12 Hz (the 12 Hz part holds 4 % of the energy, more than 1 %).
    #[test]
    fn finds_the_content() {
        let n = 4000;
        let mut tr = Trajectory::default();
        for i in 0..n {
            let t = i as f64 * 1e-3;
            let w1 = std::f64::consts::TAU * 3.0;
            let w2 = std::f64::consts::TAU * 12.0;
            tr.time_s.push(t);
            tr.qdd.push([
                (w1 * t).sin() + 0.2 * (w2 * t).sin(),
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ]);
        }
        let s = spectrum(&tr).unwrap();
        let peak = (0..s.frequencies_hz.len())
            .max_by(|&a, &b| s.amplitudes[0][a].total_cmp(&s.amplitudes[0][b]))
            .unwrap();
        assert!(
            (s.frequencies_hz[peak] - 3.0).abs() < 0.3,
            "{}",
            s.frequencies_hz[peak]
        );
        assert!(
            (s.amplitudes[0][peak] - 1.0).abs() < 0.1,
            "{}",
            s.amplitudes[0][peak]
        );
        let c = content_hz(&s).unwrap();
        assert!((c - 12.0).abs() < 0.5, "{c}");
    }
}
