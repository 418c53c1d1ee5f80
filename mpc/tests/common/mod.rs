//! Checks of a plan written from the paper's definitions, independent of the builder.
#![allow(dead_code)]

use mpc::{HeadState, Params, Plan, StepEstimate};

pub const TOL: f64 = 1e-6;

/// Region (i)..(iv) membership from the definitions in NOTES.md.
pub fn in_regions(p: &Params, e: &StepEstimate, x: f64, z: f64) -> [bool; 4] {
    let c0 = z >= -TOL && z <= p.l + TOL;
    let a1 = e.x_s - e.x_err - p.x_m;
    let r1 = c0 && x <= a1 + TOL;
    let r2 = r1 && z >= p.l.min(e.z_s + e.z_err) - TOL;
    let r3 = c0 && x <= e.x_s - e.x_err + p.l + TOL && z >= e.z_s + e.z_err - TOL;
    let r4 = c0 && x >= e.x_s + e.x_err - TOL && x <= e.x_s - e.x_err + p.l + TOL && z >= e.z_s - e.z_err - TOL;
    [r1, r2, r3, r4]
}

/// Every property a plan handed out must have; returns the first broken one.
pub fn check_plan(p: &Params, s0: HeadState, e: &StepEstimate, plan: &Plan) -> Result<(), String> {
    let n = p.horizon;
    let d = p.prediction_period();
    let sm = &plan.samples;
    if sm.len() != n + 1 {
        return Err(format!("{} samples, want {}", sm.len(), n + 1));
    }
    let s = &sm[0];
    if (s.x - s0.x).abs() > TOL || (s.z - s0.z).abs() > TOL || (s.vx - s0.vx).abs() > TOL || (s.vz - s0.vz).abs() > TOL {
        return Err(format!("sample 0 {s:?} is not the state {s0:?}"));
    }
    for t in 0..n {
        let (a, b) = (&sm[t], &sm[t + 1]);
        let pred = [
            a.x + d * a.vx + 0.5 * d * d * a.ux,
            a.z + d * a.vz + 0.5 * d * d * a.uz,
            a.vx + d * a.ux,
            a.vz + d * a.uz,
        ];
        let got = [b.x, b.z, b.vx, b.vz];
        for i in 0..4 {
            if (pred[i] - got[i]).abs() > 1e-6 {
                return Err(format!("dynamics broken at {t}->{} component {i}: {} vs {}", t + 1, pred[i], got[i]));
            }
        }
        if a.ux.abs() > p.a_max[0] + TOL || a.uz.abs() > p.a_max[1] + TOL {
            return Err(format!("input bound broken at {t}: {a:?}"));
        }
        if b.vx.abs() > p.v_max[0] + TOL || b.vz.abs() > p.v_max[1] + TOL {
            return Err(format!("velocity bound broken at {}: {b:?}", t + 1));
        }
    }
    for (t, q) in sm.iter().enumerate().skip(1) {
        let r = in_regions(p, e, q.x, q.z);
        if !r.iter().any(|&v| v) {
            return Err(format!("sample {t} ({}, {}) is in no region", q.x, q.z));
        }
        if q.x >= e.x_s - e.x_err - TOL && q.x <= e.x_s + e.x_err + TOL && q.z < e.z_s + e.z_err - TOL {
            return Err(format!("sample {t} ({}, {}) is inside the edge band below z̃+z̄", q.x, q.z));
        }
        if r != q.regions {
            return Err(format!("sample {t}: reported regions {:?}, actual {r:?}", q.regions));
        }
        if p.transition {
            let prev = &sm[t - 1];
            let rp = in_regions(p, e, prev.x, prev.z);
            if !(0..4).any(|k| r[k] && rp[k]) {
                return Err(format!("segment {}->{t} has no common region: {rp:?} / {r:?}", t - 1));
            }
        }
    }
    if !plan.objective.is_finite() {
        return Err("objective not finite".into());
    }
    Ok(())
}
