//! Loop settings: the sample period, how fast wall time runs against model time,
//! timeouts, and the joint limits checked before anything is sent.

use std::time::Duration;

use crate::module_protocol::{JointLimit, JointLimits, LimitError, SafeAction, JOINT_COUNT};

/// Settings of the real-time loop.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConfig {
    /// Sample period δ of Algorithm 1 in model time, s (the paper: 0.3 s). It is also
    /// the move time of every goal set on the wire.
    pub delta_s: f64,
    /// Wall-clock speed-up: the loop runs one sample every `delta_s / time_scale` s.
    /// 1 on hardware; larger only against the virtual robot, which steps its world by
    /// `delta_s` per SYNC whatever the wall clock says.
    pub time_scale: f64,
    /// Part of the wall period the per-sample work (after the period starts, up to the
    /// goals being sent) may take before the sample counts as a missed deadline.
    pub deadline_fraction: f64,
    /// No new LRF scan for this long (wall) stops the loop.
    pub lrf_timeout: Duration,
    /// This many undecodable LRF replies in a row, without a good scan between,
    /// stop the loop as LRF garbage.
    pub lrf_max_garbage: u32,
    /// Planner failures in a row (each one held the head still) before the loop gives
    /// up: an infeasible MPC with no safe fallback left.
    pub max_planner_failures: u32,
    /// Largest difference between a measured joint angle and the goal it should have
    /// reached, rad; more is a tracking fault (a stuck servo, or corrupt telemetry).
    pub max_tracking_error: f64,
    /// Stop after this many samples (0 = until the climb is done).
    pub max_samples: u64,
    /// Hold or torque off when stopping.
    pub safe_action: SafeAction,
    /// Joint limits, wire order.
    pub limits: [JointLimit; JOINT_COUNT],
    /// How long start-up waits for every module's answers.
    pub startup_timeout: Duration,
}

impl LoopConfig {
    /// The paper's experiment on hardware: δ = 0.3 s in real time.
    pub fn experiment() -> Self {
        LoopConfig {
            delta_s: 0.3,
            time_scale: 1.0,
            deadline_fraction: 0.9,
            lrf_timeout: Duration::from_millis(500),
            lrf_max_garbage: 3,
            max_planner_failures: 20,
            max_tracking_error: 0.3,
            max_samples: 0,
            safe_action: SafeAction::Hold,
            // Yaw ±0.35 rad wave and pitch up to 75°: ±1.6 rad covers both; 3 rad/s
            // lets the head's yaw join the wave at landing within one sample.
            limits: [JointLimit { min: -1.6, max: 1.6, max_velocity: 3.0 }; JOINT_COUNT],
            startup_timeout: Duration::from_secs(2),
        }
    }

    /// The wall-clock sample period.
    pub fn period(&self) -> Duration {
        Duration::from_secs_f64(self.delta_s / self.time_scale)
    }

    /// The move time sent with every goal set (model time).
    pub fn move_time(&self) -> Duration {
        Duration::from_secs_f64(self.delta_s)
    }

    /// Checks the values and quantises the limits.
    pub fn validate(&self) -> Result<JointLimits, ConfigError> {
        let pos = |name: &'static str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(ConfigError::NotPositive(name)) };
        pos("delta_s", self.delta_s)?;
        pos("time_scale", self.time_scale)?;
        pos("deadline_fraction", self.deadline_fraction)?;
        pos("max_tracking_error", self.max_tracking_error)?;
        if self.deadline_fraction > 1.0 {
            return Err(ConfigError::Range("deadline_fraction", "0 < f <= 1"));
        }
        if !(0.01..=2.55).contains(&self.delta_s) {
            return Err(ConfigError::Range("delta_s", "0.01..=2.55 s (the wire's move time)"));
        }
        if self.lrf_timeout.is_zero() || self.startup_timeout.is_zero() {
            return Err(ConfigError::NotPositive("lrf_timeout/startup_timeout"));
        }
        Ok(JointLimits::new(&self.limits)?)
    }

    /// Applies the keys of a JSON object (`--config FILE`) over `self`. Unknown keys
    /// are refused so a typo cannot silently keep a default.
    pub fn apply_json(&mut self, v: &serde_json::Value) -> Result<(), ConfigError> {
        let obj = v.as_object().ok_or(ConfigError::Json("the config must be a JSON object".into()))?;
        for (k, val) in obj {
            let num = || val.as_f64().ok_or_else(|| ConfigError::Json(format!("{k} must be a number")));
            match k.as_str() {
                "delta_s" => self.delta_s = num()?,
                "time_scale" => self.time_scale = num()?,
                "deadline_fraction" => self.deadline_fraction = num()?,
                "lrf_timeout_s" => self.lrf_timeout = secs(num()?, k)?,
                "startup_timeout_s" => self.startup_timeout = secs(num()?, k)?,
                "lrf_max_garbage" => self.lrf_max_garbage = num()? as u32,
                "max_planner_failures" => self.max_planner_failures = num()? as u32,
                "max_tracking_error" => self.max_tracking_error = num()?,
                "max_samples" => self.max_samples = num()? as u64,
                "safe_action" => {
                    self.safe_action = match val.as_str() {
                        Some("hold") => SafeAction::Hold,
                        Some("torque_off") => SafeAction::TorqueOff,
                        _ => return Err(ConfigError::Json("safe_action must be \"hold\" or \"torque_off\"".into())),
                    }
                }
                "joint_min" | "joint_max" | "joint_max_velocity" => {
                    let x = num()?;
                    for l in &mut self.limits {
                        match k.as_str() {
                            "joint_min" => l.min = x,
                            "joint_max" => l.max = x,
                            _ => l.max_velocity = x,
                        }
                    }
                }
                _ => return Err(ConfigError::Json(format!("unknown config key {k:?}"))),
            }
        }
        Ok(())
    }
}

fn secs(s: f64, key: &str) -> Result<Duration, ConfigError> {
    Duration::try_from_secs_f64(s).map_err(|_| ConfigError::Json(format!("{key} must be a non-negative number of seconds")))
}

/// A loop configuration that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A value that must be positive is not.
    #[error("{0} must be positive and finite")]
    NotPositive(&'static str),
    /// A value outside its range.
    #[error("{0} must be in {1}")]
    Range(&'static str, &'static str),
    /// The joint limits are invalid.
    #[error("joint limits: {0}")]
    Limits(#[from] LimitError),
    /// The JSON config file is malformed.
    #[error("config: {0}")]
    Json(String),
}
