//! The 2-D (side-view) kinematic snake: n wheeled modules in a chain, one yaw joint
//! per module (at the wheel axle) and a pitch joint between neighbours.
//!
//! The side view keeps the pitch chain exactly; the lateral (yaw) wave only propels the
//! robot and is recorded, not drawn (see the crate docs). Module `k` (1 = head) runs from
//! joint `J[k-1]` (its front end) to `J[k]` (its rear end); its wheel sits `l_f0` behind
//! its front end. Heights are those of the body's centre line, so a module "on" a plane
//! has its centre line at the plane's height.
//!
//! A body configuration is a mode σ plus a few continuous parameters:
//!
//! * [`Mode::Raised`]: every wheel from module 4 back on the rear plane, modules 2 and 3
//!   are the connecting part (pitched up by `a3`, `a2`), the head module level on top.
//!   With `a2 = a3 = 0` this is the flat robot.
//! * [`Mode::Landed`]: the head lies on the front plane; modules 2 and 3 bridge down to
//!   the rear plane. As the robot advances the bridge morphs so that module 3 flattens
//!   and module 2 alone spans the height, reaching the corner exactly when joint 1 does.
//! * [`Mode::OverCorner`]: module `j` slides over the step's corner with a fraction `f` of
//!   it in front of the corner, tipping from the climbing angle `asin(Δh/l)` (f = 0) to
//!   level (f = 1); the module ahead of it reaches down to the front plane, the one behind
//!   it down to the rear plane. At f = 1 module `j+1` takes over at f = 0, which is the
//!   same shape: the connecting part shifts backwards along the body, one module at a
//!   time, while no point of the body goes below the corner.
//! * [`Mode::Up`]: every module on the front plane.

use crate::SnakeError;

/// Geometry and limits of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotParams {
    /// Number of wheeled modules `n` (joints: `n` yaw + `n - 1` pitch).
    pub modules: usize,
    /// Front end of a module to its yaw axis / wheel axle, m.
    pub l_f0: f64,
    /// Rear end of a module to its yaw axis, m.
    pub l_b0: f64,
    /// Largest pitch angle of a connecting module, rad.
    pub max_pitch: f64,
    /// Largest pitch rate, rad/s (servo limit).
    pub max_pitch_rate: f64,
    /// Largest propulsion speed along the body, m/s.
    pub max_speed: f64,
    /// Amplitude of the lateral (yaw) reference wave, rad: keeps the shape off the
    /// straight-line singularity.
    pub wave_amplitude: f64,
    /// Wavelength of the lateral wave along the body, m.
    pub wave_length: f64,
    /// Height of the LRF's optical centre above the head's centre line, m.
    pub lrf_height: f64,
}

impl RobotParams {
    /// The paper's robot: 8 modules, 15 joints, `l_f0 = l_b0 = 0.088 m`.
    pub fn paper() -> Self {
        RobotParams {
            modules: 8,
            l_f0: 0.088,
            l_b0: 0.088,
            max_pitch: 75f64.to_radians(),
            max_pitch_rate: 1.0,
            max_speed: 0.12,
            wave_amplitude: 0.35,
            wave_length: 1.0,
            lrf_height: 0.03,
        }
    }

    /// Module length `l = l_f0 + l_b0`.
    pub fn module_length(&self) -> f64 {
        self.l_f0 + self.l_b0
    }

    /// Number of joints (yaw + pitch).
    pub fn joint_count(&self) -> usize {
        2 * self.modules - 1
    }

    /// Body length, m.
    pub fn body_length(&self) -> f64 {
        self.modules as f64 * self.module_length()
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<(), SnakeError> {
        let bad = |what: &str| Err(SnakeError::InvalidParams(what.to_string()));
        if self.modules < 4 {
            return bad("the robot needs at least 4 modules (head, two connecting, one on the ground)");
        }
        for (name, v) in [
            ("l_f0", self.l_f0),
            ("l_b0", self.l_b0),
            ("max_pitch", self.max_pitch),
            ("max_pitch_rate", self.max_pitch_rate),
            ("max_speed", self.max_speed),
            ("wave_length", self.wave_length),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(&format!("{name} must be positive and finite"));
            }
        }
        if !(self.max_pitch < core::f64::consts::FRAC_PI_2) {
            return bad("max_pitch must be below 90°");
        }
        if !(self.wave_amplitude.is_finite() && self.wave_amplitude >= 0.0 && self.lrf_height.is_finite()) {
            return bad("wave_amplitude and lrf_height must be finite, amplitude ≥ 0");
        }
        Ok(())
    }
}

/// The mode σ: which wheels touch which plane and where the connecting part is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Head raised (or flat) over the rear plane by modules 2 and 3.
    Raised,
    /// Head on the front plane, modules 2–3 bridging down to the rear plane.
    Landed,
    /// Module `j` over the corner, fraction `f` of it in front.
    OverCorner { j: usize, f: f64 },
    /// Whole body on the front plane.
    Up,
}

impl Mode {
    /// A small integer naming the mode, for logs.
    pub fn number(&self) -> u32 {
        match *self {
            Mode::Raised => 0,
            Mode::Landed => 1,
            Mode::OverCorner { j, .. } => 1 + j as u32,
            Mode::Up => 100,
        }
    }
}

/// A body configuration in the side view.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Mode σ.
    pub mode: Mode,
    /// Height of the plane the rear part stands on, m.
    pub z_rear: f64,
    /// Height of the front plane, m (= `z_rear` before a step is involved).
    pub z_front: f64,
    /// `Raised`: x of joint 3 (front end of the rear part). `Landed`/`Up`: x of the head
    /// tip. `OverCorner`: x of the corner.
    pub x_anchor: f64,
    /// Pitch of module 2 (up positive), rad.
    pub a2: f64,
    /// Pitch of module 3, rad.
    pub a3: f64,
    /// `Landed`: pitch of module 3 at landing and x of joint 1 at landing.
    landing: (f64, f64),
    /// `Landed`: x of the corner the bridge morphs towards.
    corner_x: f64,
}

impl Body {
    /// The robot lying flat on the plane `z`, head tip at `x_head`.
    pub fn flat(p: &RobotParams, x_head: f64, z: f64) -> Self {
        let l = p.module_length();
        Body {
            mode: Mode::Raised,
            z_rear: z,
            z_front: z,
            x_anchor: x_head - 3.0 * l,
            a2: 0.0,
            a3: 0.0,
            landing: (0.0, 0.0),
            corner_x: 0.0,
        }
    }

    /// Fills `out` (length `n + 1`) with the joints `J[0]` (head tip) .. `J[n]` (tail).
    pub fn joints(&self, p: &RobotParams, out: &mut [[f64; 2]]) {
        let n = p.modules;
        let l = p.module_length();
        if out.len() < n + 1 {
            return;
        }
        match self.mode {
            Mode::Raised | Mode::Landed => {
                let j3 = match self.mode {
                    Mode::Raised => [self.x_anchor, self.z_rear],
                    _ => {
                        let x3 = self.x_anchor - l - l * self.a2.cos() - l * self.a3.cos();
                        [x3, self.z_rear]
                    }
                };
                out[3] = j3;
                out[2] = [j3[0] + l * self.a3.cos(), j3[1] + l * self.a3.sin()];
                out[1] = [out[2][0] + l * self.a2.cos(), out[2][1] + l * self.a2.sin()];
                out[0] = [out[1][0] + l, out[1][1]];
                for k in 4..=n {
                    out[k] = [out[k - 1][0] - l, self.z_rear];
                }
            }
            Mode::OverCorner { j, f } => {
                let dh = self.z_front - self.z_rear;
                let g = ((dh / l) * (1.0 - f)).clamp(-1.0, 1.0).asin();
                let c = [self.x_anchor, self.z_front];
                let j = j.clamp(1, n);
                out[j - 1] = [c[0] + f * l * g.cos(), c[1] + f * l * g.sin()];
                out[j] = [c[0] - (1.0 - f) * l * g.cos(), c[1] - (1.0 - f) * l * g.sin()];
                if j >= 2 {
                    let dz = out[j - 1][1] - self.z_front;
                    let dx = (l * l - dz * dz).max(0.0).sqrt();
                    out[j - 2] = [out[j - 1][0] + dx, self.z_front];
                    for k in (0..j.saturating_sub(2)).rev() {
                        out[k] = [out[k + 1][0] + l, self.z_front];
                    }
                }
                if j < n {
                    let dz = out[j][1] - self.z_rear;
                    let dx = (l * l - dz * dz).max(0.0).sqrt();
                    out[j + 1] = [out[j][0] - dx, self.z_rear];
                    for k in j + 2..=n {
                        out[k] = [out[k - 1][0] - l, self.z_rear];
                    }
                }
            }
            Mode::Up => {
                for (k, o) in out.iter_mut().take(n + 1).enumerate() {
                    *o = [self.x_anchor - k as f64 * l, self.z_front];
                }
            }
        }
    }

    /// Head tip position.
    pub fn head(&self, p: &RobotParams) -> [f64; 2] {
        let l = p.module_length();
        match self.mode {
            Mode::Raised => [
                self.x_anchor + l * (self.a3.cos() + self.a2.cos() + 1.0),
                self.z_rear + l * (self.a3.sin() + self.a2.sin()),
            ],
            Mode::Landed | Mode::Up => [self.x_anchor, self.z_front],
            Mode::OverCorner { j, f } => [self.x_anchor + corner_reach(self.z_front - self.z_rear, l, j, f), self.z_front],
        }
    }

    /// Whether the head module rests on the front plane.
    pub fn head_landed(&self) -> bool {
        !matches!(self.mode, Mode::Raised)
    }

    /// Whether every module is on the front plane.
    pub fn is_up(&self) -> bool {
        matches!(self.mode, Mode::Up)
    }

    /// Head lands on the plane `z_front` whose edge is at `corner_x`. The connecting part
    /// keeps its shape; the head module drops onto the plane (it is level already).
    pub fn land(&mut self, p: &RobotParams, z_front: f64, corner_x: f64) {
        if !matches!(self.mode, Mode::Raised) {
            return;
        }
        let l = p.module_length();
        let head = self.head(p);
        let dh = z_front - self.z_rear;
        // The bridge at landing: two equal angles spanning the height.
        let a = (dh / (2.0 * l)).clamp(-1.0, 1.0).asin();
        self.mode = Mode::Landed;
        self.z_front = z_front;
        self.x_anchor = head[0];
        self.a2 = a;
        self.a3 = a;
        self.landing = (a, head[0] - l);
        self.corner_x = corner_x;
        self.update_landed(p);
    }

    /// Advances the body by propulsion `v` (m/s along the body) and, in `Raised`, a pitch
    /// rate `w` of the connecting part (rad/s), for `dt` seconds.
    pub fn advance(&mut self, p: &RobotParams, v: f64, w: f64, dt: f64) {
        let l = p.module_length();
        match self.mode {
            Mode::Raised => {
                self.x_anchor += v * dt;
                let a = (self.a2 + w * dt).clamp(0.0, p.max_pitch);
                self.a2 = a;
                self.a3 = a;
            }
            Mode::Landed => {
                self.x_anchor += v * dt;
                self.update_landed(p);
            }
            Mode::OverCorner { mut j, mut f } => {
                let dh = self.z_front - self.z_rear;
                // Integrate f so that the head moves at v; a few sub-steps keep it exact.
                let mut rest = v * dt;
                let mut guard = 0;
                while rest > 1e-12 && guard < 64 {
                    guard += 1;
                    let d = corner_reach_rate(dh, l, f).max(1e-3);
                    let df = rest / d;
                    if f + df < 1.0 {
                        f += df;
                        rest = 0.0;
                    } else {
                        rest -= (1.0 - f) * d;
                        f = 0.0;
                        j += 1;
                        if j > p.modules {
                            let head = self.x_anchor + corner_reach(dh, l, p.modules, 1.0);
                            self.mode = Mode::Up;
                            self.x_anchor = head + rest;
                            return;
                        }
                    }
                }
                self.mode = Mode::OverCorner { j, f };
            }
            Mode::Up => self.x_anchor += v * dt,
        }
    }

    /// Morph of the landed bridge towards the single-module span at the corner.
    fn update_landed(&mut self, p: &RobotParams) {
        let l = p.module_length();
        let dh = self.z_front - self.z_rear;
        let (a3_land, x1_land) = self.landing;
        let x1 = self.x_anchor - l;
        let span = self.corner_x - x1_land;
        let prog = if span > 1e-9 { ((x1 - x1_land) / span).clamp(0.0, 1.0) } else { 1.0 };
        if prog >= 1.0 || x1 >= self.corner_x {
            // Joint 1 is at the corner: module 2 is the first to go over it.
            self.mode = Mode::OverCorner { j: 2, f: 0.0 };
            self.x_anchor = self.corner_x;
            self.a3 = 0.0;
            self.a2 = (dh / l).clamp(-1.0, 1.0).asin();
            return;
        }
        self.a3 = a3_land * (1.0 - prog);
        self.a2 = (dh / l - self.a3.sin()).clamp(-1.0, 1.0).asin();
    }
}

/// Head tip x relative to the corner while module `j` is over it at fraction `f`.
fn corner_reach(dh: f64, l: f64, j: usize, f: f64) -> f64 {
    let g = ((dh / l) * (1.0 - f)).clamp(-1.0, 1.0).asin();
    let dz = f * l * g.sin();
    let ahead = if j >= 2 { (l * l - dz * dz).max(0.0).sqrt() + (j as f64 - 2.0) * l } else { 0.0 };
    f * l * g.cos() + ahead
}

/// d(head x)/df over the corner (the same for every j).
fn corner_reach_rate(dh: f64, l: f64, f: f64) -> f64 {
    let e = 1e-6;
    let (a, b) = ((f - e).max(0.0), (f + e).min(1.0));
    (corner_reach(dh, l, 2, b) - corner_reach(dh, l, 2, a)) / (b - a)
}

/// Angle of module `k` (1-based) from its rear to its front end.
pub fn module_pitch(joints: &[[f64; 2]], k: usize) -> f64 {
    match (k.checked_sub(1).and_then(|i| joints.get(i)), joints.get(k)) {
        (Some(a), Some(b)) => (a[1] - b[1]).atan2(a[0] - b[0]),
        _ => 0.0,
    }
}

/// Pitch joint angles ψ_k (k = 1..n-1): relative pitch of module k to module k+1.
pub fn pitch_angles(joints: &[[f64; 2]], out: &mut [f64]) {
    for (k, o) in out.iter_mut().enumerate() {
        *o = module_pitch(joints, k + 1) - module_pitch(joints, k + 2);
    }
}

/// Wheel position of module `k` (1-based).
pub fn wheel(p: &RobotParams, joints: &[[f64; 2]], k: usize) -> [f64; 2] {
    let (Some(&a), Some(&b)) = (k.checked_sub(1).and_then(|i| joints.get(i)), joints.get(k)) else {
        return [f64::NAN, f64::NAN];
    };
    let t = p.l_f0 / p.module_length();
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn links_have_length(p: &RobotParams, j: &[[f64; 2]]) {
        let l = p.module_length();
        for w in j.windows(2) {
            let d = ((w[0][0] - w[1][0]).powi(2) + (w[0][1] - w[1][1]).powi(2)).sqrt();
            assert!((d - l).abs() < 1e-9, "link length {d} ≠ {l}");
        }
    }

    #[test]
    fn raised_head_height_follows_pitch() {
        let p = RobotParams::paper();
        let mut b = Body::flat(&p, 0.0, 0.0);
        let mut j = vec![[0.0; 2]; p.modules + 1];
        b.joints(&p, &mut j);
        assert!((j[0][0]).abs() < 1e-12 && j.iter().all(|q| q[1] == 0.0));
        links_have_length(&p, &j);
        b.advance(&p, 0.0, 0.5, 1.0);
        b.joints(&p, &mut j);
        links_have_length(&p, &j);
        let l = p.module_length();
        assert!((b.head(&p)[1] - 2.0 * l * 0.5f64.sin()).abs() < 1e-12);
        assert_eq!(b.head(&p), j[0]);
        let mut psi = vec![0.0; p.modules - 1];
        pitch_angles(&j, &mut psi);
        assert!((psi[0] + 0.5).abs() < 1e-12 && psi[1].abs() < 1e-12 && (psi[2] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn body_goes_over_a_corner_continuously_without_entering_the_step() {
        let p = RobotParams::paper();
        let l = p.module_length();
        let (xs, h) = (1.0, 0.1);
        let world = crate::world::World::single_step(xs, h).unwrap();
        // Head raised to just above h, head tip over the front plane, joint 1 before the edge.
        let a = ((h + 0.001) / (2.0 * l)).asin();
        let mut b = Body::flat(&p, 0.0, 0.0);
        b.a2 = a;
        b.a3 = a;
        b.x_anchor = xs + 0.05 - l * (2.0 * a.cos() + 1.0);
        b.land(&p, h, xs);
        let mut j = vec![[0.0; 2]; p.modules + 1];
        let mut prev = vec![[0.0; 2]; p.modules + 1];
        b.joints(&p, &mut prev);
        let mut steps = 0;
        while !b.is_up() && steps < 100_000 {
            b.advance(&p, 0.04, 0.0, 0.01);
            b.joints(&p, &mut j);
            links_have_length(&p, &j);
            for (q, r) in j.iter().zip(&prev) {
                let jump = ((q[0] - r[0]).powi(2) + (q[1] - r[1]).powi(2)).sqrt();
                assert!(jump < 0.01, "joint jumped {jump} m in mode {:?}", b.mode);
            }
            for w in j.windows(2) {
                for s in 0..=20 {
                    let t = s as f64 / 20.0;
                    let (x, z) = (w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1]));
                    assert!(world.penetration(x, z) < 1e-9, "({x}, {z}) inside the step in {:?}", b.mode);
                }
            }
            prev.copy_from_slice(&j);
            steps += 1;
        }
        assert!(b.is_up(), "body never got up");
        assert!(j.iter().all(|q| (q[1] - h).abs() < 1e-9 && q[0] >= xs - 1e-9));
    }
}
