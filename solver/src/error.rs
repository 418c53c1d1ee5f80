//! Errors for bad input. A solve that ran never returns `Err`: its outcome is a
//! [`crate::Status`].

use alloc::string::String;

/// What is wrong with the input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A vector or matrix has the wrong size.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch { what: &'static str, expected: usize, found: usize },
    /// NaN, or an infinity where only finite values make sense.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite { what: &'static str, index: usize, value: f64 },
    /// A lower bound above its upper bound, or a lower bound of +inf / upper of -inf.
    #[error("{what}[{index}]: lower bound {lower} is above upper bound {upper}")]
    InvalidBounds { what: &'static str, index: usize, lower: f64, upper: f64 },
    /// P is not symmetric: `P[row, col] != P[col, row]`.
    #[error("P is not symmetric: P[{row},{col}] = {value} but P[{col},{row}] = {mirror}")]
    NotSymmetric { row: usize, col: usize, value: f64, mirror: f64 },
    /// P is not positive semidefinite (found while factorising).
    #[error("P is not positive semidefinite (negative curvature {curvature:.3e} found at column {column} during factorisation)")]
    NotConvex { column: usize, curvature: f64 },
    /// A settings value out of its range.
    #[error("invalid setting {name}: {reason}")]
    InvalidSetting { name: &'static str, reason: &'static str },
    /// A warm start that does not fit the problem.
    #[error("invalid warm start: {0}")]
    InvalidWarmStart(String),
    /// The problem has integer variables but a continuous solver was asked.
    #[error("the problem has {count} integer columns; use the branch-and-bound solver")]
    HasIntegers { count: usize },
    /// An MPS/QPS file could not be parsed.
    #[error("line {line}: {message}")]
    Parse { line: usize, message: String },
    /// Reading or writing a file failed.
    #[error("I/O error: {0}")]
    Io(String),
}
