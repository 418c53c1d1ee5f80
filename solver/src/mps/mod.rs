//! MPS/QPS reader and writer, free and fixed format.
//!
//! The problem read is `min ½xᵀPx + qᵀx + c0  s.t.  l ≤ Ax ≤ u, lb ≤ x ≤ ub` (see
//! [`QpProblem`]). Parsing works on `&str` and needs only `alloc`; [`read_file`] and
//! [`write_file`] need the `std` feature.
//!
//! # Formats
//!
//! * **Free**: fields are separated by whitespace; names cannot contain spaces but
//!   may be any length.
//! * **Fixed**: fields sit in the columns 2-3, 5-12, 15-22, 25-36, 40-47 and 50-61;
//!   names may contain (inner) spaces and have at most 8 characters. Text in the gaps
//!   between fields is an error. A number may run past its field (to the next blank)
//!   provided nothing follows it; our writer relies on this to write shortest-exact
//!   numbers, which can be longer than 12 characters.
//! * [`parse_auto`] tries free format first and fixed format if free fails (typically
//!   because a name contains a space). If both fail it returns the error found
//!   further down the file (the free-format one on a tie).
//!
//! In both formats, section headers start in column 1, data lines start with a
//! blank, and lines starting with `*` and blank lines are ignored. Sections may be
//! empty and come in the usual order (NAME; OBJSENSE/OBJNAME; ROWS; COLUMNS; then
//! RHS, RANGES, BOUNDS and the quadratic section in any order), each at most once.
//! Everything after `ENDATA` is ignored; a file without `ENDATA` is an error.
//! Numbers use Rust float syntax (`Inf`, `-Infinity` included) or a Fortran `D`
//! exponent.
//!
//! # Sections and rules
//!
//! * `NAME` (optional): the rest of the line is the problem name.
//! * `OBJSENSE` (optional): `MIN`/`MAX` (also `MINIMIZE`/`MAXIMIZE`) on the same line
//!   or the next. **`MAX` negates q, P and c0** so that the stored problem is always a
//!   minimisation; [`MpsModel::maximize`] records it and the writer undoes it.
//! * `OBJNAME` (optional): which N row is the objective (default: the first N row).
//! * `ROWS`: `N`, `L`, `G`, `E`. The objective N row need not be first. Further N rows
//!   are free rows (`−∞ < a'x < +∞`) with their COLUMNS entries; RHS and RANGES
//!   entries on them are ignored. (CPLEX and HiGHS drop such rows, which leaves the
//!   same problem with fewer rows.)
//! * `COLUMNS`: a column's entries must be contiguous. `'MARKER'` lines with
//!   `'INTORG'`/`'INTEND'` make the columns between them integer.
//! * `RHS`: default 0. The RHS of the objective row gives **c0 = −value**.
//! * `RANGES`: with RHS `b` and range `R`: L row `[b − |R|, b]`, G row `[b, b + |R|]`,
//!   E row `[b, b + R]` if `R ≥ 0`, else `[b + R, b]`. Ranges on N rows are ignored.
//! * `BOUNDS`: defaults are `0 ≤ x < +∞`. `UP`, `LO`, `FX`, `FR`, `MI` (lower −∞, upper
//!   unchanged), `PL` (upper +∞), `BV` (integer in [0, 1]), `LI`/`UI` (integer, and
//!   lower/upper bound). Any other type (such as `SC`) is an error naming the type.
//!   Later records override earlier ones. Following CPLEX:
//!   - a **negative `UP`/`UI`** on a column whose lower bound has not been set by an
//!     earlier record makes the lower bound −∞ (an upper bound of 0 leaves it at 0;
//!     CPLEX also warns, which a library cannot);
//!   - **integer columns declared by markers** that get no BOUNDS record at all have
//!     bounds [0, 1]. If any record touches such a column, the side it does not set
//!     keeps the continuous default (0 or +∞).
//! * `QUADOBJ` (also `QSECTION`, bare or naming the objective row): one triangle of P.
//!   An off-diagonal entry (i, j) sets both `P_ij` and `P_ji`; the ½ applies on top, so
//!   `x x 2` is the term `x²`. Either triangle is accepted, but listing both (i, j) and
//!   (j, i) is a duplicate.
//! * `QMATRIX`: the full P; each off-diagonal entry must appear in both triangles with
//!   the same value, else an error names the entry.
//! * `QCMATRIX` and a `QSECTION` for a constraint row (quadratic constraints) are
//!   refused.
//!
//! Only one set name is used per RHS, RANGES and BOUNDS section; a second set name is
//! an error rather than silently ignored. The set name may be blank (fixed format) or
//! omitted (free format), and such lines belong to the one set.
//!
//! **Duplicates are errors**: the same (column, row) entry twice in COLUMNS, the same
//! row twice in RHS or RANGES, the same P entry twice, a row or column declared twice.
//! Unknown row or column names are errors naming them; numbers that do not parse
//! (or are NaN) are errors naming the text; coefficients must be finite, RHS and bound
//! values may be `±Inf`. Every parse error is [`Error::Parse`] with the 1-based line
//! number. A model returned by the parser always passes [`QpProblem::validate`].
//!
//! # Writing
//!
//! [`write_string`] writes NAME, OBJSENSE (only for MAX), ROWS, COLUMNS (with integer
//! markers), RHS (including `−c0` on the objective row), RANGES, BOUNDS (only
//! non-default ones, but integer columns always get explicit bounds), QUADOBJ (lower
//! triangle) and ENDATA. Numbers are the shortest text that reads back exactly
//! (`{:?}` of f64). A free row (`−∞ < a'x < +∞`) is an N row after the objective
//! (CPLEX cannot read an RHS of `Inf`).
//!
//! Reading the output back gives the same model. Where that is impossible the writer
//! refuses with an error (as [`Error::Io`], since the crate has no dedicated variant):
//! names that do not fit the format (in fixed format over 8 characters or with
//! leading/trailing blanks; in free format any whitespace; in both empty, duplicate or
//! with control characters), and ranged rows that
//! MPS cannot represent exactly. MPS keeps one end of a range as the RHS and rebuilds
//! the other as `RHS ± |R|` in floating point; for some pairs no float `R` gives the
//! other end exactly from either side (e.g. `[−0.9999999999999999, 1.0000000000000002]`).
//! P entries stored only in the upper triangle (which `validate` allows for zeros) are
//! not written.

mod fields;
mod number;
mod parse;
mod write;

use alloc::{format, string::String, vec::Vec};

use crate::{Error, QpProblem};

/// A problem as read from, or to be written to, an MPS/QPS file: the data plus names.
#[derive(Debug, Clone)]
pub struct MpsModel {
    /// Problem name (the NAME line).
    pub name: String,
    /// Name of the objective (N) row; empty if the file had no N row.
    pub objective_name: String,
    /// One name per column of `problem`.
    pub col_names: Vec<String>,
    /// Names of the constraint rows, in the order of `problem.a`'s rows.
    pub row_names: Vec<String>,
    /// The file said `OBJSENSE MAX`: `problem` holds the negated objective (q, P and
    /// c0), so minimising it maximises the file's objective.
    pub maximize: bool,
    /// The problem, always in minimisation form.
    pub problem: QpProblem,
}

impl MpsModel {
    /// Wrap a problem with generated names: columns `x0..`, rows `r0..`, objective
    /// `obj`, problem name `problem`; minimisation.
    pub fn from_problem(problem: QpProblem) -> MpsModel {
        MpsModel {
            name: String::from("problem"),
            objective_name: String::from("obj"),
            col_names: (0..problem.n()).map(|j| format!("x{j}")).collect(),
            row_names: (0..problem.m()).map(|i| format!("r{i}")).collect(),
            maximize: false,
            problem,
        }
    }
}

/// MPS layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Whitespace-separated fields.
    Free,
    /// Fields in fixed columns; names of up to 8 characters, spaces allowed.
    Fixed,
}

/// Parse an MPS/QPS text in the given format. See the module docs for the rules.
pub fn parse_str(text: &str, format: Format) -> Result<MpsModel, Error> {
    parse::parse(text, format)
}

/// Parse an MPS/QPS text whose format is not known: free format first, then fixed.
/// If both fail, the error found further down the file (free on a tie).
pub fn parse_auto(text: &str) -> Result<MpsModel, Error> {
    let free_err = match parse::parse(text, Format::Free) {
        Ok(m) => return Ok(m),
        Err(e) => e,
    };
    parse::parse(text, Format::Fixed)
        .map_err(|fixed_err| if error_line(&fixed_err) > error_line(&free_err) { fixed_err } else { free_err })
}

fn error_line(e: &Error) -> usize {
    match e {
        Error::Parse { line, .. } => *line,
        _ => 0,
    }
}

/// Write a model as MPS text (QUADOBJ for P). Fails, without writing anything, if
/// the problem is invalid or the model cannot be written exactly (see module docs).
pub fn write_string(model: &MpsModel, format: Format) -> Result<String, Error> {
    write::write(model, format)
}

/// Read an MPS/QPS file, detecting the format as [`parse_auto`] does. A file that is
/// not UTF-8 is a parse error at the line of the first bad byte.
#[cfg(feature = "std")]
pub fn read_file(path: &std::path::Path) -> Result<MpsModel, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::Io(format!("{}: {e}", path.display())))?;
    let text = core::str::from_utf8(&bytes).map_err(|e| {
        let before = bytes.get(..e.valid_up_to()).unwrap_or(&[]);
        let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
        Error::Parse { line, message: format!("{}: the file is not valid UTF-8", path.display()) }
    })?;
    parse_auto(text)
}

/// Write a model to a file in the given format.
#[cfg(feature = "std")]
pub fn write_file(path: &std::path::Path, model: &MpsModel, format: Format) -> Result<(), Error> {
    let text = write_string(model, format)?;
    std::fs::write(path, text).map_err(|e| Error::Io(format!("{}: {e}", path.display())))
}
