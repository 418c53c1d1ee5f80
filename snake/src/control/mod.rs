//! The tracking controller (30)(31) of Appendix B, on the side-view model.
//!
//! The controlled variables are the head position `(x_h, z_h)`. Before landing the
//! head height is set through the pitch `α` of the connecting part (modules 2 and 3):
//! `ż_h = 2 l cos α · α̇` and `ẋ_h = v − 2 l sin α · α̇`, so `Ã ẇ = B̃ u` with
//! `u = [v, α̇]` (propulsion along the body and pitch rate), and (31) gives
//! `u = B̃⁻¹ Ã (ẇ_d − K (w − w_d))`. After landing the head is on the front plane and
//! only `v` remains; the connecting part is shifted backwards by the model (see
//! [`crate::model`]). Inputs are clipped to the servo limits.
//!
//! The lateral wave: a sinusoidal reference on φ_3 before landing (the head's yaw held
//! so that the LRF keeps facing the step, Assumption 9) and on the head's yaw θ_h after
//! landing; the other yaw joints carry the same wave delayed along the body. Its phase
//! advances with the distance travelled, as in a serpenoid gait.

use crate::model::RobotParams;

/// Reference of the head at one instant: position and velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// m
    pub x: f64,
    /// m
    pub z: f64,
    /// m/s
    pub vx: f64,
    /// m/s
    pub vz: f64,
}

/// Gains `K_σ` of (31) on x and z, 1/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// On x.
    pub kx: f64,
    /// On z.
    pub kz: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Gains { kx: 2.0, kz: 4.0 }
    }
}

/// Joint-level command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Propulsion along the body, m/s.
    pub v: f64,
    /// Pitch rate of the connecting part, rad/s.
    pub pitch_rate: f64,
    /// The head velocity this command gives in the model, m/s.
    pub head_vx: f64,
    /// The head velocity this command gives in the model, m/s.
    pub head_vz: f64,
}

/// (31) for the current mode: `raised` when the head is off the front plane, `alpha`
/// the connecting part's pitch, `head` the internal model's head position.
pub fn track(p: &RobotParams, g: Gains, raised: bool, alpha: f64, head: [f64; 2], r: Reference) -> Command {
    let l = p.module_length();
    let vx = r.vx - g.kx * (head[0] - r.x);
    if !raised {
        let v = vx.clamp(-p.max_speed, p.max_speed);
        return Command { v, pitch_rate: 0.0, head_vx: v, head_vz: 0.0 };
    }
    let vz = r.vz - g.kz * (head[1] - r.z);
    let c = alpha.cos().max(1e-3);
    let mut w = (vz / (2.0 * l * c)).clamp(-p.max_pitch_rate, p.max_pitch_rate);
    // Joint limits: no pitch rate that drives α past its range.
    if (alpha <= 0.0 && w < 0.0) || (alpha >= p.max_pitch && w > 0.0) {
        w = 0.0;
    }
    let v = (vx + 2.0 * l * alpha.sin() * w).clamp(-p.max_speed, p.max_speed);
    Command { v, pitch_rate: w, head_vx: v - 2.0 * l * alpha.sin() * w, head_vz: 2.0 * l * c * w }
}

/// Yaw joint references φ_1..φ_n (rad) at gait phase `s` (m travelled).
pub fn yaw_reference(p: &RobotParams, s: f64, landed: bool, out: &mut [f64]) {
    let k = core::f64::consts::TAU / p.wave_length;
    let l = p.module_length();
    for (i, o) in out.iter_mut().enumerate() {
        let wave = p.wave_amplitude * (k * (s - i as f64 * l)).sin();
        // Before landing φ_1, φ_2 are held so the head keeps facing the step; the wave
        // starts at φ_3.
        *o = if !landed && i < 2 { 0.0 } else { wave };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Body;

    #[test]
    fn head_converges_to_a_moving_reference() {
        let p = RobotParams::paper();
        let g = Gains::default();
        let mut b = Body::flat(&p, 0.0, 0.0);
        let dt = 0.01;
        let mut t = 0.0;
        for _ in 0..1500 {
            let r = Reference { x: 0.03 * t, z: 0.1 + 0.02 * (0.5 * t).sin(), vx: 0.03, vz: 0.01 * (0.5 * t).cos() };
            let c = track(&p, g, true, b.a2, b.head(&p), r);
            b.advance(&p, c.v, c.pitch_rate, dt);
            t += dt;
        }
        let r = Reference { x: 0.03 * t, z: 0.1 + 0.02 * (0.5 * t).sin(), vx: 0.0, vz: 0.0 };
        let h = b.head(&p);
        assert!((h[0] - r.x).abs() < 2e-3 && (h[1] - r.z).abs() < 2e-3, "head {h:?} ref {r:?}");
    }

    #[test]
    fn limits_are_respected() {
        let p = RobotParams::paper();
        let r = Reference { x: 10.0, z: 5.0, vx: 1.0, vz: 1.0 };
        let c = track(&p, Gains::default(), true, 0.2, [0.0, 0.0], r);
        assert!(c.v.abs() <= p.max_speed + 1e-12 && c.pitch_rate.abs() <= p.max_pitch_rate + 1e-12);
        let c = track(&p, Gains::default(), true, p.max_pitch, [0.0, 0.0], r);
        assert_eq!(c.pitch_rate, 0.0);
    }
}
