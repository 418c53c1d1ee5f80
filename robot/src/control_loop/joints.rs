//! The snake crate's joint vectors (φ_1..φ_n, ψ_1..ψ_{n−1}) ↔ the wire order of
//! PROTOCOL.md §2 (φ1 ψ1 φ2 ψ2 … φ8), and head height from measured pitch angles.

use crate::module_protocol::{MODULE_COUNT, JOINT_COUNT};

/// Yaw joints.
pub const YAW: usize = MODULE_COUNT;
/// Pitch joints.
pub const PITCH: usize = MODULE_COUNT - 1;

/// Interleaves φ and ψ into wire order.
pub fn to_wire(phi: &[f64; YAW], psi: &[f64; PITCH]) -> [f64; JOINT_COUNT] {
    let mut w = [0.0; JOINT_COUNT];
    for (i, slot) in w.iter_mut().enumerate() {
        *slot = if i % 2 == 0 { phi.get(i / 2) } else { psi.get(i / 2) }.copied().unwrap_or(0.0);
    }
    w
}

/// Splits wire order into φ and ψ.
pub fn from_wire(w: &[f64; JOINT_COUNT]) -> ([f64; YAW], [f64; PITCH]) {
    let mut phi = [0.0; YAW];
    let mut psi = [0.0; PITCH];
    for (i, &v) in w.iter().enumerate() {
        let slot = if i % 2 == 0 { phi.get_mut(i / 2) } else { psi.get_mut(i / 2) };
        if let Some(s) = slot {
            *s = v;
        }
    }
    (phi, psi)
}

/// Head tip height above the plane the tail stands on, from the pitch angles
/// (ψ_k = pitch of module k − pitch of module k+1, tail level): Σ l sin(pitch_k).
pub fn head_height(psi: &[f64; PITCH], module_length: f64) -> f64 {
    let mut pitch = 0.0;
    let mut z = 0.0;
    // From the tail forwards: the tail module is level.
    for &p in psi.iter().rev() {
        pitch += p;
        z += module_length * pitch.sin();
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use snake::model::{pitch_angles, Body, RobotParams};

    #[test]
    fn wire_round_trip_and_height() {
        let phi = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let psi = [-1.0, -2.0, -3.0, -4.0, -5.0, -6.0, -7.0];
        let w = to_wire(&phi, &psi);
        assert_eq!(w[0], 1.0);
        assert_eq!(w[1], -1.0);
        assert_eq!(w[14], 8.0);
        assert_eq!(from_wire(&w), (phi, psi));

        let p = RobotParams::paper();
        let mut b = Body::flat(&p, 0.0, 0.0);
        b.advance(&p, 0.0, 0.4, 1.0);
        let mut j = vec![[0.0; 2]; 9];
        b.joints(&p, &mut j);
        let mut psi = [0.0; PITCH];
        pitch_angles(&j, &mut psi);
        let z = head_height(&psi, p.module_length());
        assert!((z - b.head(&p)[1]).abs() < 1e-12, "{z} vs {:?}", b.head(&p));
    }
}
