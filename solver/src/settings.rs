//! Solver settings with documented defaults, checked when built.

use crate::Error;

/// Settings of the QP solver (and, later, of branch and bound).
///
/// Build them with [`Settings::builder`], which checks every value:
///
/// ```
/// let s = solver::Settings::builder().max_iter(500).time_limit(0.01).build().unwrap();
/// assert_eq!(s.max_iter, 500);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Primal feasibility tolerance on constraint violation, relative to
    /// `max(1, |bound|)`. Default `1e-10`.
    pub eps_primal: f64,
    /// Dual tolerance (scaled problem): a multiplier of the wrong sign smaller than
    /// this is treated as zero, and the proximal rounds stop once the dual residual
    /// `ε‖x − x_k‖∞` is below this times `1 + ‖q̄‖∞`. Default `1e-10`.
    pub eps_dual: f64,
    /// Pivot tolerance of the working-set factorisation: a pivot below this (relative
    /// to the diagonal) marks a linearly dependent constraint. Default `1e-11`.
    pub eps_pivot: f64,
    /// Proximal weight ε for semidefinite `P`: the solver minimises
    /// `f(x) + ε/2 ‖x − x_k‖²` and iterates on `x_k` (see [`crate::qp`]). It is used
    /// only when `P` is not numerically positive definite. A solve whose rounds settle
    /// on a point that still violates a row set aside in a degenerate exchange raises
    /// it (×100, at most ×10⁴) for the rest of that solve. Default `1e-6`.
    pub eps_prox: f64,
    /// Largest number of active-set iterations, counted over all proximal rounds.
    /// Default `100_000`.
    pub max_iter: usize,
    /// Largest number of proximal-point rounds. Default `5_000`.
    pub max_prox_iter: usize,
    /// Wall-clock limit in seconds, measured by the caller's [`crate::Clock`].
    /// Default `+inf`.
    pub time_limit: f64,
    /// With semidefinite `P`: solve the original (unregularised) problem exactly on a
    /// settled working set by projected CG, and accept the result only if it satisfies
    /// the KKT conditions of the whole problem. Without it the proximal rounds alone
    /// must converge, which is slower and less accurate: on a planted test case the
    /// complementarity came out at 1.03e-8 without it, where the default meets the
    /// tests' 1e-8. Default `true`.
    pub polish: bool,
    /// Ruiz equilibration passes applied before solving. `0` disables it. Default `10`.
    pub scaling_iters: usize,
    /// A warm-started solve that ends in `numerical_error` is solved once more from
    /// cold, and a cold solve that still does, once more from cold with Bland's
    /// rule from its first iteration, and then with its fixed columns held as
    /// constants (all within the same time limit).
    /// Near-infeasible problems can leave a nearly dependent working set on one
    /// path that another path avoids: seen on planted problems whose rows were
    /// shifted, one start proving infeasibility where the other stalled in a
    /// degenerate exchange cycle, which Bland's rule broke on the three such draws
    /// of 30 × 20 000 cases. Pinned fixed bounds can take multipliers of 3e9 that
    /// stall the ray of an infeasible problem; frozen, the same problem is proven
    /// infeasible. Branch and bound turns it off, as it retries its node
    /// QPs itself. Default `true`.
    pub cold_retry: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            eps_primal: 1e-10,
            eps_dual: 1e-10,
            eps_pivot: 1e-11,
            eps_prox: 1e-6,
            max_iter: 100_000,
            max_prox_iter: 5_000,
            time_limit: f64::INFINITY,
            polish: true,
            scaling_iters: 10,
            cold_retry: true,
        }
    }
}

impl Settings {
    pub fn builder() -> SettingsBuilder {
        SettingsBuilder { s: Settings::default() }
    }

    /// Check every field; [`SettingsBuilder::build`] calls this.
    pub fn validate(&self) -> Result<(), Error> {
        let pos = |name, v: f64| {
            if v.is_finite() && v > 0.0 && v < 1.0 {
                Ok(())
            } else {
                Err(Error::InvalidSetting { name, reason: "must be finite and in (0, 1)" })
            }
        };
        pos("eps_primal", self.eps_primal)?;
        pos("eps_dual", self.eps_dual)?;
        pos("eps_pivot", self.eps_pivot)?;
        pos("eps_prox", self.eps_prox)?;
        if self.max_iter == 0 {
            return Err(Error::InvalidSetting { name: "max_iter", reason: "must be at least 1" });
        }
        if self.max_prox_iter == 0 {
            return Err(Error::InvalidSetting { name: "max_prox_iter", reason: "must be at least 1" });
        }
        if self.time_limit.is_nan() || self.time_limit <= 0.0 {
            return Err(Error::InvalidSetting { name: "time_limit", reason: "must be positive (use +inf for none)" });
        }
        if self.scaling_iters > 100 {
            return Err(Error::InvalidSetting { name: "scaling_iters", reason: "must be at most 100" });
        }
        Ok(())
    }
}

/// Builder for [`Settings`]; `build` validates.
#[derive(Debug, Clone)]
pub struct SettingsBuilder {
    s: Settings,
}

macro_rules! setter {
    ($($name:ident: $ty:ty),* $(,)?) => {
        impl SettingsBuilder {
            $(
                #[doc = concat!("Set `", stringify!($name), "`; see [`Settings`].")]
                pub fn $name(mut self, v: $ty) -> Self {
                    self.s.$name = v;
                    self
                }
            )*
        }
    };
}

setter!(
    eps_primal: f64,
    eps_dual: f64,
    eps_pivot: f64,
    eps_prox: f64,
    max_iter: usize,
    max_prox_iter: usize,
    time_limit: f64,
    polish: bool,
    scaling_iters: usize,
    cold_retry: bool,
);

impl SettingsBuilder {
    pub fn build(self) -> Result<Settings, Error> {
        self.s.validate()?;
        Ok(self.s)
    }
}
