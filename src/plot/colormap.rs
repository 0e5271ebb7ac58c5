//! Colour maps: piecewise-linear ramps through hand-picked sRGB control colours.
//!
//! [`VIRIDIS_LIKE`] runs dark blue-violet → teal → green → yellow with lightness increasing
//! throughout (checked by a test on CIE L*), so a value's order reads from brightness alone
//! and survives greyscale printing. [`JOINT_ANGLE`] maps the arm joint angle α from blue
//! (0 rad, unfolded) through violet to red (π/2 rad, folded).

use std::f64::consts::FRAC_PI_2;

/// An 8-bit sRGB colour.
pub type Rgb = [u8; 3];

/// The plotters colour of `c`.
pub fn rgb(c: Rgb) -> plotters::style::RGBColor {
    plotters::style::RGBColor(c[0], c[1], c[2])
}

/// The colour of a missing or non-finite value (a neutral grey no map here contains).
pub const NO_DATA: Rgb = [200, 200, 200];

/// A ramp through `(position, colour)` stops with strictly increasing positions from 0 to 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColorMap {
    stops: &'static [(f64, Rgb)],
}

/// Perceptually ordered dark-to-bright ramp for costs (viridis-like).
pub const VIRIDIS_LIKE: ColorMap = ColorMap {
    stops: &[
        (0.00, [68, 1, 84]),
        (0.20, [65, 66, 135]),
        (0.40, [44, 114, 142]),
        (0.60, [33, 160, 135]),
        (0.80, [110, 204, 88]),
        (1.00, [253, 231, 37]),
    ],
};

/// Joint angle α over [0, π/2] rad, normalized: blue unfolded → red folded.
pub const JOINT_ANGLE: ColorMap = ColorMap {
    stops: &[
        (0.0, [36, 90, 200]),
        (0.5, [150, 70, 170]),
        (1.0, [215, 40, 40]),
    ],
};

/// The joint-angle range [`JOINT_ANGLE`] spans, rad.
pub const JOINT_ANGLE_RANGE_RAD: (f64, f64) = (0.0, FRAC_PI_2);

impl ColorMap {
    /// The colour at `t` in [0, 1] (clamped) rounded to 8 bits; [`NO_DATA`] for NaN.
    pub fn at(&self, t: f64) -> Rgb {
        if t.is_nan() {
            return NO_DATA;
        }
        self.at_exact(t).map(|v| v.round() as u8)
    }

    /// The unrounded sRGB channels (0–255) at `t` in [0, 1] (clamped; NaN reads as 0).
    pub fn at_exact(&self, t: f64) -> [f64; 3] {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let i = self.stops.partition_point(|(p, _)| *p < t).max(1);
        let ((p0, c0), (p1, c1)) = (self.stops[i - 1], self.stops[i]);
        let w = (t - p0) / (p1 - p0);
        std::array::from_fn(|k| f64::from(c0[k]) + w * (f64::from(c1[k]) - f64::from(c0[k])))
    }

    /// The colour of `value` on the scale `range = (low, high)`: low → bottom colour,
    /// high → top colour, outside clamped, NaN (or a NaN/empty range) → [`NO_DATA`].
    pub fn map(&self, value: f64, range: (f64, f64)) -> Rgb {
        self.at(normalize(value, range))
    }

    /// The colour of the scale's low end.
    pub fn bottom(&self) -> Rgb {
        self.at(0.0)
    }

    /// The colour of the scale's high end.
    pub fn top(&self) -> Rgb {
        self.at(1.0)
    }
}

/// `(value − low) / (high − low)`; NaN when the value or the range is unusable
/// (non-finite, or `high <= low`). Infinite values clamp to the ends.
pub fn normalize(value: f64, range: (f64, f64)) -> f64 {
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && hi > lo) || value.is_nan() {
        return f64::NAN;
    }
    ((value - lo) / (hi - lo)).clamp(0.0, 1.0)
}

/// The colour of joint angle `alpha_rad` (clamped to [0, π/2]); [`NO_DATA`] for NaN.
pub fn joint_angle_color(alpha_rad: f64) -> Rgb {
    JOINT_ANGLE.map(alpha_rad, JOINT_ANGLE_RANGE_RAD)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CIE L* (D65) of sRGB channels in 0–255, 0 (black) … 100 (white).
    fn lightness(c: [f64; 3]) -> f64 {
        let lin = |v: f64| {
            let v = v / 255.0;
            if v <= 0.04045 {
                v / 12.92
            } else {
                ((v + 0.055) / 1.055).powf(2.4)
            }
        };
        let y = 0.2126 * lin(c[0]) + 0.7152 * lin(c[1]) + 0.0722 * lin(c[2]);
        if y > 216.0 / 24389.0 {
            116.0 * y.cbrt() - 16.0
        } else {
            y * 24389.0 / 27.0
        }
    }

    #[test]
    fn viridis_like_lightness_rises_monotonically() {
        let t = |i: u32| f64::from(i) / 1024.0;
        let exact: Vec<f64> = (0..=1024)
            .map(|i| lightness(VIRIDIS_LIKE.at_exact(t(i))))
            .collect();
        for (i, w) in exact.windows(2).enumerate() {
            assert!(
                w[1] > w[0],
                "L* drops at t = {}: {} → {}",
                t(i as u32),
                w[0],
                w[1]
            );
        }
        // A usable spread: from dark (L* < 20) to bright (L* > 85).
        assert!(
            exact[0] < 20.0 && exact[1024] > 85.0,
            "{} … {}",
            exact[0],
            exact[1024]
        );
        // Rounding to 8 bits may wobble by quantization only (one channel step ≈ 0.3 L*).
        let eight_bit = |i: u32| lightness(VIRIDIS_LIKE.at(t(i)).map(f64::from));
        for i in 0..1024 {
            assert!(
                eight_bit(i + 1) > eight_bit(i) - 0.2,
                "8-bit L* drops at t = {}",
                t(i)
            );
        }
    }

    #[test]
    fn endpoints_are_the_control_colours() {
        assert_eq!(VIRIDIS_LIKE.bottom(), [68, 1, 84]);
        assert_eq!(VIRIDIS_LIKE.top(), [253, 231, 37]);
        assert_eq!(VIRIDIS_LIKE.at(-3.0), [68, 1, 84]);
        assert_eq!(VIRIDIS_LIKE.at(f64::INFINITY), [253, 231, 37]);
        assert_eq!(VIRIDIS_LIKE.at(0.4), [44, 114, 142]);
        // Halfway between the 0.4 and 0.6 stops.
        assert_eq!(VIRIDIS_LIKE.at(0.5), [39, 137, 139]);
    }

    #[test]
    fn values_map_through_the_range() {
        assert_eq!(VIRIDIS_LIKE.map(10.0, (2.0, 10.0)), VIRIDIS_LIKE.top());
        assert_eq!(VIRIDIS_LIKE.map(f64::NAN, (0.0, 1.0)), NO_DATA);
        assert_eq!(VIRIDIS_LIKE.map(0.5, (1.0, 1.0)), NO_DATA);
        assert_eq!(
            VIRIDIS_LIKE.map(f64::NEG_INFINITY, (0.0, 1.0)),
            VIRIDIS_LIKE.bottom()
        );
    }

    #[test]
    fn joint_angle_runs_blue_to_red() {
        let unfolded = joint_angle_color(0.0);
        let folded = joint_angle_color(FRAC_PI_2);
        assert_eq!(unfolded, [36, 90, 200]);
        assert_eq!(folded, [215, 40, 40]);
        assert_eq!(joint_angle_color(9.0), folded);
        assert_eq!(joint_angle_color(f64::NAN), NO_DATA);
        // Red rises and blue falls monotonically with α.
        let c: Vec<Rgb> = (0..=20)
            .map(|i| joint_angle_color(FRAC_PI_2 * f64::from(i) / 20.0))
            .collect();
        assert!(c
            .windows(2)
            .all(|w| w[1][0] >= w[0][0] && w[1][2] <= w[0][2]));
    }
}
