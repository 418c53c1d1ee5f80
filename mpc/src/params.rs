//! Typed planner parameters, the paper's two sets, JSON/TOML loading and validation.

use serde::{Deserialize, Serialize};

use crate::MpcError;

/// The head state `X = [x, z, v_x, v_z]` (m, m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadState {
    pub x: f64,
    pub z: f64,
    pub vx: f64,
    pub vz: f64,
}

/// Step estimate and its error bounds: `x̃_s`, `z̃_s`, `x̄_s^e`, `z̄_s^e` (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepEstimate {
    pub x_s: f64,
    pub z_s: f64,
    pub x_err: f64,
    pub z_err: f64,
}

/// The world of a scenario: the true step, the first estimate and the start state.
/// Only the command line and the simulations use it; the planner gets estimates per
/// sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// True position of the step's face (m).
    pub step_x: f64,
    /// True step height h (m).
    pub step_h: f64,
    /// The estimate when the step is first detected.
    pub estimate: StepEstimate,
    /// Head state at the start.
    pub start: HeadState,
}

/// Planner parameters (paper Sec. III). See the crate docs for our readings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Highest head position `l` (m); also the reach from the corner.
    pub l: f64,
    /// Observations needed in region (ii), `m̄`.
    pub m_bar: u32,
    /// Sample period `δ` (s): how often the planner runs.
    pub delta: f64,
    /// Prediction period `δ_c ≥ δ` (s): spacing of the predicted samples
    /// (Remark 1). Defaults to `δ`.
    #[serde(default)]
    pub delta_c: Option<f64>,
    /// Horizon `N` (predicted samples).
    pub horizon: usize,
    /// diag(Q) over `[x, z, v_x, v_z]`.
    pub q: [f64; 4],
    /// diag(R) over `[u_x, u_z]`.
    pub r_u: [f64; 2],
    /// R weight of `W` (21).
    pub r_w: f64,
    /// Linear weight on `κ_2(τ)` (outside region (ii)) while `m(k) > 0`: the
    /// paper's R entry for `κ_2`, the only part of R on `κ` we keep (crate docs).
    #[serde(default = "default_r_kappa2")]
    pub r_kappa2: f64,
    /// Desired forward speed `v_x^d` (m/s).
    pub vx_des: f64,
    /// Margin `x_m` in front of the step (m).
    pub x_m: f64,
    /// Velocity bounds `[v̄_x, v̄_z]` (m/s).
    pub v_max: [f64; 2],
    /// Acceleration bounds `[ā_x, ā_z]` (m/s²).
    pub a_max: [f64; 2],
    /// Impose the transition constraints (Remark 1).
    #[serde(default)]
    pub transition: bool,
    /// Gains `k_1` (velocity) and `k_2` (position) of the simple controller (26).
    #[serde(default = "default_gains")]
    pub gains: [f64; 2],
    /// The scenario (true step, first estimate, start state).
    pub scenario: Scenario,
}

/// Our choice (the paper gives none): critically damped error dynamics with
/// ω = 1 rad/s, `k_1 = 2ω`, `k_2 = ω²`.
fn default_gains() -> [f64; 2] {
    [2.0, 1.0]
}

fn default_r_kappa2() -> f64 {
    0.1
}

impl Params {
    /// Example 1 of the paper (Figs. 9, 10): one plan from (0.7, 0).
    pub fn example1() -> Params {
        Params {
            l: 0.25,
            m_bar: 15,
            delta: 0.2,
            delta_c: None,
            horizon: 20,
            q: [1.0; 4],
            r_u: [0.1; 2],
            r_w: 0.1,
            r_kappa2: default_r_kappa2(),
            vx_des: 0.2,
            x_m: 0.2,
            v_max: [0.2; 2],
            a_max: [0.2; 2],
            transition: false,
            gains: default_gains(),
            scenario: Scenario {
                step_x: 1.0,
                step_h: 0.15,
                estimate: StepEstimate { x_s: 1.0, z_s: 0.15, x_err: 0.03, z_err: 0.03 },
                start: HeadState { x: 0.7, z: 0.0, vx: 0.0, vz: 0.0 },
            },
        }
    }

    /// The experiment of Sec. IV (Figs. 12-18): 0.1 m step, head 0.8 m before it.
    /// `l` is not printed for the experiment; Assumption 1 defines it as the module
    /// length `l_f0 + l_b0 = 0.176 m`. The first estimate is the true step.
    pub fn experiment() -> Params {
        Params {
            l: 0.176,
            m_bar: 10,
            delta: 0.3,
            delta_c: Some(1.2),
            horizon: 10,
            q: [1.0; 4],
            r_u: [0.1; 2],
            r_w: 0.1,
            r_kappa2: default_r_kappa2(),
            vx_des: 0.04,
            x_m: 0.05,
            v_max: [0.05; 2],
            a_max: [0.25; 2],
            transition: false,
            gains: default_gains(),
            scenario: Scenario {
                step_x: 0.8,
                step_h: 0.1,
                estimate: StepEstimate { x_s: 0.8, z_s: 0.1, x_err: 0.03, z_err: 0.03 },
                start: HeadState { x: 0.0, z: 0.0, vx: 0.0, vz: 0.0 },
            },
        }
    }

    /// `δ_c`, defaulting to `δ`.
    pub fn prediction_period(&self) -> f64 {
        self.delta_c.unwrap_or(self.delta)
    }

    /// Parse JSON and validate.
    pub fn from_json_str(text: &str) -> Result<Params, MpcError> {
        let p: Params =
            serde_json::from_str(text).map_err(|e| MpcError::Parse { format: "JSON", message: e.to_string() })?;
        p.validate()?;
        Ok(p)
    }

    /// Parse TOML and validate.
    pub fn from_toml_str(text: &str) -> Result<Params, MpcError> {
        let p: Params = toml::from_str(text).map_err(|e| MpcError::Parse { format: "TOML", message: e.to_string() })?;
        p.validate()?;
        Ok(p)
    }

    /// Read a `.json` or `.toml` file (by extension) and validate.
    pub fn from_file(path: &std::path::Path) -> Result<Params, MpcError> {
        let io = |message: String| MpcError::Io { path: path.display().to_string(), message };
        let text = std::fs::read_to_string(path).map_err(|e| io(e.to_string()))?;
        match path.extension().and_then(|e| e.to_str()) {
            Some("json") => Params::from_json_str(&text),
            Some("toml") => Params::from_toml_str(&text),
            _ => Err(io("unknown extension (want .json or .toml)".into())),
        }
    }

    /// The parameters as TOML text.
    pub fn to_toml_string(&self) -> Result<String, MpcError> {
        toml::to_string(self).map_err(|e| MpcError::Parse { format: "TOML", message: e.to_string() })
    }

    /// Check every range the formulation relies on.
    pub fn validate(&self) -> Result<(), MpcError> {
        let bad = |name, value, reason| Err(MpcError::InvalidParam { name, value, reason });
        let pos = |name: &'static str, v: f64| -> Result<(), MpcError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(MpcError::InvalidParam { name, value: v, reason: "must be finite and > 0" })
            }
        };
        let nonneg = |name: &'static str, v: f64| -> Result<(), MpcError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(MpcError::InvalidParam { name, value: v, reason: "must be finite and >= 0" })
            }
        };
        pos("l", self.l)?;
        pos("delta", self.delta)?;
        if let Some(dc) = self.delta_c {
            pos("delta_c", dc)?;
            if dc < self.delta {
                return bad("delta_c", dc, "the prediction period must be >= delta");
            }
        }
        if self.horizon == 0 {
            return bad("horizon", 0.0, "N must be >= 1");
        }
        if self.horizon > 1000 {
            return bad("horizon", self.horizon as f64, "N must be <= 1000");
        }
        for (name, v) in [("q[0]", self.q[0]), ("q[1]", self.q[1]), ("q[2]", self.q[2]), ("q[3]", self.q[3])] {
            nonneg(name, v)?;
        }
        nonneg("r_u[0]", self.r_u[0])?;
        nonneg("r_u[1]", self.r_u[1])?;
        nonneg("r_w", self.r_w)?;
        nonneg("r_kappa2", self.r_kappa2)?;
        if !self.vx_des.is_finite() {
            return bad("vx_des", self.vx_des, "must be finite");
        }
        nonneg("x_m", self.x_m)?;
        pos("v_max[0]", self.v_max[0])?;
        pos("v_max[1]", self.v_max[1])?;
        pos("a_max[0]", self.a_max[0])?;
        pos("a_max[1]", self.a_max[1])?;
        pos("gains[0]", self.gains[0])?;
        pos("gains[1]", self.gains[1])?;
        let sc = &self.scenario;
        for (name, v) in [("scenario.step_x", sc.step_x), ("scenario.start.x", sc.start.x)] {
            if !v.is_finite() {
                return bad(name, v, "must be finite");
            }
        }
        pos("scenario.step_h", sc.step_h)?;
        if sc.step_h >= self.l {
            return bad("scenario.step_h", sc.step_h, "Assumption 1: the step height must be below l");
        }
        validate_estimate(&sc.estimate, self.l).map_err(to_param)?;
        validate_state(&sc.start).map_err(to_param)?;
        Ok(())
    }
}

fn to_param(e: MpcError) -> MpcError {
    match e {
        MpcError::InvalidInput { name, value, reason } => MpcError::InvalidParam { name, value, reason },
        other => other,
    }
}

/// A step estimate the formulation can use: finite, errors >= 0, `0 < z̃_s < l`
/// (Assumption 1 for the estimate).
pub fn validate_estimate(e: &StepEstimate, l: f64) -> Result<(), MpcError> {
    let bad = |name, value, reason| Err(MpcError::InvalidInput { name, value, reason });
    if !e.x_s.is_finite() {
        return bad("estimate.x_s", e.x_s, "must be finite");
    }
    if !(e.z_s.is_finite() && e.z_s > 0.0) {
        return bad("estimate.z_s", e.z_s, "must be finite and > 0");
    }
    if e.z_s >= l {
        return bad("estimate.z_s", e.z_s, "Assumption 1: the estimated step height must be below l");
    }
    if !(e.x_err.is_finite() && e.x_err >= 0.0) {
        return bad("estimate.x_err", e.x_err, "must be finite and >= 0");
    }
    if !(e.z_err.is_finite() && e.z_err >= 0.0) {
        return bad("estimate.z_err", e.z_err, "must be finite and >= 0");
    }
    Ok(())
}

/// A finite head state.
pub fn validate_state(s: &HeadState) -> Result<(), MpcError> {
    for (name, v) in [("state.x", s.x), ("state.z", s.z), ("state.vx", s.vx), ("state.vz", s.vz)] {
        if !v.is_finite() {
            return Err(MpcError::InvalidInput { name, value: v, reason: "must be finite" });
        }
    }
    Ok(())
}
