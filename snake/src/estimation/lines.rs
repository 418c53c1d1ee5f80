//! Line extraction from one scan by split-and-merge.
//!
//! Why split-and-merge and not RANSAC: a scan is an ordered sequence of points, and the
//! planes and the step face are long contiguous runs of it. Split-and-merge uses that
//! order, finds every segment in O(n log n), and is deterministic, so a simulation
//! stays reproducible and a real scan gives the same lines every time. RANSAC would
//! need random draws per line and many iterations for the short face segment.

/// A fitted line segment (total least squares), in the frame of the points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Centroid of the points.
    pub cx: f64,
    /// Centroid of the points.
    pub cz: f64,
    /// Unit direction (dx ≥ 0, or dz > 0 when vertical).
    pub dx: f64,
    /// Unit direction.
    pub dz: f64,
    /// Number of points.
    pub count: usize,
    /// RMS distance of the points to the line.
    pub rms: f64,
    /// Smallest projection of the points on the direction (from the centroid).
    pub t_min: f64,
    /// Largest projection.
    pub t_max: f64,
}

impl Line {
    /// Unit normal (`-dz, dx`), which points up for a left-to-right line.
    pub fn normal(&self) -> (f64, f64) {
        (-self.dz, self.dx)
    }

    /// Offset `c` of `n·p = c`.
    pub fn offset(&self) -> f64 {
        let (nx, nz) = self.normal();
        nx * self.cx + nz * self.cz
    }

    /// The two end points.
    pub fn ends(&self) -> ([f64; 2], [f64; 2]) {
        (
            [self.cx + self.t_min * self.dx, self.cz + self.t_min * self.dz],
            [self.cx + self.t_max * self.dx, self.cz + self.t_max * self.dz],
        )
    }

    /// Length between the end points.
    pub fn length(&self) -> f64 {
        self.t_max - self.t_min
    }

    /// Direction angle in (-90°, 90°].
    pub fn angle(&self) -> f64 {
        self.dz.atan2(self.dx)
    }
}

/// Settings of the extraction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineParams {
    /// Split when a point lies farther than this from the chord, m.
    pub split_dist: f64,
    /// A gap between consecutive points larger than this starts a new run, m.
    pub max_gap: f64,
    /// Fewest points for a line.
    pub min_points: usize,
    /// Merge neighbours whose directions differ by less than this, rad.
    pub merge_angle: f64,
}

impl Default for LineParams {
    fn default() -> Self {
        LineParams { split_dist: 0.02, max_gap: 0.15, min_points: 6, merge_angle: 4f64.to_radians() }
    }
}

/// Reusable buffers, so extraction does not allocate.
#[derive(Debug, Default, Clone)]
pub struct LineExtractor {
    /// Settings.
    pub params: LineParams,
    stack: Vec<(usize, usize)>,
    segs: Vec<(usize, usize)>,
    /// The lines of the last call.
    pub lines: Vec<Line>,
}

impl LineExtractor {
    /// With settings, and room for scans of up to 1024 points (one URG-04LX scan
    /// has 667 beams): extraction then never allocates.
    pub fn new(params: LineParams) -> Self {
        let cap = 1024;
        LineExtractor { params, stack: Vec::with_capacity(cap), segs: Vec::with_capacity(cap), lines: Vec::with_capacity(cap) }
    }

    /// Extracts lines from ordered points; the result is in `self.lines`.
    pub fn extract(&mut self, pts: &[[f64; 2]]) -> &[Line] {
        self.lines.clear();
        self.segs.clear();
        let p = self.params;
        // Runs of points without large gaps.
        let mut start = 0;
        for i in 1..=pts.len() {
            let brk = i == pts.len() || dist(pts[i], pts[i - 1]) > p.max_gap;
            if brk {
                if i - start >= p.min_points {
                    self.stack.push((start, i - 1));
                }
                start = i;
            }
        }
        // Split.
        while let Some((a, b)) = self.stack.pop() {
            let (mut worst, mut wd) = (a, 0.0);
            for (k, &q) in pts.iter().enumerate().take(b).skip(a + 1) {
                let d = point_chord(q, pts[a], pts[b]);
                if d > wd {
                    wd = d;
                    worst = k;
                }
            }
            if wd > p.split_dist && worst > a && worst < b {
                if worst - a + 1 >= p.min_points {
                    self.stack.push((a, worst));
                }
                if b - worst + 1 >= p.min_points {
                    self.stack.push((worst, b));
                }
            } else {
                self.segs.push((a, b));
            }
        }
        self.segs.sort_unstable();
        // Fit and merge neighbours that are collinear.
        let mut i = 0;
        while i < self.segs.len() {
            let (a, mut b) = self.segs[i];
            let mut line = fit(&pts[a..=b]);
            let mut j = i + 1;
            while j < self.segs.len() {
                let (c, d) = self.segs[j];
                if c > b + 1 && dist(pts[c], pts[b]) > p.max_gap {
                    break;
                }
                let next = fit(&pts[c..=d]);
                let da = angle_diff(line.angle(), next.angle());
                let off = (line.offset() - next.offset()).abs();
                if da < p.merge_angle && off < p.split_dist {
                    let merged = fit(&pts[a..=d]);
                    if merged.rms < p.split_dist / 2.0 {
                        line = merged;
                        b = d;
                        j += 1;
                        continue;
                    }
                }
                break;
            }
            if line.count >= p.min_points {
                self.lines.push(line);
            }
            i = j;
        }
        &self.lines
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn point_chord(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ex, ez) = (b[0] - a[0], b[1] - a[1]);
    let len = (ex * ex + ez * ez).sqrt();
    if len < 1e-12 {
        return dist(q, a);
    }
    ((q[0] - a[0]) * ez - (q[1] - a[1]) * ex).abs() / len
}

fn angle_diff(a: f64, b: f64) -> f64 {
    // Lines are undirected: compare modulo π.
    let d = (a - b).rem_euclid(core::f64::consts::PI);
    d.min(core::f64::consts::PI - d)
}

/// Total-least-squares fit of a set of points.
pub fn fit(pts: &[[f64; 2]]) -> Line {
    let n = pts.len().max(1) as f64;
    let (mut cx, mut cz) = (0.0, 0.0);
    for q in pts {
        cx += q[0];
        cz += q[1];
    }
    cx /= n;
    cz /= n;
    let (mut sxx, mut szz, mut sxz) = (0.0, 0.0, 0.0);
    for q in pts {
        let (x, z) = (q[0] - cx, q[1] - cz);
        sxx += x * x;
        szz += z * z;
        sxz += x * z;
    }
    let th = 0.5 * (2.0 * sxz).atan2(sxx - szz);
    let (mut dx, mut dz) = (th.cos(), th.sin());
    if dx < 0.0 || (dx.abs() < 1e-12 && dz < 0.0) {
        dx = -dx;
        dz = -dz;
    }
    let (mut t_min, mut t_max, mut ss) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for q in pts {
        let (x, z) = (q[0] - cx, q[1] - cz);
        let t = x * dx + z * dz;
        t_min = t_min.min(t);
        t_max = t_max.max(t);
        let e = -x * dz + z * dx;
        ss += e * e;
    }
    Line { cx, cz, dx, dz, count: pts.len(), rms: (ss / n).sqrt(), t_min, t_max }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn fit_recovers_a_line() {
        let pts: Vec<[f64; 2]> = (0..50).map(|i| [i as f64 * 0.01, 0.3 * i as f64 * 0.01 - 0.2]).collect();
        let l = fit(&pts);
        assert!((l.dz / l.dx - 0.3).abs() < 1e-9);
        assert!(l.rms < 1e-12);
        assert!((l.length() - 0.49 * (1.0f64 + 0.09).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn splits_an_l_shape_into_two_lines() {
        let mut rng = Rng::new(3);
        let mut pts = Vec::new();
        // Floor from x=0.2..1.0 at z=-0.2, then a face at x=1.0 up to z=-0.1.
        for i in 0..80 {
            pts.push([0.2 + i as f64 * 0.01, -0.2 + 0.002 * rng.normal()]);
        }
        for i in 0..20 {
            pts.push([1.0 + 0.002 * rng.normal(), -0.2 + i as f64 * 0.005]);
        }
        let mut ex = LineExtractor::new(LineParams::default());
        let lines = ex.extract(&pts).to_vec();
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(lines[0].angle().abs() < 0.02);
        assert!((lines[1].angle().abs() - core::f64::consts::FRAC_PI_2).abs() < 0.1);
        assert!((lines[1].cx - 1.0).abs() < 0.005);
    }

    #[test]
    fn gaps_break_runs_and_tiny_runs_are_dropped() {
        let mut pts: Vec<[f64; 2]> = (0..30).map(|i| [i as f64 * 0.01, 0.0]).collect();
        pts.extend((0..3).map(|i| [2.0 + i as f64 * 0.01, 0.5]));
        let mut ex = LineExtractor::new(LineParams::default());
        assert_eq!(ex.extract(&pts).len(), 1);
        assert_eq!(ex.extract(&[]).len(), 0);
    }
}
