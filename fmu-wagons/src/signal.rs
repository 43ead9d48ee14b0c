//! The Y/Q signal chain of `YQ2m` (EN 14363 / UIC 518 practice): the instantaneous ratio
//! low-passed by a 4th-order Butterworth filter run at a fixed sample period of simulated time,
//! then averaged over a sliding window of distance (2 m), the window advanced every 0.5 m.
//!
//! The filter runs on its own fixed sample grid, so `YQ2m` depends neither on the communication
//! step nor on the integrator's step limit.

use std::f64::consts::PI;

/// One second-order low-pass section (direct form II transposed), coefficients normalised so
/// that a0 = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// The bilinear transform (frequency pre-warped to the cut-off) of the analog section
    /// 1 / (s^2 / w^2 + s / (Q w) + 1).
    fn low_pass(cutoff: f64, sample_period: f64, quality: f64) -> Biquad {
        let k = (PI * cutoff * sample_period).tan();
        let norm = 1.0 / (1.0 + k / quality + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [
                2.0 * (k * k - 1.0) * norm,
                (1.0 - k / quality + k * k) * norm,
            ],
        }
    }

    #[inline]
    fn step(&self, z: &mut [f64; 2], x: f64) -> f64 {
        let y = self.b[0] * x + z[0];
        z[0] = self.b[1] * x - self.a[0] * y + z[1];
        z[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    /// The state in which a constant input `x` gives the output `x` (unit DC gain).
    fn steady(&self, x: f64) -> [f64; 2] {
        let z1 = (self.b[2] - self.a[1]) * x;
        [(self.b[1] - self.a[0]) * x + z1, z1]
    }
}

/// A 4th-order Butterworth low-pass filter as two cascaded sections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth4 {
    sections: [Biquad; 2],
    /// Sample period, s.
    pub sample_period: f64,
}

/// The state of one channel of a [`Butterworth4`].
pub type FilterState = [[f64; 2]; 2];

impl Butterworth4 {
    /// Cut-off `cutoff` (Hz, -3 dB) at sample period `sample_period` (s).
    pub fn new(cutoff: f64, sample_period: f64) -> Butterworth4 {
        // The poles of the 4th-order Butterworth polynomial, paired: Q = 1 / (2 cos theta) with
        // theta = pi/8 and 3 pi/8.
        let q = |theta: f64| 1.0 / (2.0 * theta.cos());
        Butterworth4 {
            sections: [
                Biquad::low_pass(cutoff, sample_period, q(PI / 8.0)),
                Biquad::low_pass(cutoff, sample_period, q(3.0 * PI / 8.0)),
            ],
            sample_period,
        }
    }

    /// The state of a channel that has seen the constant `x` forever.
    pub fn steady(&self, x: f64) -> FilterState {
        [self.sections[0].steady(x), self.sections[1].steady(x)]
    }

    /// One sample.
    #[inline]
    pub fn step(&self, z: &mut FilterState, x: f64) -> f64 {
        let y = self.sections[0].step(&mut z[0], x);
        self.sections[1].step(&mut z[1], y)
    }
}

/// Samples of the window per window length (2 m / 0.5 m).
pub const WINDOW_BINS: usize = 4;

/// A sliding mean over distance: the distance is cut into bins of `bin` m, each bin's mean is
/// the distance integral of the signal over the bin (trapezoids) divided by its length, and the
/// output, updated when a bin is complete, is the mean of the last [`WINDOW_BINS`] bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceWindow {
    /// Means of the last complete bins (ring).
    bins: [f64; WINDOW_BINS],
    /// Next slot of the ring.
    next: usize,
    /// Distance integral over the open bin, m.
    integral: f64,
    /// Last sample: distance (m) and value.
    last_s: f64,
    last_x: f64,
}

impl DistanceWindow {
    /// A window that has seen the constant `x` up to distance `s`.
    pub fn new(x: f64, s: f64, bin: f64) -> DistanceWindow {
        let start = (s / bin).floor() * bin;
        DistanceWindow {
            bins: [x; WINDOW_BINS],
            next: 0,
            integral: x * (s - start),
            last_s: s,
            last_x: x,
        }
    }

    /// Add the sample `x` at distance `s` (m); a sample at or behind the last distance only
    /// replaces the last value (the window is over distance run).
    pub fn push(&mut self, x: f64, s: f64, bin: f64) {
        if s > self.last_s {
            let mut s0 = self.last_s;
            let mut x0 = self.last_x;
            // Close every bin boundary passed since the last sample.
            let mut boundary = ((s0 / bin).floor() + 1.0) * bin;
            while boundary <= s {
                let xb = x0 + (x - x0) * (boundary - s0) / (s - s0);
                self.integral += 0.5 * (x0 + xb) * (boundary - s0);
                self.bins[self.next] = self.integral / bin;
                self.next = (self.next + 1) % WINDOW_BINS;
                self.integral = 0.0;
                (s0, x0) = (boundary, xb);
                boundary += bin;
            }
            self.integral += 0.5 * (x0 + x) * (s - s0);
            self.last_s = s;
        }
        self.last_x = x;
    }

    /// The mean over the last complete window.
    pub fn mean(&self) -> f64 {
        self.bins.iter().sum::<f64>() / WINDOW_BINS as f64
    }

    /// Every value, in a fixed order (FMU states).
    pub fn values(&self) -> [f64; WINDOW_BINS + 4] {
        let b = &self.bins;
        [
            b[0],
            b[1],
            b[2],
            b[3],
            self.next as f64,
            self.integral,
            self.last_s,
            self.last_x,
        ]
    }

    /// The inverse of [`DistanceWindow::values`].
    pub fn from_values(v: &[f64; WINDOW_BINS + 4]) -> DistanceWindow {
        DistanceWindow {
            bins: [v[0], v[1], v[2], v[3]],
            next: v[4] as usize % WINDOW_BINS,
            integral: v[5],
            last_s: v[6],
            last_x: v[7],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state amplitude of the filter's response to a unit sine of `f` Hz.
    fn measured_gain(filter: &Butterworth4, f: f64) -> f64 {
        let mut z = filter.steady(0.0);
        let ts = filter.sample_period;
        // 2 s of settling (the slowest pole decays as exp(-2 pi 20 Hz sin(pi/8) t): 1e-26 by
        // then), then the peak over 1 s.
        let (settle, measure) = ((2.0 / ts) as usize, (1.0 / ts) as usize);
        let mut peak: f64 = 0.0;
        for k in 0..settle + measure {
            let y = filter.step(&mut z, (2.0 * PI * f * k as f64 * ts).sin());
            if k >= settle {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    /// The digital filter against the analytic Butterworth magnitude 1 / sqrt(1 + (f/fc)^8):
    /// at 10 kHz sampling the bilinear transform's frequency warping shifts 80 Hz by 0.02 %,
    /// and the peak of a sampled sine misses the true amplitude by at most
    /// 1 - cos(pi f Ts) = 3e-4 at 80 Hz: 0.5 % is the tolerance. A wrong order or cut-off
    /// misses by far more (3rd order at 80 Hz: 1.6e-2 instead of 3.9e-3).
    #[test]
    fn frequency_response_is_the_butterworth_magnitude() {
        let (fc, ts) = (20.0, 1e-4);
        let filter = Butterworth4::new(fc, ts);
        for f in [5.0, 20.0, 80.0] {
            let analytic = 1.0 / (1.0 + (f / fc).powi(8)).sqrt();
            let g = measured_gain(&filter, f);
            assert!(
                (g / analytic - 1.0).abs() < 5e-3,
                "{f} Hz: gain {g}, Butterworth {analytic}"
            );
        }
    }

    /// A constant passes the filter unchanged from its steady state (unit DC gain). Tolerance
    /// 1e-9: at 20 Hz / 10 kHz the coefficients' rounding (1e-16) is amplified by
    /// 1 / (1 + a1 + a2) = 1 / (4 K^2 norm) ~ 6e3 per section.
    #[test]
    fn steady_state_passes_a_constant() {
        let filter = Butterworth4::new(20.0, 1e-4);
        let mut z = filter.steady(0.37);
        for _ in 0..1000 {
            let y = filter.step(&mut z, 0.37);
            assert!((y - 0.37).abs() < 1e-9, "{y}");
        }
    }

    /// The window average of a constant is the constant, whatever the sample spacing
    /// (0.13 m per sample does not divide the 0.5 m bins).
    #[test]
    fn window_of_a_constant_is_the_constant() {
        let mut w = DistanceWindow::new(0.0, 100.07, 0.5);
        for k in 1..100 {
            w.push(0.25, 100.07 + 0.13 * k as f64, 0.5);
        }
        assert!((w.mean() - 0.25).abs() < 1e-12, "{}", w.mean());
    }

    /// A ramp x = s over the window: the mean of the last 2 m of complete bins is the value at
    /// their centre (the trapezoid rule is exact for a linear signal), updated per 0.5 m.
    #[test]
    fn window_of_a_ramp_is_its_value_at_the_window_centre() {
        let mut w = DistanceWindow::new(0.0, 0.0, 0.5);
        let mut s = 0.0;
        while s < 10.2 {
            s += 0.07;
            w.push(s, s, 0.5);
        }
        // Last complete bin ends at 10.0 m: window 8.0..10.0 m, centre 9.0 m.
        assert!((w.mean() - 9.0).abs() < 1e-9, "{}", w.mean());
    }

    /// A state written and read back continues identically.
    #[test]
    fn window_values_round_trip() {
        let mut w = DistanceWindow::new(0.1, 3.3, 0.5);
        w.push(0.4, 4.1, 0.5);
        let v = DistanceWindow::from_values(&w.values());
        assert_eq!(v, w);
    }
}
