//! The step-height EKF (28)(29): state `[θ, z_s]`, `A = I`, `B = 1` on θ,
//! observation `[θ, h̃_s]` with `h(x) = [θ, z_s / cos θ]`.
//!
//! `h̃_s` is the gap between the two plane lines measured along the sensor's z_s axis,
//! which is `z_s / cos θ` for a sensor pitched by θ; so (27) is `z̃_s = h̃_s cos θ` (the
//! converted text prints `/`, which would be the inverse relation).

/// Filter settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfParams {
    /// Process noise variances of θ and z_s per update.
    pub q: [f64; 2],
    /// Measurement noise variances of θ and h̃_s.
    pub r: [f64; 2],
    /// Initial standard deviations of θ and z_s.
    pub sigma0: [f64; 2],
}

impl EkfParams {
    /// Defaults for the URG-04LX on the paper's robot, the height starting at `l`.
    pub fn for_module_length(l: f64) -> Self {
        EkfParams { q: [1e-6, 1e-8], r: [0.01f64.powi(2), 0.006f64.powi(2)], sigma0: [0.05, l / 3.0] }
    }
}

/// The filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightEkf {
    /// State `[θ, z_s]`.
    pub x: [f64; 2],
    /// Covariance.
    pub p: [[f64; 2]; 2],
    /// Settings.
    pub params: EkfParams,
    /// Updates so far.
    pub updates: u32,
    /// Measurements rejected by the innovation gate.
    pub rejected: u32,
}

impl HeightEkf {
    /// Starts at θ = `theta0` and the admissible maximum height `l`.
    pub fn new(params: EkfParams, theta0: f64, l: f64) -> Self {
        let s = params.sigma0;
        HeightEkf { x: [theta0, l], p: [[s[0] * s[0], 0.0], [0.0, s[1] * s[1]]], params, updates: 0, rejected: 0 }
    }

    /// Prediction with the change of head pitch `dtheta` from the internal model.
    pub fn predict(&mut self, dtheta: f64) {
        self.x[0] += dtheta;
        self.p[0][0] += self.params.q[0];
        self.p[1][1] += self.params.q[1];
    }

    /// Update with measured pitch `theta` and line gap `h_s`. Returns false (and leaves
    /// the state) if the numbers are unusable.
    pub fn update(&mut self, theta: f64, h_s: f64) -> bool {
        self.update_with(theta, h_s, self.params.r)
    }

    /// Update with explicit measurement variances.
    pub fn update_with(&mut self, theta: f64, h_s: f64, r: [f64; 2]) -> bool {
        if !(theta.is_finite() && h_s.is_finite()) || theta.abs() > 1.2 {
            return false;
        }
        let (th, z) = (self.x[0], self.x[1]);
        let c = th.cos();
        let pred = [th, z / c];
        // Jacobian of h.
        let hm = [[1.0, 0.0], [z * th.sin() / (c * c), 1.0 / c]];
        let p = self.p;
        // S = H P Hᵀ + R
        let hp = mat_mul(hm, p);
        let mut s = mat_mul(hp, transpose(hm));
        s[0][0] += r[0];
        s[1][1] += r[1];
        let Some(si) = inverse(s) else { return false };
        // Innovation gate (χ², 2 dof, 99.9 %): a measurement this far off is a wrong
        // line pairing, not noise. Once the filter has data it is rejected.
        let e = [theta - pred[0], h_s - pred[1]];
        let d2 = e[0] * (si[0][0] * e[0] + si[0][1] * e[1]) + e[1] * (si[1][0] * e[0] + si[1][1] * e[1]);
        if self.updates > 0 && d2 > 13.8 {
            self.rejected += 1;
            return false;
        }
        // K = P Hᵀ S⁻¹
        let k = mat_mul(mat_mul(p, transpose(hm)), si);
        self.x[0] += k[0][0] * e[0] + k[0][1] * e[1];
        self.x[1] += k[1][0] * e[0] + k[1][1] * e[1];
        // Joseph form keeps P symmetric and positive.
        let kh = mat_mul(k, hm);
        let ikh = [[1.0 - kh[0][0], -kh[0][1]], [-kh[1][0], 1.0 - kh[1][1]]];
        let kr = mat_mul(mat_mul(k, [[r[0], 0.0], [0.0, r[1]]]), transpose(k));
        let a = mat_mul(mat_mul(ikh, p), transpose(ikh));
        self.p = [[a[0][0] + kr[0][0], a[0][1] + kr[0][1]], [a[1][0] + kr[1][0], a[1][1] + kr[1][1]]];
        self.updates += 1;
        true
    }

    /// Height estimate `z̃_s`.
    pub fn height(&self) -> f64 {
        self.x[1]
    }

    /// Standard deviation of the height.
    pub fn height_sigma(&self) -> f64 {
        self.p[1][1].max(0.0).sqrt()
    }
}

type M2 = [[f64; 2]; 2];

fn mat_mul(a: M2, b: M2) -> M2 {
    [
        [a[0][0] * b[0][0] + a[0][1] * b[1][0], a[0][0] * b[0][1] + a[0][1] * b[1][1]],
        [a[1][0] * b[0][0] + a[1][1] * b[1][0], a[1][0] * b[0][1] + a[1][1] * b[1][1]],
    ]
}

fn transpose(a: M2) -> M2 {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

fn inverse(a: M2) -> Option<M2> {
    let d = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    if !(d.abs() > 1e-300) || !d.is_finite() {
        return None;
    }
    Some([[a[1][1] / d, -a[0][1] / d], [-a[1][0] / d, a[0][0] / d]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn converges_from_the_maximum_to_the_true_height() {
        let l = 0.176;
        let mut f = HeightEkf::new(EkfParams::for_module_length(l), 0.0, l);
        assert_eq!(f.height(), l);
        let mut rng = Rng::new(11);
        let (theta, h) = (-0.03, 0.1);
        for _ in 0..10 {
            f.predict(0.0);
            let y_t = theta + 0.01 * rng.normal();
            let y_h = h / theta.cos() + 0.006 * rng.normal();
            assert!(f.update(y_t, y_h));
        }
        assert!((f.height() - h).abs() < 0.01, "height {}", f.height());
        assert!(f.height_sigma() < 0.003);
        assert!((f.x[0] - theta).abs() < 0.01);
    }

    #[test]
    fn gate_rejects_an_outlier_after_convergence() {
        let mut f = HeightEkf::new(EkfParams::for_module_length(0.176), 0.0, 0.176);
        for _ in 0..5 {
            assert!(f.update(0.0, 0.1));
        }
        assert!(!f.update(0.0, 0.0));
        assert_eq!(f.rejected, 1);
        assert!((f.height() - 0.1).abs() < 1e-3);
    }

    #[test]
    fn rejects_bad_measurements() {
        let mut f = HeightEkf::new(EkfParams::for_module_length(0.176), 0.0, 0.176);
        assert!(!f.update(f64::NAN, 0.1));
        assert!(!f.update(2.0, 0.1));
        assert_eq!(f.updates, 0);
        assert_eq!(f.height(), 0.176);
    }
}
