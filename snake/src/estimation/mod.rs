//! Step estimation (Algorithm 2, Appendix A): lines from the scan, the rear plane, the
//! front plane and the step face, then `x̃_s`, `h̃_s`, `z̃_r` and the height EKF.

pub mod ekf;
pub mod lines;

use crate::sensors::Scan;
use ekf::{EkfParams, HeightEkf};
use lines::{Line, LineExtractor, LineParams};

/// Settings of the step detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorParams {
    /// Line extraction.
    pub lines: LineParams,
    /// A line within this angle of level (after undoing the head pitch) is a plane, rad.
    pub plane_angle: f64,
    /// A line within this angle of vertical is a face, rad.
    pub face_angle: f64,
    /// Smallest step height that counts as a front plane, m.
    pub min_step: f64,
    /// Shortest plane line, m.
    pub min_plane_len: f64,
    /// Shortest face line, m.
    pub min_face_len: f64,
    /// Standard deviation of one step-distance reading, m.
    pub edge_sigma: f64,
    /// How far the step may move in odometry coordinates per metre of odometry
    /// travel (slippage: `1 − 1/slip`, at most 1).
    pub edge_drift: f64,
    /// Bearing window under the front plane's near end that must show the drop past
    /// the edge: five returns below the plane by four times its line's RMS (at least
    /// `min_step`, at most half the gap), rad.
    pub edge_drop_window: f64,
    /// Error bound of the step distance given in advance (Assumption 4), m.
    pub x_err: f64,
    /// Smallest error bound of the height (Assumption 3), m.
    pub z_err: f64,
    /// Multiple of the EKF's standard deviation used as the height bound while it is
    /// larger than `z_err`.
    pub z_err_sigmas: f64,
}

impl DetectorParams {
    /// The experiment's bounds (`x̄_s^e = z̄_s^e = 0.03 m`).
    pub fn experiment() -> Self {
        DetectorParams {
            lines: LineParams::default(),
            plane_angle: 10f64.to_radians(),
            face_angle: 10f64.to_radians(),
            min_step: 0.012,
            min_plane_len: 0.05,
            min_face_len: 0.02,
            edge_sigma: 0.01,
            edge_drift: 1.0,
            edge_drop_window: 10f64.to_radians(),
            x_err: 0.03,
            z_err: 0.03,
            z_err_sigmas: 3.0,
        }
    }
}

/// What one scan showed (Algorithm 2's branches).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Detection {
    /// The rear plane was seen.
    pub rear: bool,
    /// The front plane (a plane higher than the rear one) was seen.
    pub front: bool,
    /// The step face was seen.
    pub face: bool,
    /// Step distance from the sensor along the level x axis, m.
    pub x_s_rel: Option<f64>,
    /// Gap between the planes along the sensor's z_s axis, m.
    pub h_s: Option<f64>,
    /// Head pitch measured from the plane lines, rad.
    pub theta: Option<f64>,
    /// Height of the sensor over the rear plane (27), m.
    pub z_r: Option<f64>,
}

impl Detection {
    /// Both planes seen: the observation that counts (Algorithm 2's first branch).
    pub fn both_planes(&self) -> bool {
        self.rear && self.front && self.h_s.is_some()
    }

    /// The step was found (its face or its front plane).
    pub fn step_found(&self) -> bool {
        self.x_s_rel.is_some()
    }
}

/// The estimate handed to the planner, in the robot's internal frame: x from odometry,
/// z above the rear plane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// `x̃_s`, m.
    pub x_s: f64,
    /// `z̃_s`, m.
    pub z_s: f64,
    /// `x̄_s^e`, m.
    pub x_err: f64,
    /// `z̄_s^e`, m.
    pub z_err: f64,
    /// EKF standard deviation of the height, m.
    pub z_sigma: f64,
    /// Height observations (both planes) so far.
    pub observations: u32,
}

/// Algorithm 2 with its state: the EKF and the last step position.
#[derive(Debug, Clone)]
pub struct StepEstimator {
    /// Settings.
    pub params: DetectorParams,
    extractor: LineExtractor,
    pts: Vec<[f64; 2]>,
    ekf: HeightEkf,
    ekf_params: EkfParams,
    l: f64,
    x_s: Option<f64>,
    /// Variance of `x_s`, m².
    x_s_var: f64,
    /// Odometry x at which `x_s` was last accepted.
    x_s_at: f64,
    last_theta_model: f64,
    /// The last detection.
    pub last: Detection,
}

impl StepEstimator {
    /// A fresh estimator; the height starts at the admissible maximum `l`.
    pub fn new(params: DetectorParams, l: f64) -> Self {
        let ekf_params = EkfParams::for_module_length(l);
        StepEstimator {
            params,
            extractor: LineExtractor::new(params.lines),
            pts: Vec::with_capacity(1024),
            ekf: HeightEkf::new(ekf_params, 0.0, l),
            ekf_params,
            l,
            x_s: None,
            x_s_var: 0.0,
            x_s_at: 0.0,
            last_theta_model: 0.0,
            last: Detection::default(),
        }
    }

    /// Forgets the step (for the next one of a staircase).
    pub fn reset(&mut self) {
        self.ekf = HeightEkf::new(self.ekf_params, 0.0, self.l);
        self.x_s = None;
        self.last = Detection::default();
    }

    /// Moves the step to `x_s` (odometry), seen from the head at `head_x`: for when the
    /// head came down short of it. Further readings refine it from there.
    pub fn place_step(&mut self, x_s: f64, head_x: f64) {
        self.x_s = Some(x_s);
        self.x_s_var = self.params.edge_sigma * self.params.edge_sigma;
        self.x_s_at = head_x;
    }

    /// Forgets the height (back to the conservative maximum `l`) but keeps the
    /// step's place: for when the head sits at the viewing height the estimate asks
    /// for and still cannot see the front plane, so the estimate is too low.
    pub fn distrust_height(&mut self) {
        self.ekf = HeightEkf::new(self.ekf_params, self.ekf.x[0], self.l);
    }

    /// Whether a step has been found since the last reset.
    pub fn found(&self) -> bool {
        self.x_s.is_some()
    }

    /// The EKF.
    pub fn ekf(&self) -> &HeightEkf {
        &self.ekf
    }

    /// Processes one scan taken from the head at internal-model x `head_x`, with the
    /// internal model's head pitch `theta_model`. Returns what the scan showed.
    pub fn process(&mut self, scan: &Scan, head_x: f64, theta_model: f64) -> Detection {
        let d = self.detect(scan, self.ekf.x[0]);
        self.ekf.predict(theta_model - self.last_theta_model);
        self.last_theta_model = theta_model;
        if let (Some(th), Some(h)) = (d.theta, d.h_s) {
            if d.both_planes() && !self.ekf.update(th, h) && self.ekf.rejected >= 5 {
                // Persistent disagreement: the first pairing was the wrong one. Start
                // over from the conservative maximum.
                self.ekf = HeightEkf::new(self.ekf_params, self.ekf.x[0], self.l);
                self.ekf.update(th, h);
            }
        }
        if let Some(dx) = d.x_s_rel {
            let x = head_x + dx;
            // Once the step is placed, a reading far from it is another feature (or the
            // edge seen at the border of the field); the face always re-places it.
            // The gate widens by the odometry travelled since the last accepted reading:
            // slippage moves the step in odometry coordinates by up to that much.
            let travel = (head_x - self.x_s_at).abs();
            let gate = self.params.x_err + travel;
            let r = self.params.edge_sigma * self.params.edge_sigma;
            match self.x_s {
                Some(old) if !(d.face && dx > 0.1) && (x - old).abs() > gate => {}
                // Within the gate: a scalar Kalman update. The step stays put while the
                // head waits and may drift with slippage while it moves.
                Some(old) if (x - old).abs() <= gate => {
                    let q = self.params.edge_drift * travel;
                    let p = self.x_s_var + q * q;
                    let k = p / (p + r);
                    self.x_s = Some(old + k * (x - old));
                    self.x_s_var = (1.0 - k) * p;
                    self.x_s_at = head_x;
                }
                _ => {
                    self.x_s = Some(x);
                    self.x_s_var = r;
                    self.x_s_at = head_x;
                }
            }
        }
        self.last = d;
        d
    }

    /// The current estimate and bounds, if the step was found.
    pub fn estimate(&self) -> Option<Estimate> {
        let x_s = self.x_s?;
        let sigma = self.ekf.height_sigma();
        Some(Estimate {
            x_s,
            z_s: self.ekf.height(),
            x_err: self.params.x_err,
            // The fixed bound unless it would leave no room under `l` for region (iii);
            // never tighter than the EKF's own spread.
            z_err: self.params.z_err.min(self.l - 0.003 - self.ekf.height()).max(self.params.z_err_sigmas * sigma),
            z_sigma: sigma,
            observations: self.ekf.updates,
        })
    }

    /// Algorithm 2 on one scan, the level frame taken from head pitch `theta`.
    pub fn detect(&mut self, scan: &Scan, theta: f64) -> Detection {
        self.pts.clear();
        for (i, &r) in scan.ranges_m.iter().enumerate() {
            if r.is_finite() {
                let a = scan.angle(i);
                self.pts.push([r * a.cos(), r * a.sin()]);
            }
        }
        let p = self.params;
        let lines = self.extractor.extract(&self.pts);
        let (c, s) = (theta.cos(), theta.sin());
        let level = |l: &Line| -> (f64, f64, f64) {
            // Direction angle, mean height and centroid x in the level frame.
            let (dx, dz) = (c * l.dx - s * l.dz, s * l.dx + c * l.dz);
            (dz.atan2(dx), s * l.cx + c * l.cz, c * l.cx - s * l.cz)
        };
        let is_plane = |a: f64| a.sin().abs() < p.plane_angle.sin();
        let mut rear: Option<(Line, f64)> = None;
        for l in lines {
            let (a, z, _) = level(l);
            if is_plane(a) && l.length() >= p.min_plane_len && z < -0.005 && rear.is_none_or(|(_, rz)| z < rz) {
                rear = Some((*l, z));
            }
        }
        let mut d = Detection::default();
        let Some((rl, rz)) = rear else { return d };
        d.rear = true;
        // Level x of the rear plane's near end: a face stands at the rear plane's far
        // side. Over a step, where the plane below the head is taken for the rear one,
        // range noise along the steep beams under the sensor forms vertical "faces"
        // near x = 0, before that plane begins.
        let rear_near = {
            let (e0, e1) = rl.ends();
            (c * e0[0] - s * e0[1]).min(c * e1[0] - s * e1[1])
        };
        let mut front: Option<(Line, f64)> = None;
        let mut face: Option<(Line, f64)> = None;
        for l in lines {
            let (a, z, x) = level(l);
            if is_plane(a) && l.length() >= p.min_plane_len && z > rz + p.min_step && front.is_none_or(|(_, fz)| z < fz) {
                front = Some((*l, z));
            }
            if a.cos().abs() < p.face_angle.sin() && l.length() >= p.min_face_len && l.count >= 8 && x > 0.03 {
                let (e0, e1) = l.ends();
                let bottom = (s * e0[0] + c * e0[1]).min(s * e1[0] + c * e1[1]);
                // A face stands on the rear plane.
                // Range noise scatters a plane's points along the beams: under a steep
                // beam that looks like a face, but it runs along the line of sight.
                let along_beam = (l.dz.atan2(l.dx) - l.cz.atan2(l.cx)).sin().abs() < 25f64.to_radians().sin();
                if (bottom - rz).abs() < 0.03 && rear_near < x - 0.01 && !along_beam && face.is_none_or(|(_, fx)| x < fx) {
                    face = Some((*l, x));
                }
            }
        }
        d.theta = Some(-rl.angle());
        // (27): the sensor's height over the rear plane is the line's distance.
        d.z_r = Some(-rl.offset());
        // The front line must be parallel to the rear one: a short or grazing segment
        // with a different slope would extrapolate to a wrong gap.
        let front = front.filter(|(fl, _)| (fl.angle() - rl.angle()).abs() < 3f64.to_radians());
        if let Some((fl, fz)) = front {
            d.front = true;
            // Gap = distance of the front line's centroid from the rear line (the true
            // height), expressed along z_s as the EKF's h(x) expects.
            let (nx, nz) = rl.normal();
            let gap = nx * fl.cx + nz * fl.cz - rl.offset();
            d.h_s = Some(gap / (-rl.angle()).cos());
            // Pitch from both lines, weighted by their points.
            let (wr, wf) = (rl.count as f64, fl.count as f64);
            d.theta = Some((-rl.angle() * wr - fl.angle() * wf) / (wr + wf));
            let (e0, e1) = fl.ends();
            let (n0, n1) = (c * e0[0] - s * e0[1], c * e1[0] - s * e1[1]);
            let (near, near_pt) = if n0 <= n1 { (n0, e0) } else { (n1, e1) };
            // The near end is the edge only if the field of view did not cut it off
            // and the beams just under it fall past an edge, onto the face or the rear
            // plane (close-range noise also ends a plane line, with no drop after it).
            let bearing = near_pt[1].atan2(near_pt[0]);
            let lo = scan.angle_min_rad + 3f64.to_radians();
            let hi = scan.angle(scan.ranges_m.len().saturating_sub(1)) - 3f64.to_radians();
            let drop_below = fz - (4.0 * fl.rms).max(p.min_step).min(0.5 * (fz - rz));
            let window = bearing - p.edge_drop_window..bearing;
            let dropped = scan
                .ranges_m
                .iter()
                .enumerate()
                .filter(|&(i, r)| r.is_finite() && window.contains(&scan.angle(i)))
                .filter(|&(i, r)| {
                    let a = scan.angle(i);
                    s * r * a.cos() + c * r * a.sin() < drop_below
                })
                .count();
            if bearing > lo && bearing < hi && dropped >= 5 {
                d.x_s_rel = Some(near);
            }
        }
        if let Some((_, x)) = face {
            d.face = true;
            d.x_s_rel = Some(x);
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::sensors::{simulate_scan, LrfParams, LrfPose};
    use crate::world::World;

    #[test]
    fn detects_planes_face_and_height_from_a_raised_head() {
        let w = World::single_step(1.0, 0.1).unwrap();
        let lp = LrfParams::urg_04lx();
        let mut rng = Rng::new(5);
        let mut scan = Scan::with_capacity(lp.beams);
        let mut est = StepEstimator::new(DetectorParams::experiment(), 0.176);
        let pitch = -0.02;
        for _ in 0..15 {
            simulate_scan(&w, LrfPose { x: 0.8, z: 0.17, pitch }, &lp, &mut rng, &mut scan);
            let d = est.process(&scan, 0.8, 0.0);
            assert!(d.both_planes() && d.face, "{d:?}");
            assert!((d.x_s_rel.unwrap() - 0.2).abs() < 0.01, "{d:?}");
            assert!((d.z_r.unwrap() - 0.17).abs() < 0.01, "{d:?}");
        }
        let e = est.estimate().unwrap();
        assert!((e.z_s - 0.1).abs() < e.z_err && (e.z_s - 0.1).abs() < 0.01, "{e:?}");
        assert!((e.x_s - 1.0).abs() < 0.01);
        assert!((est.ekf().x[0] - pitch).abs() < 0.01);
    }

    #[test]
    fn low_head_sees_the_face_but_not_the_height() {
        let w = World::single_step(1.0, 0.1).unwrap();
        let lp = LrfParams::urg_04lx();
        let mut rng = Rng::new(9);
        let mut scan = Scan::with_capacity(lp.beams);
        let mut est = StepEstimator::new(DetectorParams::experiment(), 0.176);
        simulate_scan(&w, LrfPose { x: 0.2, z: 0.03, pitch: 0.0 }, &lp, &mut rng, &mut scan);
        let d = est.process(&scan, 0.2, 0.0);
        assert!(d.face && !d.front && d.rear, "{d:?}");
        assert!((d.x_s_rel.unwrap() - 0.8).abs() < 0.02);
        let e = est.estimate().unwrap();
        assert_eq!(e.z_s, 0.176);
        assert!(e.z_err >= 0.176 - 1e-12, "conservative bound while unobserved: {e:?}");
    }

    #[test]
    fn a_head_passing_over_the_edge_does_not_drag_the_step_along() {
        // Seen from nearly above, the front plane's near end runs ahead of the edge,
        // and range noise under the sensor forms "faces"; the gate widens with
        // travel, so such readings ratcheted x̃_s forward with the head (in the
        // closed loop the head then came down too far out and module 2 swung into
        // the corner). While fixing it, a noise face also placed the step 26 cm
        // short here. Worst over these seeds now: 3.4 cm.
        let w = World::single_step(0.8, 0.1).unwrap();
        let lp = LrfParams::urg_04lx();
        let pitch: f64 = -0.01;
        for seed in 0..400 {
            let mut rng = Rng::new(seed);
            let mut scan = Scan::with_capacity(lp.beams);
            let mut est = StepEstimator::new(DetectorParams::experiment(), 0.176);
            let mut head_x = 0.5;
            while head_x < 1.1 {
                let z = 0.134;
                simulate_scan(&w, LrfPose { x: head_x - 0.03 * pitch.sin(), z: z + 0.03 * pitch.cos(), pitch }, &lp, &mut rng, &mut scan);
                est.process(&scan, head_x, 0.0);
                if let Some(e) = est.estimate() {
                    assert!((e.x_s - 0.8).abs() <= 0.04, "seed {seed}, head at {head_x}: x̃_s = {}", e.x_s);
                }
                head_x += 0.012;
            }
            assert!(est.found(), "seed {seed}: the step was never placed");
        }
    }

    #[test]
    fn flat_ground_shows_no_step() {
        let w = World::single_step(50.0, 0.1).unwrap();
        let lp = LrfParams::urg_04lx();
        let mut rng = Rng::new(2);
        let mut scan = Scan::with_capacity(lp.beams);
        let mut est = StepEstimator::new(DetectorParams::experiment(), 0.176);
        simulate_scan(&w, LrfPose { x: 0.0, z: 0.1, pitch: 0.0 }, &lp, &mut rng, &mut scan);
        let d = est.process(&scan, 0.0, 0.0);
        assert!(d.rear && !d.step_found(), "{d:?}");
        assert!(est.estimate().is_none());
    }
}
