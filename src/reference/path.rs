//! The waypoint path and its sampling at the nominal speeds (docs/ARCHITECTURE.md §4).

use super::ReferenceError;
use std::path::Path as FsPath;

/// Horizontal and vertical nominal speeds along the path, m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Speeds {
    /// Along the ground, m/s.
    pub horizontal_mps: f64,
    /// Up or down, m/s.
    pub vertical_mps: f64,
}

/// A polyline of waypoints, timed at the nominal speeds: a leg takes
/// max(horizontal length / v_h, vertical length / v_v).
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Waypoints in NED, m (z = −altitude).
    pts: Vec<[f64; 3]>,
    /// Time at which each waypoint is reached, s (t[0] = 0).
    t: Vec<f64>,
}

/// One sample of the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// Position on the path (north, east, down), m.
    pub p_ned_m: [f64; 3],
    /// Horizontal direction of travel there (0 = north, clockwise), rad.
    pub dir_rad: f64,
    /// At or past the final waypoint.
    pub at_goal: bool,
}

/// The CSV layouts a path can be read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsvFormat {
    /// `north_m,east_m,altitude_m` (NED, altitude up).
    Ned,
    /// The BIT* planner's `x,y,z[,yaw]` in ENU (x east, y north, z up); yaw is ignored.
    BitStarEnu,
}

impl Path {
    /// A path through `waypoints_m` = [north, east, altitude], flown in order.
    ///
    /// # Errors
    /// No waypoint, or a non-finite coordinate (named by index).
    pub fn new(waypoints_m: &[[f64; 3]], speeds: Speeds) -> Result<Self, ReferenceError> {
        if waypoints_m.is_empty() {
            return Err(ReferenceError::EmptyPath);
        }
        if let Some(i) = waypoints_m
            .iter()
            .position(|w| w.iter().any(|v| !v.is_finite()))
        {
            return Err(ReferenceError::NonFinite { index: i });
        }
        let pts: Vec<[f64; 3]> = waypoints_m.iter().map(|w| [w[0], w[1], -w[2]]).collect();
        let mut t = vec![0.0];
        for w in pts.windows(2) {
            let h = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            let v = (w[1][2] - w[0][2]).abs();
            let dt = (h / speeds.horizontal_mps)
                .max(v / speeds.vertical_mps)
                .max(1e-9);
            t.push(t.last().copied().unwrap_or(0.0) + dt);
        }
        Ok(Self { pts, t })
    }

    /// Reads a path from CSV text with a header line; `file` names errors.
    ///
    /// # Errors
    /// A malformed line (with its 1-based number), too few columns, or an empty path.
    pub fn from_csv(
        text: &str,
        file: &FsPath,
        fmt: CsvFormat,
        speeds: Speeds,
    ) -> Result<Self, ReferenceError> {
        let mut wps = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty()
                || line.starts_with('#')
                || (i == 0 && line.chars().any(|c| c.is_ascii_alphabetic()))
            {
                continue;
            }
            let bad = |msg: &str| ReferenceError::Csv {
                file: file.display().to_string(),
                line: i + 1,
                msg: msg.into(),
            };
            let v: Vec<f64> = line
                .split(',')
                .map(|c| c.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| bad(&format!("{e}: {line:?}")))?;
            if v.len() < 3 {
                return Err(bad(&format!("expected 3 columns, found {}", v.len())));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(bad("non-finite coordinate"));
            }
            wps.push(match fmt {
                CsvFormat::Ned => [v[0], v[1], v[2]],
                CsvFormat::BitStarEnu => [v[1], v[0], v[2]],
            });
        }
        Self::new(&wps, speeds)
    }

    /// Waypoints in NED, m.
    pub fn points_ned_m(&self) -> &[[f64; 3]] {
        &self.pts
    }

    /// Total duration at the nominal speeds, s.
    pub fn duration_s(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// The path time of the point nearest `p_ned_m` (3D distance; on ties the later point).
    pub fn nearest_time_s(&self, p_ned_m: [f64; 3]) -> f64 {
        let mut best = (f64::INFINITY, 0.0);
        for (k, w) in self.pts.windows(2).enumerate() {
            let d: [f64; 3] = std::array::from_fn(|i| w[1][i] - w[0][i]);
            let len2: f64 = d.iter().map(|v| v * v).sum();
            let frac = if len2 > 0.0 {
                ((0..3).map(|i| (p_ned_m[i] - w[0][i]) * d[i]).sum::<f64>() / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dist2: f64 = (0..3)
                .map(|i| (w[0][i] + frac * d[i] - p_ned_m[i]).powi(2))
                .sum();
            if dist2 <= best.0 + 1e-12 {
                best = (dist2, self.t[k] + frac * (self.t[k + 1] - self.t[k]));
            }
        }
        best.1
    }

    /// The path at time `t_s` (held at the last waypoint past the end).
    pub fn sample(&self, t_s: f64) -> PathSample {
        let n = self.pts.len();
        if n == 1 {
            return PathSample {
                p_ned_m: self.pts[0],
                dir_rad: 0.0,
                at_goal: true,
            };
        }
        let k = self.t.partition_point(|&tk| tk <= t_s).clamp(1, n - 1) - 1;
        let (a, b) = (self.pts[k], self.pts[k + 1]);
        let frac = ((t_s - self.t[k]) / (self.t[k + 1] - self.t[k])).clamp(0.0, 1.0);
        PathSample {
            p_ned_m: std::array::from_fn(|i| a[i] + frac * (b[i] - a[i])),
            dir_rad: self.leg_dir(k),
            at_goal: t_s >= self.duration_s(),
        }
    }

    /// Horizontal direction of leg k, or of the nearest earlier leg that has one.
    fn leg_dir(&self, k: usize) -> f64 {
        (0..=k)
            .rev()
            .map(|j| {
                (
                    self.pts[j + 1][0] - self.pts[j][0],
                    self.pts[j + 1][1] - self.pts[j][1],
                )
            })
            .find(|(dn, de)| dn.hypot(*de) > 1e-9)
            .map_or(0.0, |(dn, de)| de.atan2(dn))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEEDS: Speeds = Speeds {
        horizontal_mps: 0.2,
        vertical_mps: 0.5,
    };

    #[test]
    fn samples_at_nominal_speed_and_holds_the_end() {
        let p = Path::new(&[[0.0, 0.0, 1.2], [1.0, 0.0, 1.2]], SPEEDS).unwrap();
        assert!((p.duration_s() - 5.0).abs() < 1e-12);
        let s = p.sample(2.5);
        assert!((s.p_ned_m[0] - 0.5).abs() < 1e-12 && (s.p_ned_m[2] + 1.2).abs() < 1e-12);
        assert!(!s.at_goal);
        let end = p.sample(9.0);
        assert_eq!(end.p_ned_m, [1.0, 0.0, -1.2]);
        assert!(end.at_goal);
    }

    #[test]
    fn climb_is_timed_by_the_vertical_speed() {
        let p = Path::new(&[[0.0, 0.0, 1.0], [0.1, 0.0, 2.0]], SPEEDS).unwrap();
        assert!((p.duration_s() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn nearest_point_projects_onto_the_polyline() {
        let p = Path::new(&[[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 2.0, 1.0]], SPEEDS).unwrap();
        assert!((p.nearest_time_s([1.0, 0.7, -1.0]) - 5.0).abs() < 1e-9);
        assert!((p.nearest_time_s([2.5, 1.0, -1.0]) - 15.0).abs() < 1e-9);
        assert!((p.sample(12.0).dir_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn bitstar_csv_is_enu() {
        let text = "x,y,z,yaw\n1.0,2.0,1.5,0.0\n3.0,2.0,1.5,0.1\n";
        let p = Path::from_csv(text, FsPath::new("b.csv"), CsvFormat::BitStarEnu, SPEEDS).unwrap();
        assert_eq!(p.points_ned_m()[0], [2.0, 1.0, -1.5]);
    }

    #[test]
    fn malformed_csv_names_the_line() {
        let text = "north_m,east_m,altitude_m\n0,0,1\n1,x,1\n";
        let e = Path::from_csv(text, FsPath::new("w.csv"), CsvFormat::Ned, SPEEDS).unwrap_err();
        assert!(e.to_string().starts_with("w.csv:3: "), "{e}");
        let e = Path::from_csv(
            "north_m,east_m,altitude_m\n",
            FsPath::new("w.csv"),
            CsvFormat::Ned,
            SPEEDS,
        )
        .unwrap_err();
        assert!(matches!(e, ReferenceError::EmptyPath));
    }
}
