//! Simulated sensors: the URG-04LX laser range finder on the head, contact sensors on
//! the head and every wheel, and the odometry of the internal model.

use crate::model::{wheel, RobotParams};
use crate::rng::Rng;
use crate::world::World;

/// One LRF scan in the sensor's scan plane (x_s ahead, z_s up).
///
/// `ranges_m[i]` is the range at bearing `angle_min_rad + i * angle_step_rad`, bearings
/// positive towards +z_s; NaN means no return (out of range, too close, or dropped).
/// The robot crate's URG-04LX driver fills the same type from a real scan.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// Ranges, m; NaN for no return.
    pub ranges_m: Vec<f64>,
    /// Bearing of the first value, rad.
    pub angle_min_rad: f64,
    /// Bearing step between values, rad.
    pub angle_step_rad: f64,
}

impl Scan {
    /// An empty scan with room for `n` values.
    pub fn with_capacity(n: usize) -> Self {
        Scan { ranges_m: Vec::with_capacity(n), angle_min_rad: 0.0, angle_step_rad: 0.0 }
    }

    /// Bearing of value `i`, rad.
    pub fn angle(&self, i: usize) -> f64 {
        self.angle_min_rad + i as f64 * self.angle_step_rad
    }
}

/// LRF model parameters (URG-04LX by default).
#[derive(Debug, Clone, PartialEq)]
pub struct LrfParams {
    /// Number of beams.
    pub beams: usize,
    /// First bearing, rad.
    pub angle_min_rad: f64,
    /// Bearing step, rad.
    pub angle_step_rad: f64,
    /// Shortest valid range, m.
    pub min_range_m: f64,
    /// Longest valid range, m.
    pub max_range_m: f64,
    /// Noise standard deviation up to 1 m, m (±10 mm at 2σ).
    pub sigma_near_m: f64,
    /// Relative noise beyond 1 m (1 % at 2σ).
    pub sigma_rel_far: f64,
    /// Range below which the error grows (as `(close_range / r)²`), m.
    pub close_range_m: f64,
    /// Probability that a beam returns nothing.
    pub dropout: f64,
}

impl LrfParams {
    /// Hokuyo URG-04LX: steps 44..=725 of 1024 per turn (0.3515625°, "0.36°"), 240°,
    /// 20 mm to 4 m, ±10 mm to 1 m and 1 % beyond.
    pub fn urg_04lx() -> Self {
        let step = core::f64::consts::TAU / 1024.0;
        LrfParams {
            beams: 682,
            angle_min_rad: (44.0 - 384.0) * step,
            angle_step_rad: step,
            min_range_m: 0.02,
            max_range_m: 4.0,
            sigma_near_m: 0.005,
            sigma_rel_far: 0.005,
            close_range_m: 0.08,
            dropout: 0.01,
        }
    }

    /// Noise standard deviation at range `r`.
    pub fn sigma(&self, r: f64) -> f64 {
        let base = if r <= 1.0 { self.sigma_near_m } else { self.sigma_rel_far * r };
        let close = if r < self.close_range_m { (self.close_range_m / r.max(1e-3)).powi(2) } else { 1.0 };
        base * close
    }
}

/// Where the LRF is and how it is tilted, in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LrfPose {
    /// Optical centre, m.
    pub x: f64,
    /// Optical centre, m.
    pub z: f64,
    /// Pitch of the scan frame against the world (nose up positive), rad.
    pub pitch: f64,
}

/// Fills `scan` with a simulated scan of `world` from `pose`.
pub fn simulate_scan(world: &World, pose: LrfPose, p: &LrfParams, rng: &mut Rng, scan: &mut Scan) {
    scan.angle_min_rad = p.angle_min_rad;
    scan.angle_step_rad = p.angle_step_rad;
    scan.ranges_m.clear();
    for i in 0..p.beams {
        let a = p.angle_min_rad + i as f64 * p.angle_step_rad;
        let r = match world.raycast(pose.x, pose.z, a + pose.pitch, p.max_range_m) {
            Some(t) if rng.uniform() >= p.dropout => {
                let m = t + p.sigma(t) * rng.normal();
                if m >= p.min_range_m && m <= p.max_range_m {
                    m
                } else {
                    f64::NAN
                }
            }
            _ => f64::NAN,
        };
        scan.ranges_m.push(r);
    }
}

/// Contact of the head and of every wheel with the surface below it.
#[derive(Debug, Clone, PartialEq)]
pub struct Contacts {
    /// Head module touches a surface.
    pub head: bool,
    /// Wheel `k` (0 = head module's wheel) touches a surface.
    pub wheels: Vec<bool>,
}

/// Gap below which a contact sensor reports contact, m.
pub const CONTACT_GAP: f64 = 0.002;

impl Contacts {
    /// All open, for `n` modules.
    pub fn new(n: usize) -> Self {
        Contacts { head: false, wheels: vec![false; n] }
    }

    /// Reads the contacts of a body given by its joints.
    pub fn read(&mut self, world: &World, p: &RobotParams, joints: &[[f64; 2]]) {
        self.head = joints.first().is_some_and(|tip| tip[1] - world.height(tip[0]) < CONTACT_GAP);
        for (k, w) in self.wheels.iter_mut().enumerate() {
            let q = wheel(p, joints, k + 1);
            *w = q[1] - world.height(q[0]) < CONTACT_GAP;
        }
    }

    /// Number of wheels in contact.
    pub fn wheels_down(&self) -> usize {
        self.wheels.iter().filter(|&&w| w).count()
    }
}

/// Odometry: the internal model's head position, integrated from the commanded
/// velocities (the wheels are passive, so nothing measures the true travel).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Odometry {
    /// Believed head x, m.
    pub x: f64,
    /// Believed head z, m (from the joint angles, so it does not drift).
    pub z: f64,
    /// Believed travel along the body, m.
    pub travelled: f64,
}

impl Odometry {
    /// Integrates one sample of commanded head velocity.
    pub fn integrate(&mut self, vx: f64, z: f64, dt: f64) {
        self.x += vx * dt;
        self.travelled += vx.abs() * dt;
        self.z = z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urg_field_and_noise() {
        let p = LrfParams::urg_04lx();
        let fov = (p.beams - 1) as f64 * p.angle_step_rad;
        assert!((fov.to_degrees() - 239.4140625).abs() < 1e-9);
        assert!((p.sigma(0.5) - 0.005).abs() < 1e-12);
        assert!((p.sigma(2.0) - 0.01).abs() < 1e-12);
        assert!(p.sigma(0.03) > 5.0 * p.sigma(0.5));
    }

    #[test]
    fn scan_sees_the_floor_and_the_face() {
        let w = World::single_step(1.0, 0.1).unwrap();
        let mut p = LrfParams::urg_04lx();
        p.sigma_near_m = 0.0;
        p.sigma_rel_far = 0.0;
        p.dropout = 0.0;
        let mut rng = Rng::new(1);
        let mut s = Scan::with_capacity(p.beams);
        simulate_scan(&w, LrfPose { x: 0.0, z: 0.05, pitch: 0.0 }, &p, &mut rng, &mut s);
        assert_eq!(s.ranges_m.len(), 682);
        // The beam nearest straight ahead hits the face at 1 m.
        let i = (-p.angle_min_rad / p.angle_step_rad).round() as usize;
        assert!((s.ranges_m[i] - 1.0).abs() < 1e-9);
        // Upward beams see nothing.
        assert!(s.ranges_m[p.beams - 1].is_nan());
    }
}
