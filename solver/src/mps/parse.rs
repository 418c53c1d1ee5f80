//! The MPS/QPS reader: one pass over the lines, then assembly of the problem.
//! The rules it follows are listed in the module docs of [`super`].

use alloc::{
    collections::BTreeMap,
    format,
    string::{String, ToString},
    vec,
    vec::Vec,
};

use super::fields::{fixed_fields, free_tokens, Columns};
use super::number::parse_number;
use super::{Format, MpsModel};
use crate::problem::csc_from_triplets;
use crate::{Error, QpProblem, VarKind};

/// Parse `text` in the given format.
pub(super) fn parse(text: &str, format: Format) -> Result<MpsModel, Error> {
    let mut p = Parser::new(format);
    let mut last = 0;
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        last = line_no;
        match p.line(raw) {
            Ok(Flow::Continue) => {}
            Ok(Flow::End) => return p.finish(line_no),
            Err(message) => return Err(Error::Parse { line: line_no, message }),
        }
    }
    Err(Error::Parse { line: last + 1, message: String::from("unexpected end of file: ENDATA is missing") })
}

enum Flow {
    Continue,
    End,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RowType {
    L,
    G,
    E,
    /// An N row other than the objective: a free row, −∞ < a'x < +∞.
    N,
}

/// What a name in the ROWS section refers to.
#[derive(Debug, Clone, Copy)]
enum RowRef {
    Objective,
    Constraint(usize),
}

/// Which triangle(s) a quadratic section lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum QuadKind {
    /// QUADOBJ / QSECTION: each off-diagonal pair once, in either triangle.
    OneTriangle,
    /// QMATRIX: the full matrix; both (i,j) and (j,i) are given and must agree.
    Full,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    Start,
    Name,
    ObjSense,
    ObjName,
    Rows,
    Columns,
    Rhs,
    Ranges,
    Bounds,
    Quad(QuadKind),
}

impl Section {
    /// Sections must appear in non-decreasing rank, each at most once.
    fn rank(self) -> u8 {
        match self {
            Section::Start => 0,
            Section::Name => 1,
            Section::ObjSense | Section::ObjName => 2,
            Section::Rows => 3,
            Section::Columns => 4,
            Section::Rhs | Section::Ranges | Section::Bounds | Section::Quad(_) => 5,
        }
    }

    fn bit(self) -> u16 {
        match self {
            Section::Start => 1,
            Section::Name => 1 << 1,
            Section::ObjSense => 1 << 2,
            Section::ObjName => 1 << 3,
            Section::Rows => 1 << 4,
            Section::Columns => 1 << 5,
            Section::Rhs => 1 << 6,
            Section::Ranges => 1 << 7,
            Section::Bounds => 1 << 8,
            // One quadratic objective section in total, whichever its spelling.
            Section::Quad(_) => 1 << 9,
        }
    }
}

/// A value with the line it came from, for errors found after the pass.
#[derive(Debug, Clone, Copy)]
struct At {
    value: f64,
    line: usize,
}

/// Bound types of the BOUNDS section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BoundType {
    Up,
    Lo,
    Fx,
    Fr,
    Mi,
    Pl,
    Bv,
    Li,
    Ui,
}

impl BoundType {
    fn parse(s: &str) -> Result<Self, String> {
        Ok(match s {
            "UP" => BoundType::Up,
            "LO" => BoundType::Lo,
            "FX" => BoundType::Fx,
            "FR" => BoundType::Fr,
            "MI" => BoundType::Mi,
            "PL" => BoundType::Pl,
            "BV" => BoundType::Bv,
            "LI" => BoundType::Li,
            "UI" => BoundType::Ui,
            "SC" => return Err(String::from("bound type SC (semi-continuous) is not supported")),
            other => {
                return Err(format!(
                    "bound type '{other}' is not supported (supported: UP, LO, FX, FR, MI, PL, BV, LI, UI)"
                ))
            }
        })
    }

    fn needs_value(self) -> bool {
        matches!(self, BoundType::Up | BoundType::Lo | BoundType::Fx | BoundType::Li | BoundType::Ui)
    }
}

struct Parser {
    format: Format,
    section: Section,
    seen: u16,
    /// Line number of the current line (for values checked after the pass).
    line_no: usize,

    name: String,
    maximize: bool,
    objsense_given: bool,
    /// Objective row requested by OBJNAME.
    objname: Option<String>,
    objective: Option<String>,

    rows: BTreeMap<String, RowRef>,
    row_names: Vec<String>,
    row_types: Vec<RowType>,
    /// Per row, 1 + the column of its latest entry: catches duplicate entries.
    row_last: Vec<usize>,

    cols: BTreeMap<String, usize>,
    col_names: Vec<String>,
    kinds: Vec<VarKind>,
    by_marker: Vec<bool>,
    q: Vec<f64>,
    q_given: Vec<bool>,
    a: Vec<(usize, usize, f64)>,
    current: Option<usize>,
    in_integer_block: bool,

    rhs: Vec<Option<At>>,
    obj_rhs: Option<At>,
    ranges: Vec<Option<At>>,
    rhs_set: Option<String>,
    range_set: Option<String>,
    bound_set: Option<String>,

    lb: Vec<f64>,
    ub: Vec<f64>,
    lb_given: Vec<bool>,
    ub_given: Vec<bool>,
    bound_line: Vec<usize>,

    quad_kind: QuadKind,
    /// Key: (row, col) for QMATRIX; (max, min) of the two indices otherwise.
    quad: BTreeMap<(usize, usize), At>,

    offsets: Vec<usize>,
}

impl Parser {
    fn new(format: Format) -> Self {
        Parser {
            format,
            section: Section::Start,
            seen: 0,
            line_no: 0,
            name: String::new(),
            maximize: false,
            objsense_given: false,
            objname: None,
            objective: None,
            rows: BTreeMap::new(),
            row_names: Vec::new(),
            row_types: Vec::new(),
            row_last: Vec::new(),
            cols: BTreeMap::new(),
            col_names: Vec::new(),
            kinds: Vec::new(),
            by_marker: Vec::new(),
            q: Vec::new(),
            q_given: Vec::new(),
            a: Vec::new(),
            current: None,
            in_integer_block: false,
            rhs: Vec::new(),
            obj_rhs: None,
            ranges: Vec::new(),
            rhs_set: None,
            range_set: None,
            bound_set: None,
            lb: Vec::new(),
            ub: Vec::new(),
            lb_given: Vec::new(),
            ub_given: Vec::new(),
            bound_line: Vec::new(),
            quad_kind: QuadKind::OneTriangle,
            quad: BTreeMap::new(),
            offsets: Vec::new(),
        }
    }

    fn line(&mut self, raw: &str) -> Result<Flow, String> {
        self.line_no += 1;
        let Some(first) = raw.chars().next() else { return Ok(Flow::Continue) };
        if first == '*' || raw.trim().is_empty() {
            return Ok(Flow::Continue);
        }
        if !first.is_whitespace() {
            return self.header(raw);
        }
        // The one value of OBJSENSE / OBJNAME is rarely column-aligned: take it as is.
        match self.section {
            Section::ObjSense => {
                let words: Vec<&str> = raw.split_whitespace().collect();
                return self.objsense(&words).map(|()| Flow::Continue);
            }
            Section::ObjName => return self.objname_value(raw.trim()).map(|()| Flow::Continue),
            _ => {}
        }
        match self.format {
            Format::Free => {
                let (t, k) = free_tokens(raw)?;
                self.data(&t[..k], None)
            }
            Format::Fixed => {
                let mut buf = core::mem::take(&mut self.offsets);
                let result = match fixed_fields(&Columns::new(raw, &mut buf)) {
                    Ok(f) => self.data(&[], Some(&f)),
                    Err(e) => Err(e),
                };
                self.offsets = buf;
                result
            }
        }
    }

    // ----- section headers -------------------------------------------------------

    fn header(&mut self, raw: &str) -> Result<Flow, String> {
        let mut words = raw.split_whitespace();
        let keyword = words.next().unwrap_or("");
        let rest = raw.get(keyword.len()..).unwrap_or("").trim();
        let args: Vec<&str> = words.collect();
        let next = match keyword {
            "NAME" => {
                self.name = rest.to_string();
                Section::Name
            }
            "OBJSENSE" | "OBJSENS" => Section::ObjSense,
            "OBJNAME" => Section::ObjName,
            "ROWS" => Section::Rows,
            "COLUMNS" => Section::Columns,
            "RHS" => Section::Rhs,
            "RANGES" => Section::Ranges,
            "BOUNDS" => Section::Bounds,
            "QUADOBJ" => Section::Quad(QuadKind::OneTriangle),
            "QSECTION" => Section::Quad(QuadKind::OneTriangle),
            "QMATRIX" => Section::Quad(QuadKind::Full),
            "ENDATA" => {
                self.leave_columns()?;
                return Ok(Flow::End);
            }
            "QCMATRIX" => return Err(String::from("quadratic constraints (QCMATRIX) are not supported")),
            other => return Err(format!("unknown section '{other}'")),
        };
        let takes_args = matches!(next, Section::Name | Section::ObjSense | Section::ObjName)
            || keyword == "QSECTION";
        if !takes_args && !args.is_empty() {
            return Err(format!("unexpected text '{}' after section header {keyword}", args.join(" ")));
        }
        if self.seen & next.bit() != 0 {
            return Err(format!("section {keyword} appears twice"));
        }
        if next.rank() < self.section.rank() {
            return Err(format!("section {keyword} is out of order"));
        }
        if next == Section::Columns && self.seen & Section::Rows.bit() == 0 {
            return Err(String::from("COLUMNS before ROWS"));
        }
        if self.section == Section::Columns {
            self.leave_columns()?;
        }
        self.seen |= next.bit();
        self.section = next;
        match next {
            Section::ObjSense if !args.is_empty() => self.objsense(&args)?,
            Section::ObjName if !args.is_empty() => self.objname_value(rest)?,
            Section::Quad(QuadKind::OneTriangle) if keyword == "QSECTION" => {
                if let Some(row) = args.first() {
                    if args.len() > 1 || Some(*row) != self.objective.as_deref() {
                        return Err(format!(
                            "QSECTION for row '{}' is a quadratic constraint, which is not supported",
                            args.join(" ")
                        ));
                    }
                }
            }
            _ => {}
        }
        if let Section::Quad(kind) = next {
            self.quad_kind = kind;
        }
        Ok(Flow::Continue)
    }

    fn leave_columns(&mut self) -> Result<(), String> {
        if self.in_integer_block {
            return Err(String::from("'INTORG' marker is not closed by 'INTEND' before the end of COLUMNS"));
        }
        Ok(())
    }

    fn objsense(&mut self, args: &[&str]) -> Result<(), String> {
        if self.objsense_given {
            return Err(String::from("OBJSENSE is given twice"));
        }
        let [word] = args else { return Err(format!("OBJSENSE expects one word, found '{}'", args.join(" "))) };
        self.maximize = match word.to_ascii_uppercase().as_str() {
            "MIN" | "MINIMIZE" | "MINIMISE" => false,
            "MAX" | "MAXIMIZE" | "MAXIMISE" => true,
            _ => return Err(format!("OBJSENSE must be MIN or MAX, found '{word}'")),
        };
        self.objsense_given = true;
        Ok(())
    }

    fn objname_value(&mut self, name: &str) -> Result<(), String> {
        if self.objname.is_some() {
            return Err(String::from("OBJNAME is given twice"));
        }
        if name.is_empty() || (self.format == Format::Free && name.split_whitespace().nth(1).is_some()) {
            return Err(format!("OBJNAME expects one row name, found '{name}'"));
        }
        self.objname = Some(name.to_string());
        Ok(())
    }

    // ----- data lines ------------------------------------------------------------

    /// A data line: `tokens` (free format) or `fixed` fields.
    fn data(&mut self, tokens: &[&str], fixed: Option<&[&str; 6]>) -> Result<Flow, String> {
        match self.section {
            Section::Start | Section::Name => return Err(String::from("data line outside of any section")),
            // Handled in `line`, by whitespace in both formats.
            Section::ObjSense | Section::ObjName => {}
            Section::Rows => {
                let (kind, name) = match fixed {
                    Some(f) => {
                        blank(f, &[2, 3, 4, 5])?;
                        (f[0], f[1])
                    }
                    None => match tokens {
                        [kind, name] => (*kind, *name),
                        _ => return Err(format!("a ROWS line needs a type and a name, found {} fields", tokens.len())),
                    },
                };
                self.row(kind, name)?;
            }
            Section::Columns => self.columns_line(tokens, fixed)?,
            Section::Rhs | Section::Ranges => self.rhs_line(tokens, fixed)?,
            Section::Bounds => self.bounds_line(tokens, fixed)?,
            Section::Quad(_) => {
                let (c1, c2, v) = match fixed {
                    Some(f) => {
                        blank(f, &[0, 4, 5])?;
                        (f[1], f[2], f[3])
                    }
                    None => match tokens {
                        [c1, c2, v] => (*c1, *c2, *v),
                        _ => {
                            return Err(format!(
                                "a quadratic-objective line needs two columns and a value, found {} fields",
                                tokens.len()
                            ))
                        }
                    },
                };
                self.quad_entry(c1, c2, v)?;
            }
        }
        Ok(Flow::Continue)
    }

    fn row(&mut self, kind: &str, name: &str) -> Result<(), String> {
        if name.is_empty() {
            return Err(String::from("row name is missing"));
        }
        if self.rows.contains_key(name) {
            return Err(format!("row '{name}' is declared twice"));
        }
        let t = match kind {
            "N" | "n" => RowType::N,
            "L" | "l" => RowType::L,
            "G" | "g" => RowType::G,
            "E" | "e" => RowType::E,
            other => return Err(format!("row type '{other}' of row '{name}' is not N, L, G or E")),
        };
        let objective = t == RowType::N && self.objective.is_none() && self.objname.as_deref().is_none_or(|o| o == name);
        let r = match t {
            _ if objective => {
                self.objective = Some(name.to_string());
                RowRef::Objective
            }
            t => {
                if t != RowType::N && self.objname.as_deref() == Some(name) {
                    return Err(format!("OBJNAME names row '{name}', which is not an N row"));
                }
                self.row_names.push(name.to_string());
                self.row_types.push(t);
                self.row_last.push(0);
                self.rhs.push(None);
                self.ranges.push(None);
                RowRef::Constraint(self.row_names.len() - 1)
            }
        };
        self.rows.insert(name.to_string(), r);
        Ok(())
    }

    fn row_ref(&self, name: &str) -> Result<RowRef, String> {
        match self.rows.get(name) {
            Some(r) => Ok(*r),
            None if name.is_empty() => Err(String::from("row name is missing")),
            None => Err(format!("unknown row '{name}'")),
        }
    }

    fn col_index(&self, name: &str) -> Result<usize, String> {
        match self.cols.get(name) {
            Some(&j) => Ok(j),
            None if name.is_empty() => Err(String::from("column name is missing")),
            None => Err(format!("unknown column '{name}'")),
        }
    }

    fn columns_line(&mut self, tokens: &[&str], fixed: Option<&[&str; 6]>) -> Result<(), String> {
        // Integer markers first: field 3 is 'MARKER'.
        let marker = match fixed {
            Some(f) if f[2] == "'MARKER'" => {
                blank(f, &[0])?;
                Some(match (f[3], f[4], f[5]) {
                    (k, "", "") | ("", k, "") => k,
                    _ => return Err(String::from("a MARKER line needs exactly one keyword after 'MARKER'")),
                })
            }
            None if tokens.get(1) == Some(&"'MARKER'") => match tokens {
                [_, _, k] => Some(*k),
                _ => return Err(String::from("a MARKER line needs a name, 'MARKER' and one keyword")),
            },
            _ => None,
        };
        if let Some(keyword) = marker {
            return self.marker(keyword);
        }
        let (col, pairs) = match fixed {
            Some(f) => {
                blank(f, &[0])?;
                (f[1], pairs_fixed(f)?)
            }
            None => match tokens {
                [c, r, v] => (*c, [(*r, *v), ("", "")]),
                [c, r1, v1, r2, v2] => (*c, [(*r1, *v1), (*r2, *v2)]),
                _ => {
                    return Err(format!(
                        "a COLUMNS line needs a column and one or two (row, value) pairs, found {} fields",
                        tokens.len()
                    ))
                }
            },
        };
        let j = self.column(col)?;
        for (row, value) in pairs {
            if row.is_empty() && value.is_empty() {
                continue;
            }
            let r = self.row_ref(row)?;
            let v = parse_number(value)?;
            if !v.is_finite() {
                return Err(format!("coefficient of column '{col}' in row '{row}' is {v}; it must be finite"));
            }
            match r {
                RowRef::Objective => {
                    if core::mem::replace(&mut self.q_given[j], true) {
                        return Err(format!("duplicate entry for column '{col}' in objective row '{row}'"));
                    }
                    self.q[j] = v;
                }
                RowRef::Constraint(i) => {
                    if core::mem::replace(&mut self.row_last[i], j + 1) == j + 1 {
                        return Err(format!("duplicate entry for column '{col}' in row '{row}'"));
                    }
                    self.a.push((i, j, v));
                }
            }
        }
        Ok(())
    }

    fn marker(&mut self, keyword: &str) -> Result<(), String> {
        match keyword {
            "'INTORG'" if self.in_integer_block => Err(String::from("'INTORG' marker inside an integer block")),
            "'INTORG'" => {
                self.in_integer_block = true;
                Ok(())
            }
            "'INTEND'" if !self.in_integer_block => Err(String::from("'INTEND' marker without 'INTORG'")),
            "'INTEND'" => {
                self.in_integer_block = false;
                Ok(())
            }
            other => Err(format!("unknown MARKER keyword '{other}' (expected 'INTORG' or 'INTEND')")),
        }
    }

    /// Index of the column named `name`, declaring it if it is new.
    fn column(&mut self, name: &str) -> Result<usize, String> {
        if let Some(j) = self.current {
            if self.col_names.get(j).is_some_and(|c| c == name) {
                return Ok(j);
            }
        }
        if name.is_empty() {
            return Err(String::from("column name is missing"));
        }
        if self.cols.contains_key(name) {
            return Err(format!("column '{name}' appears again after other columns; its entries must be contiguous"));
        }
        let j = self.col_names.len();
        self.cols.insert(name.to_string(), j);
        self.col_names.push(name.to_string());
        let int = self.in_integer_block;
        self.kinds.push(if int { VarKind::Integer } else { VarKind::Continuous });
        self.by_marker.push(int);
        self.q.push(0.0);
        self.q_given.push(false);
        self.lb.push(0.0);
        self.ub.push(f64::INFINITY);
        self.lb_given.push(false);
        self.ub_given.push(false);
        self.bound_line.push(0);
        self.current = Some(j);
        Ok(j)
    }

    fn rhs_line(&mut self, tokens: &[&str], fixed: Option<&[&str; 6]>) -> Result<(), String> {
        let what = if self.section == Section::Rhs { "RHS" } else { "RANGES" };
        let (set, pairs) = match fixed {
            Some(f) => {
                blank(f, &[0])?;
                (f[1], pairs_fixed(f)?)
            }
            // Free format: an even count means the set name is omitted.
            None => match tokens {
                [r, v] => ("", [(*r, *v), ("", "")]),
                [s, r, v] => (*s, [(*r, *v), ("", "")]),
                [r1, v1, r2, v2] => ("", [(*r1, *v1), (*r2, *v2)]),
                [s, r1, v1, r2, v2] => (*s, [(*r1, *v1), (*r2, *v2)]),
                _ => return Err(format!("a {what} line needs an optional set name and (row, value) pairs, found {} fields", tokens.len())),
            },
        };
        let slot = if self.section == Section::Rhs { &mut self.rhs_set } else { &mut self.range_set };
        check_set(slot, set, what)?;
        for (row, value) in pairs {
            if row.is_empty() && value.is_empty() {
                continue;
            }
            let r = self.row_ref(row)?;
            let v = parse_number(value)?;
            let at = At { value: v, line: self.line_no };
            match (self.section, r) {
                (Section::Ranges, RowRef::Objective) => {}
                (_, RowRef::Objective) => {
                    if !v.is_finite() {
                        return Err(format!("RHS of objective row '{row}' is {v}; the objective constant must be finite"));
                    }
                    if self.obj_rhs.replace(at).is_some() {
                        return Err(format!("duplicate RHS entry for objective row '{row}'"));
                    }
                }
                (Section::Rhs, RowRef::Constraint(i)) => {
                    if self.rhs.get_mut(i).and_then(|s| s.replace(at)).is_some() {
                        return Err(format!("duplicate RHS entry for row '{row}'"));
                    }
                }
                (_, RowRef::Constraint(i)) => {
                    if self.ranges.get_mut(i).and_then(|s| s.replace(at)).is_some() {
                        return Err(format!("duplicate RANGES entry for row '{row}'"));
                    }
                }
            }
        }
        Ok(())
    }

    fn bounds_line(&mut self, tokens: &[&str], fixed: Option<&[&str; 6]>) -> Result<(), String> {
        let (kind, set, col, value) = match fixed {
            Some(f) => {
                blank(f, &[4, 5])?;
                let kind = BoundType::parse(f[0])?;
                (kind, f[1], f[2], f[3])
            }
            None => {
                let Some(first) = tokens.first() else { return Err(String::from("empty BOUNDS line")) };
                let kind = BoundType::parse(first)?;
                let shape = match (kind.needs_value(), tokens) {
                    (true, [_, s, c, v]) => (*s, *c, *v),
                    (true, [_, c, v]) => ("", *c, *v),
                    // BV with three fields: "BV col value" or "BV set col".
                    (false, [_, a, b]) if kind == BoundType::Bv && self.cols.contains_key(*a) && parse_number(b).is_ok() => {
                        ("", *a, *b)
                    }
                    (false, [_, s, c]) => (*s, *c, ""),
                    (false, [_, c]) => ("", *c, ""),
                    (false, [_, s, c, v]) => (*s, *c, *v),
                    _ => return Err(format!("malformed BOUNDS line for bound type {first} ({} fields)", tokens.len())),
                };
                (kind, shape.0, shape.1, shape.2)
            }
        };
        check_set(&mut self.bound_set, set, "BOUNDS")?;
        let j = self.col_index(col)?;
        let v = if kind.needs_value() {
            if value.is_empty() {
                return Err(format!("bound type {kind:?} for column '{col}' needs a value"));
            }
            parse_number(value)?
        } else {
            // A value given with FR/MI/PL/BV is ignored, but it must be a number.
            if !value.is_empty() {
                parse_number(value)?;
            }
            0.0
        };
        self.apply_bound(j, kind, v);
        Ok(())
    }

    fn apply_bound(&mut self, j: usize, kind: BoundType, v: f64) {
        let (Some(lb), Some(ub), Some(lb_given), Some(ub_given), Some(line), Some(k)) = (
            self.lb.get_mut(j),
            self.ub.get_mut(j),
            self.lb_given.get_mut(j),
            self.ub_given.get_mut(j),
            self.bound_line.get_mut(j),
            self.kinds.get_mut(j),
        ) else {
            return;
        };
        *line = self.line_no;
        match kind {
            BoundType::Up | BoundType::Ui => {
                // CPLEX: a negative upper bound on a column without an explicit lower
                // bound makes the lower bound -inf (an upper bound of 0 keeps it at 0).
                if v < 0.0 && !*lb_given {
                    *lb = f64::NEG_INFINITY;
                }
                *ub = v;
                *ub_given = true;
            }
            BoundType::Lo | BoundType::Li => {
                *lb = v;
                *lb_given = true;
            }
            BoundType::Fx => {
                *lb = v;
                *ub = v;
                *lb_given = true;
                *ub_given = true;
            }
            BoundType::Fr => {
                *lb = f64::NEG_INFINITY;
                *ub = f64::INFINITY;
                *lb_given = true;
                *ub_given = true;
            }
            BoundType::Mi => {
                *lb = f64::NEG_INFINITY;
                *lb_given = true;
            }
            BoundType::Pl => {
                *ub = f64::INFINITY;
                *ub_given = true;
            }
            BoundType::Bv => {
                *lb = 0.0;
                *ub = 1.0;
                *lb_given = true;
                *ub_given = true;
            }
        }
        if matches!(kind, BoundType::Bv | BoundType::Li | BoundType::Ui) {
            *k = VarKind::Integer;
        }
    }

    fn quad_entry(&mut self, c1: &str, c2: &str, value: &str) -> Result<(), String> {
        let i = self.col_index(c1)?;
        let j = self.col_index(c2)?;
        let v = parse_number(value)?;
        if !v.is_finite() {
            return Err(format!("quadratic coefficient ({c1}, {c2}) is {v}; it must be finite"));
        }
        let key = match self.quad_kind {
            QuadKind::Full => (i, j),
            QuadKind::OneTriangle => (i.max(j), i.min(j)),
        };
        if self.quad.insert(key, At { value: v, line: self.line_no }).is_some() {
            return Err(match self.quad_kind {
                QuadKind::Full => format!("duplicate QMATRIX entry ({c1}, {c2})"),
                QuadKind::OneTriangle => format!(
                    "duplicate quadratic entry ({c1}, {c2}): an off-diagonal pair is listed once, in one triangle (use QMATRIX for both triangles)"
                ),
            });
        }
        Ok(())
    }

    // ----- assembly --------------------------------------------------------------

    fn finish(self, end_line: usize) -> Result<MpsModel, Error> {
        let perr = |line: usize, message: String| Error::Parse { line, message };
        if let Some(o) = &self.objname {
            if self.objective.as_deref() != Some(o.as_str()) {
                return Err(perr(end_line, format!("OBJNAME row '{o}' is not declared in ROWS")));
            }
        }
        let n = self.col_names.len();
        let m = self.row_names.len();

        // Row bounds from type, RHS and RANGES.
        let mut l = vec![0.0; m];
        let mut u = vec![0.0; m];
        for i in 0..m {
            let rhs = self.rhs[i].map_or(0.0, |a| a.value);
            let (lo, hi) = match (self.row_types[i], self.ranges[i].map(|a| a.value)) {
                (RowType::L, None) => (f64::NEG_INFINITY, rhs),
                (RowType::G, None) => (rhs, f64::INFINITY),
                (RowType::E, None) => (rhs, rhs),
                (RowType::L, Some(r)) => (rhs - r.abs(), rhs),
                (RowType::G, Some(r)) => (rhs, rhs + r.abs()),
                (RowType::E, Some(r)) if r >= 0.0 => (rhs, rhs + r),
                (RowType::E, Some(r)) => (rhs + r, rhs),
                (RowType::N, _) => (f64::NEG_INFINITY, f64::INFINITY),
            };
            if !bounds_ok(lo, hi) {
                let line = self.rhs[i].map_or(0, |a| a.line).max(self.ranges[i].map_or(0, |a| a.line));
                return Err(perr(line.max(1), format!("row '{}' gets invalid bounds [{lo}, {hi}]", self.row_names[i])));
            }
            l[i] = lo;
            u[i] = hi;
        }

        // Column bounds: marker integers with no BOUNDS record are binary (CPLEX).
        let lb = self.lb;
        let mut ub = self.ub;
        for j in 0..n {
            if self.by_marker[j] && !self.lb_given[j] && !self.ub_given[j] {
                ub[j] = 1.0;
            }
            if !bounds_ok(lb[j], ub[j]) {
                return Err(perr(
                    self.bound_line[j].max(1),
                    format!("column '{}' gets invalid bounds [{}, {}]", self.col_names[j], lb[j], ub[j]),
                ));
            }
        }

        // P from the quadratic section.
        let mut p_trip = Vec::with_capacity(2 * self.quad.len());
        for (&(i, j), at) in &self.quad {
            if self.quad_kind == QuadKind::Full && i != j {
                let mirror = self.quad.get(&(j, i)).map(|a| a.value);
                if mirror != Some(at.value) {
                    let msg = match mirror {
                        None => format!(
                            "QMATRIX entry ({}, {}) has no mirror entry ({}, {}); QMATRIX lists both triangles",
                            self.col_names[i], self.col_names[j], self.col_names[j], self.col_names[i]
                        ),
                        Some(mv) => format!(
                            "QMATRIX is not symmetric: ({}, {}) = {} but ({}, {}) = {mv}",
                            self.col_names[i], self.col_names[j], at.value, self.col_names[j], self.col_names[i]
                        ),
                    };
                    return Err(perr(at.line, msg));
                }
            }
            p_trip.push((i, j, at.value));
            if self.quad_kind == QuadKind::OneTriangle && i != j {
                p_trip.push((j, i, at.value));
            }
        }

        let mut q = self.q;
        let mut c0 = self.obj_rhs.map_or(0.0, |a| -a.value);
        if self.maximize {
            // Stored as the equivalent minimisation: negate the whole objective.
            q.iter_mut().for_each(|v| *v = -*v);
            p_trip.iter_mut().for_each(|t| t.2 = -t.2);
            c0 = -c0;
        }
        let build = |e: Error| perr(end_line, format!("cannot build the problem: {e}"));
        let p = csc_from_triplets(n, n, &p_trip).map_err(build)?;
        let a = csc_from_triplets(m, n, &self.a).map_err(build)?;
        let problem = QpProblem { p, q, c0, a, l, u, lb, ub, kinds: self.kinds };
        problem.validate().map_err(|e| perr(end_line, format!("the parsed problem is invalid: {e}")))?;
        Ok(MpsModel {
            name: self.name,
            objective_name: self.objective.unwrap_or_default(),
            col_names: self.col_names,
            row_names: self.row_names,
            maximize: self.maximize,
            problem,
        })
    }
}

fn bounds_ok(lo: f64, hi: f64) -> bool {
    lo <= hi && lo != f64::INFINITY && hi != f64::NEG_INFINITY
}

/// The first set name of a section is the one used; a different later one is an
/// error rather than silently ignored. A blank set name goes with any set.
fn check_set(slot: &mut Option<String>, set: &str, what: &str) -> Result<(), String> {
    if set.is_empty() {
        return Ok(());
    }
    match slot {
        None => {
            *slot = Some(set.to_string());
            Ok(())
        }
        Some(first) if first == set => Ok(()),
        Some(first) => Err(format!(
            "{what} set '{set}' differs from the first {what} set '{first}'; only one {what} set is supported"
        )),
    }
}

/// Fields that must be blank on this kind of line.
fn blank(f: &[&str; 6], which: &[usize]) -> Result<(), String> {
    for &k in which {
        if let Some(s) = f.get(k).filter(|s| !s.is_empty()) {
            return Err(format!("unexpected text '{s}' in field {}", k + 1));
        }
    }
    Ok(())
}

/// The (name, value) pairs in fields 3-4 and 5-6 of a fixed-format line.
fn pairs_fixed<'a>(f: &[&'a str; 6]) -> Result<[(&'a str, &'a str); 2], String> {
    if f[2].is_empty() || f[3].is_empty() {
        return Err(String::from("fields 3 and 4 (a name and a value) are required"));
    }
    if f[4].is_empty() != f[5].is_empty() {
        return Err(String::from("fields 5 and 6 must be given together"));
    }
    Ok([(f[2], f[3]), (f[4], f[5])])
}
