//! Matrix exponential (scaling and squaring with a Taylor series) and the exact
//! zero-order-hold discretisation built on it.

/// Dense row-major n×n matrix product `a·b`.
fn matmul(n: usize, a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            if aik == 0.0 {
                continue;
            }
            for j in 0..n {
                c[i * n + j] += aik * b[k * n + j];
            }
        }
    }
    c
}

/// `exp(M)` for a row-major n×n matrix. Scales `M` by `2^-s` until its 1-norm is at
/// most 0.5, sums the Taylor series to machine precision (at most 30 terms; for a
/// nilpotent `M` the series ends by itself, so the result is exact up to rounding),
/// then squares `s` times. Enough for the small, well-scaled models used here.
pub fn expm(n: usize, m: &[f64]) -> Vec<f64> {
    assert_eq!(m.len(), n * n, "expm: matrix size"); // internal use only
    let norm1 = (0..n).map(|j| (0..n).map(|i| m[i * n + j].abs()).sum::<f64>()).fold(0.0, f64::max);
    let mut s = 0u32;
    let mut scale = 1.0;
    while norm1 * scale > 0.5 && s < 60 {
        s += 1;
        scale *= 0.5;
    }
    let a: Vec<f64> = m.iter().map(|v| v * scale).collect();
    let mut result = vec![0.0; n * n];
    for i in 0..n {
        result[i * n + i] = 1.0;
    }
    let mut term = result.clone();
    for k in 1..=30 {
        term = matmul(n, &term, &a);
        let inv_k = 1.0 / k as f64;
        term.iter_mut().for_each(|v| *v *= inv_k);
        let mut largest = 0.0f64;
        for (r, t) in result.iter_mut().zip(&term) {
            *r += t;
            largest = largest.max(t.abs());
        }
        if largest == 0.0 || largest < 1e-18 {
            break;
        }
    }
    for _ in 0..s {
        result = matmul(n, &result, &result);
    }
    result
}

/// Exact discretisation of `ẋ = A_c x + B_c u` with `u` held over `δ`:
/// `exp([[A_c, B_c], [0, 0]]·δ) = [[A_d, B_d], [0, I]]`. `a_c` is nx×nx and `b_c`
/// nx×nu, both row-major; returns `(A_d, B_d)` row-major.
pub fn discretize(nx: usize, nu: usize, a_c: &[f64], b_c: &[f64], delta: f64) -> (Vec<f64>, Vec<f64>) {
    let n = nx + nu;
    let mut m = vec![0.0; n * n];
    for i in 0..nx {
        for j in 0..nx {
            m[i * n + j] = a_c[i * nx + j] * delta;
        }
        for j in 0..nu {
            m[i * n + nx + j] = b_c[i * nu + j] * delta;
        }
    }
    let e = expm(n, &m);
    let mut a_d = vec![0.0; nx * nx];
    let mut b_d = vec![0.0; nx * nu];
    for i in 0..nx {
        for j in 0..nx {
            a_d[i * nx + j] = e[i * n + j];
        }
        for j in 0..nu {
            b_d[i * nu + j] = e[i * n + nx + j];
        }
    }
    (a_d, b_d)
}

/// The head model of NOTES.md: a double integrator per axis, state
/// `[x, z, v_x, v_z]`, input `[u_x, u_z]`.
pub fn double_integrator() -> ([f64; 16], [f64; 8]) {
    #[rustfmt::skip]
    let a = [
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0,
    ];
    #[rustfmt::skip]
    let b = [
        0.0, 0.0,
        0.0, 0.0,
        1.0, 0.0,
        0.0, 1.0,
    ];
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_matches_closed_form() {
        let (a, b) = double_integrator();
        for &d in &[0.01, 0.2, 0.3, 1.2, 7.5] {
            let (ad, bd) = discretize(4, 2, &a, &b, d);
            #[rustfmt::skip]
            let ad_ref = [1.0, 0.0, d, 0.0,  0.0, 1.0, 0.0, d,  0.0, 0.0, 1.0, 0.0,  0.0, 0.0, 0.0, 1.0];
            #[rustfmt::skip]
            let bd_ref = [d * d / 2.0, 0.0,  0.0, d * d / 2.0,  d, 0.0,  0.0, d];
            for (x, y) in ad.iter().zip(&ad_ref) {
                assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()), "A_d {x} vs {y} at δ={d}");
            }
            for (x, y) in bd.iter().zip(&bd_ref) {
                assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()), "B_d {x} vs {y} at δ={d}");
            }
        }
    }

    #[test]
    fn rotation_and_decay() {
        // exp([[0, t], [-t, 0]]) = [[cos t, sin t], [-sin t, cos t]]: not nilpotent, needs squaring.
        for &t in &[0.1, 1.0, 3.0, 10.0] {
            let e = expm(2, &[0.0, t, -t, 0.0]);
            let r = [t.cos(), t.sin(), -t.sin(), t.cos()];
            for (x, y) in e.iter().zip(&r) {
                assert!((x - y).abs() < 1e-12, "rotation {t}: {x} vs {y}");
            }
        }
        let e = expm(1, &[-2.0]);
        assert!((e[0] - (-2.0f64).exp()).abs() < 1e-15);
    }
}
