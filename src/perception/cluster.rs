//! Step 3: DBSCAN (Ester et al. 1996) over the scan's world points, with a uniform grid of
//! ε-sized cells so each neighbourhood query visits only the 3×3 cells around a point:
//! O(n log n) for the grid sort plus O(n k) for k points per neighbourhood, not O(n²).
//! Clustering is in the world plane, so a cluster straddling bearing 0 is one cluster.

/// Reusable DBSCAN workspace; every buffer is allocated once and refilled per scan.
#[derive(Debug, Clone, Default)]
pub struct Dbscan {
    /// (cell north, cell east, point index), sorted.
    grid: Vec<(i64, i64, u32)>,
    /// Grid ranges of the 3×3 cells around each point's cell.
    rows: Vec<RowRanges>,
    core: Vec<bool>,
    stack: Vec<u32>,
}

/// A grid cell (north, east) in units of ε.
type Cell = (i64, i64);
/// Index ranges into the sorted grid for the three cell rows around a cell.
type RowRanges = [(usize, usize); 3];

/// Cluster of each point: `Some(id)` with ids 0, 1, … in order of discovery, `None` = noise.
pub type Labels = Vec<Option<usize>>;

impl Dbscan {
    /// Clusters `points` (north, east, m): a point with at least `min_points` points within
    /// `eps_m` (itself included) is a core point; core points within ε of each other share a
    /// cluster, and a non-core point within ε of a core point joins the first such cluster.
    /// Writes one label per point into `labels` and returns the number of clusters.
    pub fn run(
        &mut self,
        points: &[[f64; 2]],
        eps_m: f64,
        min_points: usize,
        labels: &mut Labels,
    ) -> usize {
        labels.clear();
        labels.resize(points.len(), None);
        self.build_grid(points, eps_m);
        self.find_rows_and_cores(points, eps_m, min_points);
        let eps2 = eps_m * eps_m;
        let mut stack = std::mem::take(&mut self.stack);
        let mut clusters = 0;
        for i in 0..points.len() {
            if !self.core[i] || labels[i].is_some() {
                continue;
            }
            // Grow the cluster from core point i with an explicit stack (no recursion).
            stack.clear();
            labels[i] = Some(clusters);
            stack.push(i as u32);
            while let Some(j) = stack.pop() {
                let p = points[j as usize];
                for (lo, hi) in self.rows[j as usize] {
                    for &(_, _, k) in &self.grid[lo..hi] {
                        let k = k as usize;
                        // Labelled points need no distance check: a dense cluster is cheap.
                        if labels[k].is_none() && within(points[k], p, eps2) {
                            labels[k] = Some(clusters);
                            if self.core[k] {
                                stack.push(k as u32);
                            }
                        }
                    }
                }
            }
            clusters += 1;
        }
        self.stack = stack;
        clusters
    }

    fn build_grid(&mut self, points: &[[f64; 2]], eps_m: f64) {
        self.grid.clear();
        // `as` saturates, so even absurd coordinates give a valid (if crowded) cell.
        self.grid.extend(
            points
                .iter()
                .enumerate()
                .map(|(i, p)| (cell(p[0], eps_m), cell(p[1], eps_m), i as u32)),
        );
        self.grid.sort_unstable();
    }

    /// Each point's 3×3-cell grid ranges (scan order keeps consecutive points in one cell,
    /// so they are looked up once per cell change) and whether it is a core point (counting
    /// stops at `min_points`).
    fn find_rows_and_cores(&mut self, points: &[[f64; 2]], eps_m: f64, min_points: usize) {
        let eps2 = eps_m * eps_m;
        self.rows.clear();
        self.core.clear();
        let mut cached: Option<(Cell, RowRanges)> = None;
        for p in points {
            let c = (cell(p[0], eps_m), cell(p[1], eps_m));
            let rows = match cached {
                Some((cc, rows)) if cc == c => rows,
                _ => {
                    let rows = self.row_ranges(c);
                    cached = Some((c, rows));
                    rows
                }
            };
            let mut count = 0;
            'rows: for (lo, hi) in rows {
                for &(_, _, k) in &self.grid[lo..hi] {
                    if within(points[k as usize], *p, eps2) {
                        count += 1;
                        if count >= min_points {
                            break 'rows;
                        }
                    }
                }
            }
            self.rows.push(rows);
            self.core.push(count >= min_points);
        }
    }

    /// Grid index ranges of the three cell rows (north − 1, north, north + 1), each
    /// spanning east − 1 ..= east + 1, around cell `c`; saturated rows collapse to empty.
    fn row_ranges(&self, c: Cell) -> RowRanges {
        let (cx, cy) = c;
        let mut out = [(0, 0); 3];
        let xs = [cx.checked_sub(1), Some(cx), cx.checked_add(1)];
        for (slot, x) in out.iter_mut().zip(xs) {
            if let Some(x) = x {
                let lo = self
                    .grid
                    .partition_point(|g| (g.0, g.1) < (x, cy.saturating_sub(1)));
                let hi = self
                    .grid
                    .partition_point(|g| (g.0, g.1) <= (x, cy.saturating_add(1)));
                *slot = (lo, hi.max(lo));
            }
        }
        out
    }
}

fn within(a: [f64; 2], b: [f64; 2], eps2: f64) -> bool {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy <= eps2
}

fn cell(v: f64, eps_m: f64) -> i64 {
    (v / eps_m).floor() as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, start: [f64; 2], step: [f64; 2]) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| [start[0] + i as f64 * step[0], start[1] + i as f64 * step[1]])
            .collect()
    }

    #[test]
    fn two_runs_apart_are_two_clusters_and_a_stray_is_noise() {
        let mut pts = line(10, [0.0, 0.0], [0.05, 0.0]);
        pts.extend(line(10, [2.0, 0.0], [0.05, 0.0]));
        pts.push([5.0, 5.0]);
        let mut labels = Vec::new();
        let n = Dbscan::default().run(&pts, 0.2, 5, &mut labels);
        assert_eq!(n, 2);
        assert!(labels[..10].iter().all(|l| *l == Some(0)));
        assert!(labels[10..20].iter().all(|l| *l == Some(1)));
        assert_eq!(labels[20], None);
    }

    #[test]
    fn matches_brute_force_connectivity_on_a_grid_boundary() {
        // Points straddling cell edges (multiples of eps) must still see each other.
        let pts = line(30, [-0.39, -0.01], [0.03, 0.0]);
        let mut labels = Vec::new();
        assert_eq!(Dbscan::default().run(&pts, 0.2, 3, &mut labels), 1);
        assert!(labels.iter().all(|l| *l == Some(0)));
    }

    #[test]
    fn too_few_points_give_no_cluster() {
        let pts = line(4, [0.0, 0.0], [0.01, 0.0]);
        let mut labels = Vec::new();
        assert_eq!(Dbscan::default().run(&pts, 0.2, 5, &mut labels), 0);
        assert!(labels.iter().all(Option::is_none));
    }

    proptest::proptest! {
        #[test]
        fn agrees_with_brute_force_dbscan(
            pts in proptest::collection::vec(proptest::array::uniform2(-1.0..1.0f64), 0..120),
            eps in 0.05..0.4f64, min_points in 1usize..6,
        ) {
            let mut labels = Vec::new();
            Dbscan::default().run(&pts, eps, min_points, &mut labels);
            let near = |i: usize, j: usize| {
                let (dx, dy) = (pts[i][0] - pts[j][0], pts[i][1] - pts[j][1]);
                dx * dx + dy * dy <= eps * eps
            };
            let n = pts.len();
            let core: Vec<bool> = (0..n).map(|i| (0..n).filter(|&j| near(i, j)).count() >= min_points).collect();
            for i in 0..n {
                for j in 0..n {
                    // Core points within ε share a cluster.
                    if core[i] && core[j] && near(i, j) {
                        proptest::prop_assert_eq!(labels[i], labels[j]);
                    }
                }
                // Clustered iff core or within ε of a core point, whose cluster it takes.
                let core_nbrs: Vec<usize> = (0..n).filter(|&j| core[j] && near(i, j)).collect();
                proptest::prop_assert_eq!(labels[i].is_some(), !core_nbrs.is_empty());
                if let Some(l) = labels[i] {
                    proptest::prop_assert!(core_nbrs.iter().any(|&j| labels[j] == Some(l)));
                }
            }
        }
    }
}
