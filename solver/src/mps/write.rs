//! The MPS/QPS writer. Output parses back (with [`super::parse_str`] in the same
//! format) to exactly the same model; anything that cannot be written exactly is
//! refused with an error instead.

use alloc::{collections::BTreeSet, format, string::String, vec::Vec};
use core::fmt::Write as _;

use super::number::{encode_range, format_number, RangeEncoding};
use super::{Format, MpsModel};
use crate::{Error, VarKind};

/// Set names used for RHS, RANGES and BOUNDS.
const RHS_SET: &str = "RHS";
const RANGE_SET: &str = "RNG";
const BOUND_SET: &str = "BND";

fn refuse(message: String) -> Error {
    Error::Io(format!("cannot write MPS: {message}"))
}

/// How one constraint row is written.
enum RowOut {
    E(f64),
    L(f64),
    G(f64),
    /// `l = -inf, u = +inf`: an N row after the objective. Our reader keeps it as a
    /// free row; CPLEX and HiGHS drop it, which leaves the same problem. (CPLEX 22
    /// refuses an RHS of `Inf`, the way this was written before.)
    Free,
    Ranged(RangeEncoding, f64, f64),
}

pub(super) fn write(model: &MpsModel, format: Format) -> Result<String, Error> {
    let prob = &model.problem;
    prob.validate()?;
    let (n, m) = (prob.n(), prob.m());
    if model.col_names.len() != n {
        return Err(Error::DimensionMismatch { what: "col_names", expected: n, found: model.col_names.len() });
    }
    if model.row_names.len() != m {
        return Err(Error::DimensionMismatch { what: "row_names", expected: m, found: model.row_names.len() });
    }
    check_problem_name(&model.name)?;
    for c in &model.col_names {
        check_name(c, "column", format)?;
    }
    for r in &model.row_names {
        check_name(r, "row", format)?;
    }
    unique(model.col_names.iter(), "column")?;
    let objective = objective_name(model);
    check_name(&objective, "objective row", format)?;
    unique(model.row_names.iter().chain(core::iter::once(&objective)), "row")?;

    let rows: Vec<RowOut> = (0..m)
        .map(|i| row_out(prob.l[i], prob.u[i]).ok_or_else(|| {
            refuse(format!(
                "row '{}' has range [{:?}, {:?}], which MPS cannot represent exactly (RHS ± |R| misses the other end for every R)",
                model.row_names[i], prob.l[i], prob.u[i]
            ))
        }))
        .collect::<Result<_, _>>()?;

    // The file holds the objective as stated; a model read with MAX holds its negation.
    let sign = if model.maximize { -1.0 } else { 1.0 };
    let marker = marker_name(&model.col_names, format)?;
    let mut w = Writer { out: String::new(), format };

    if model.name.is_empty() {
        w.raw("NAME");
    } else {
        match format {
            Format::Free => w.raw(&format!("NAME {}", model.name)),
            Format::Fixed => w.raw(&format!("NAME          {}", model.name)),
        }
    }
    if model.maximize {
        w.raw("OBJSENSE");
        w.raw("    MAX");
    }

    w.raw("ROWS");
    w.row("N", &objective);
    for (name, r) in model.row_names.iter().zip(&rows) {
        let t = match r {
            RowOut::E(_) => "E",
            RowOut::Free => "N",
            RowOut::L(_) | RowOut::Ranged(RangeEncoding::FromUpper { .. }, ..) => "L",
            RowOut::G(_) | RowOut::Ranged(RangeEncoding::FromLower { .. }, ..) => "G",
        };
        w.row(t, name);
    }

    w.raw("COLUMNS");
    let cp = prob.a.symbolic().col_ptr();
    let ri = prob.a.symbolic().row_idx();
    let av = prob.a.val();
    let mut in_block = false;
    for j in 0..n {
        let int = prob.kinds[j] == VarKind::Integer;
        if int != in_block {
            w.marker(&marker, if int { "'INTORG'" } else { "'INTEND'" });
            in_block = int;
        }
        let col = &model.col_names[j];
        let qj = sign * prob.q[j];
        let empty = cp[j] == cp[j + 1];
        // A column with no entry at all is declared by a zero objective entry.
        if qj != 0.0 || empty {
            w.entry(col, &objective, qj);
        }
        for k in cp[j]..cp[j + 1] {
            w.entry(col, &model.row_names[ri[k]], av[k]);
        }
    }
    if in_block {
        w.marker(&marker, "'INTEND'");
    }

    w.raw("RHS");
    let c0 = sign * prob.c0;
    if c0 != 0.0 {
        w.entry(RHS_SET, &objective, -c0);
    }
    for (name, r) in model.row_names.iter().zip(&rows) {
        let rhs = match *r {
            RowOut::E(v) | RowOut::L(v) | RowOut::G(v) => v,
            RowOut::Free => 0.0,
            RowOut::Ranged(RangeEncoding::FromLower { .. }, l, _) => l,
            RowOut::Ranged(RangeEncoding::FromUpper { .. }, _, u) => u,
        };
        if rhs != 0.0 {
            w.entry(RHS_SET, name, rhs);
        }
    }

    if rows.iter().any(|r| matches!(r, RowOut::Ranged(..))) {
        w.raw("RANGES");
        for (name, r) in model.row_names.iter().zip(&rows) {
            if let RowOut::Ranged(RangeEncoding::FromLower { r } | RangeEncoding::FromUpper { r }, ..) = *r {
                w.entry(RANGE_SET, name, r);
            }
        }
    }

    let mut bounds = Writer { out: String::new(), format };
    for j in 0..n {
        bound_lines(&mut bounds, model, j);
    }
    if !bounds.out.is_empty() {
        w.raw("BOUNDS");
        w.out.push_str(&bounds.out);
    }

    let pcp = prob.p.symbolic().col_ptr();
    let pri = prob.p.symbolic().row_idx();
    let pv = prob.p.val();
    let mut header = false;
    for j in 0..n {
        for k in pcp[j]..pcp[j + 1] {
            let i = pri[k];
            if i < j {
                continue;
            }
            if !header {
                w.raw("QUADOBJ");
                header = true;
            }
            w.entry(&model.col_names[j], &model.col_names[i], sign * pv[k]);
        }
    }
    w.raw("ENDATA");
    Ok(w.out)
}

/// Bound records of column `j`.
/// Continuous defaults (0, +inf) are omitted; integer columns always get both sides,
/// so that the reader's default for marker integers ([0, 1]) never applies. The
/// lower bound is written before a negative upper bound, so that the reader's
/// "negative UP without lower bound means lower = -inf" rule never fires.
fn bound_lines(w: &mut Writer, model: &MpsModel, j: usize) {
    let p = &model.problem;
    let (lb, ub) = (p.lb[j], p.ub[j]);
    let int = p.kinds[j] == VarKind::Integer;
    let col = &model.col_names[j];
    if !int && lb == 0.0 && ub == f64::INFINITY {
        return;
    }
    if lb == f64::NEG_INFINITY && ub == f64::INFINITY {
        w.bound("FR", col, None);
    } else if lb == ub {
        w.bound("FX", col, Some(lb));
    } else {
        if lb == f64::NEG_INFINITY {
            w.bound("MI", col, None);
        } else if lb != 0.0 || int || ub < 0.0 {
            w.bound("LO", col, Some(lb));
        }
        if ub != f64::INFINITY {
            w.bound("UP", col, Some(ub));
        } else if int {
            w.bound("PL", col, None);
        }
    }
}

fn row_out(l: f64, u: f64) -> Option<RowOut> {
    Some(if l == u {
        RowOut::E(l)
    } else if l == f64::NEG_INFINITY && u == f64::INFINITY {
        RowOut::Free
    } else if l == f64::NEG_INFINITY {
        RowOut::L(u)
    } else if u == f64::INFINITY {
        RowOut::G(l)
    } else {
        RowOut::Ranged(encode_range(l, u)?, l, u)
    })
}

/// The objective row's name; a fresh one if the model has none (no N row was read).
fn objective_name(model: &MpsModel) -> String {
    if !model.objective_name.is_empty() {
        return model.objective_name.clone();
    }
    let taken: BTreeSet<&str> = model.row_names.iter().map(String::as_str).collect();
    let mut k = 0usize;
    loop {
        let name = if k == 0 { String::from("obj") } else { format!("obj{k}") };
        if !taken.contains(name.as_str()) {
            return name;
        }
        k += 1;
    }
}

/// A marker name that is not a column name (other readers require that).
fn marker_name(cols: &[String], format: Format) -> Result<String, Error> {
    let taken: BTreeSet<&str> = cols.iter().map(String::as_str).collect();
    let mut k = 0usize;
    loop {
        let name = format!("MARK{k:04}");
        if !taken.contains(name.as_str()) {
            check_name(&name, "marker", format)?;
            return Ok(name);
        }
        k += 1;
    }
}

fn check_problem_name(name: &str) -> Result<(), Error> {
    if name.chars().any(char::is_control) || name.trim() != name {
        return Err(refuse(format!(
            "problem name {name:?} has control characters or leading/trailing whitespace"
        )));
    }
    Ok(())
}

/// Names must survive the reader: non-empty, no control characters, never the
/// marker keyword; free format has no whitespace, fixed format fits 8 characters
/// with inner spaces only.
fn check_name(name: &str, what: &str, format: Format) -> Result<(), Error> {
    if name.is_empty() {
        return Err(refuse(format!("a {what} name is empty")));
    }
    if name.chars().any(char::is_control) {
        return Err(refuse(format!("{what} name {name:?} contains control characters")));
    }
    if name == "'MARKER'" {
        return Err(refuse(format!("{what} name 'MARKER' is reserved for integer markers")));
    }
    match format {
        Format::Free => {
            if name.chars().any(char::is_whitespace) {
                return Err(refuse(format!("{what} name {name:?} contains whitespace, which free format cannot hold")));
            }
        }
        Format::Fixed => {
            let len = name.chars().count();
            if len > 8 {
                return Err(refuse(format!(
                    "{what} name {name:?} has {len} characters; fixed format allows at most 8 (use free format)"
                )));
            }
            if name.trim() != name || name.chars().any(|c| c.is_whitespace() && c != ' ') {
                return Err(refuse(format!(
                    "{what} name {name:?} has leading/trailing whitespace or a non-space blank, which fixed format loses"
                )));
            }
        }
    }
    Ok(())
}

fn unique<'a>(names: impl Iterator<Item = &'a String>, what: &str) -> Result<(), Error> {
    let mut seen = BTreeSet::new();
    for name in names {
        if !seen.insert(name.as_str()) {
            return Err(refuse(format!("{what} name '{name}' is used twice")));
        }
    }
    Ok(())
}

/// Line-by-line output in one format. Writing to a `String` cannot fail, so the
/// `fmt::Result`s are dropped.
struct Writer {
    out: String,
    format: Format,
}

impl Writer {
    fn raw(&mut self, line: &str) {
        self.out.push_str(line);
        self.out.push('\n');
    }

    fn row(&mut self, t: &str, name: &str) {
        let _ = writeln!(self.out, " {t:<2} {name}");
    }

    /// A (name, name, value) data line: COLUMNS, RHS, RANGES and QUADOBJ.
    fn entry(&mut self, a: &str, b: &str, v: f64) {
        let v = format_number(v);
        let _ = match self.format {
            Format::Free => writeln!(self.out, "    {a}  {b}  {v}"),
            Format::Fixed => writeln!(self.out, "    {a:<8}  {b:<8}  {v}"),
        };
    }

    fn marker(&mut self, name: &str, keyword: &str) {
        let _ = match self.format {
            Format::Free => writeln!(self.out, "    {name}  'MARKER'  {keyword}"),
            // The keyword goes in field 5 (column 40).
            Format::Fixed => writeln!(self.out, "    {name:<8}  'MARKER'                 {keyword}"),
        };
    }

    fn bound(&mut self, t: &str, col: &str, v: Option<f64>) {
        let line = match (self.format, v) {
            (Format::Free, Some(v)) => format!(" {t} {BOUND_SET}  {col}  {}", format_number(v)),
            (Format::Free, None) => format!(" {t} {BOUND_SET}  {col}"),
            (Format::Fixed, Some(v)) => format!(" {t:<2} {BOUND_SET:<8}  {col:<8}  {}", format_number(v)),
            (Format::Fixed, None) => format!(" {t:<2} {BOUND_SET:<8}  {col}"),
        };
        self.raw(&line);
    }
}
