//! Focused tests of the MPS reader's rules and the writer's refusals.

mod mps_common;

use mps_common::{dense, same_model};
use solver::mps::{parse_auto, parse_str, write_string, Format, MpsModel};
use solver::{Error, VarKind};

const INF: f64 = f64::INFINITY;

fn free(text: &str) -> MpsModel {
    match parse_str(text, Format::Free) {
        Ok(m) => m,
        Err(e) => panic!("parse failed: {e}\n{text}"),
    }
}

/// The parse error's (line, message).
fn err(text: &str, format: Format) -> (usize, String) {
    match parse_str(text, format) {
        Ok(_) => panic!("expected an error for\n{text}"),
        Err(Error::Parse { line, message }) => (line, message),
        Err(e) => panic!("expected a parse error, got {e:?}"),
    }
}

/// A one-column model with the given BOUNDS lines (and optional integer markers).
fn with_bounds(bounds: &str, integer: bool) -> MpsModel {
    let (a, b) = if integer { (" M 'MARKER' 'INTORG'\n", " M2 'MARKER' 'INTEND'\n") } else { ("", "") };
    free(&format!("NAME t\nROWS\n N obj\nCOLUMNS\n{a} x obj 1\n{b}BOUNDS\n{bounds}ENDATA\n"))
}

fn col_bounds(bounds: &str, integer: bool) -> (f64, f64) {
    let m = with_bounds(bounds, integer);
    (m.problem.lb[0], m.problem.ub[0])
}

#[test]
fn every_bound_type() {
    assert_eq!(col_bounds("", false), (0.0, INF));
    assert_eq!(col_bounds(" UP B x 4\n", false), (0.0, 4.0));
    assert_eq!(col_bounds(" LO B x -2\n", false), (-2.0, INF));
    assert_eq!(col_bounds(" FX B x 3.5\n", false), (3.5, 3.5));
    assert_eq!(col_bounds(" FR B x\n", false), (-INF, INF));
    assert_eq!(col_bounds(" MI B x\n", false), (-INF, INF));
    assert_eq!(col_bounds(" UP B x 4\n MI B x\n", false), (-INF, 4.0));
    assert_eq!(col_bounds(" UP B x 4\n PL B x\n", false), (0.0, INF));
    assert_eq!(col_bounds(" LO B x 1\n UP B x Inf\n", false), (1.0, INF));
    // Later records override earlier ones.
    assert_eq!(col_bounds(" FX B x 3\n LO B x 1\n", false), (1.0, 3.0));
    // Without a set name (free format).
    assert_eq!(col_bounds(" UP x 4\n FR x\n LO x -1\n", false), (-1.0, INF));
}

#[test]
fn integer_bound_types_make_the_column_integer() {
    for (line, want) in [(" BV B x\n", (0.0, 1.0)), (" LI B x 2\n", (2.0, INF)), (" UI B x 7\n", (0.0, 7.0))] {
        let m = with_bounds(line, false);
        assert_eq!(m.problem.kinds, vec![VarKind::Integer], "{line}");
        assert_eq!((m.problem.lb[0], m.problem.ub[0]), want, "{line}");
    }
    assert_eq!(with_bounds(" UP B x 7\n", false).problem.kinds, vec![VarKind::Continuous]);
    // BV with a value, with and without a set name.
    assert_eq!(col_bounds(" BV B x 1\n", false), (0.0, 1.0));
    assert_eq!(col_bounds(" BV x 1\n", false), (0.0, 1.0));
}

#[test]
fn negative_upper_bound_without_lower_bound_frees_the_lower_bound() {
    // CPLEX rule: UP < 0 with no lower bound given -> lower = -inf.
    assert_eq!(col_bounds(" UP B x -3\n", false), (-INF, -3.0));
    assert_eq!(col_bounds(" UI B x -3\n", false), (-INF, -3.0));
    // UP = 0 keeps the lower bound 0.
    assert_eq!(col_bounds(" UP B x 0\n", false), (0.0, 0.0));
    // An explicit lower bound given first is kept.
    assert_eq!(col_bounds(" LO B x -5\n UP B x -3\n", false), (-5.0, -3.0));
    // A lower bound given afterwards overrides.
    assert_eq!(col_bounds(" UP B x -3\n LO B x -4\n", false), (-4.0, -3.0));
    // LO 0 before a negative UP is a contradiction, reported at the UP line.
    let (line, msg) = err("ROWS\n N obj\nCOLUMNS\n x obj 1\nBOUNDS\n LO B x 0\n UP B x -3\nENDATA\n", Format::Free);
    assert_eq!(line, 7);
    assert!(msg.contains("column 'x'") && msg.contains("invalid bounds"), "{msg}");
}

#[test]
fn marker_integers_default_to_binary() {
    let m = with_bounds("", true);
    assert_eq!(m.problem.kinds, vec![VarKind::Integer]);
    assert_eq!((m.problem.lb[0], m.problem.ub[0]), (0.0, 1.0));
    // Any bound record: the other side keeps the continuous default.
    assert_eq!(col_bounds(" UP B x 10\n", true), (0.0, 10.0));
    assert_eq!(col_bounds(" LO B x 2\n", true), (2.0, INF));
    assert_eq!(col_bounds(" MI B x\n", true), (-INF, INF));
    assert_eq!(col_bounds(" UP B x -1\n", true), (-INF, -1.0));
}

#[test]
fn markers_cover_only_their_block() {
    let m = free(
        "ROWS\n N obj\n L c\nCOLUMNS\n a c 1\n MARKER 'MARKER' 'INTORG'\n b c 1\n d c 1\n MARKER 'MARKER' 'INTEND'\n e c 1\nENDATA\n",
    );
    use VarKind::{Continuous as C, Integer as I};
    assert_eq!(m.problem.kinds, vec![C, I, I, C]);
    assert_eq!(m.col_names, ["a", "b", "d", "e"]);
    // Fixed format, keyword in field 5.
    let fixed = "ROWS\n N  obj\n L  c\nCOLUMNS\n    MARKER    'MARKER'                 'INTORG'\n    x         c         1\n    MARKER    'MARKER'                 'INTEND'\nENDATA\n";
    let m = parse_str(fixed, Format::Fixed).unwrap();
    assert_eq!(m.problem.kinds, vec![I]);
    let (line, msg) = err("ROWS\n N obj\nCOLUMNS\n M 'MARKER' 'INTORG'\n x obj 1\nRHS\nENDATA\n", Format::Free);
    assert_eq!(line, 6);
    assert!(msg.contains("INTEND"), "{msg}");
    let (line, msg) = err("ROWS\n N obj\nCOLUMNS\n M 'MARKER' 'INTEND'\nENDATA\n", Format::Free);
    assert_eq!((line, msg.contains("without 'INTORG'")), (4, true), "{msg}");
    let (line, msg) = err("ROWS\n N obj\nCOLUMNS\n M 'MARKER' 'SOSORG'\nENDATA\n", Format::Free);
    assert_eq!((line, msg.contains("'SOSORG'")), (4, true), "{msg}");
}

#[test]
fn unsupported_bound_types_are_named() {
    let (line, msg) = err("ROWS\n N obj\nCOLUMNS\n x obj 1\nBOUNDS\n SC B x 4\nENDATA\n", Format::Free);
    assert_eq!(line, 6);
    assert!(msg.contains("SC") && msg.contains("semi-continuous"), "{msg}");
    let (_, msg) = err("ROWS\n N obj\nCOLUMNS\n x obj 1\nBOUNDS\n XX B x 4\nENDATA\n", Format::Free);
    assert!(msg.contains("'XX'"), "{msg}");
}

/// Row bounds of a one-row model of the given type, RHS and range.
fn row_bounds(t: &str, rhs: f64, range: Option<f64>) -> (f64, f64) {
    let ranges = range.map_or(String::new(), |r| format!("RANGES\n R c {r}\n"));
    let m = free(&format!("ROWS\n N obj\n {t} c\nCOLUMNS\n x c 1\nRHS\n B c {rhs}\n{ranges}ENDATA\n"));
    (m.problem.l[0], m.problem.u[0])
}

#[test]
fn ranges_sign_rules() {
    assert_eq!(row_bounds("L", 5.0, None), (-INF, 5.0));
    assert_eq!(row_bounds("G", 5.0, None), (5.0, INF));
    assert_eq!(row_bounds("E", 5.0, None), (5.0, 5.0));
    for r in [2.0, -2.0] {
        assert_eq!(row_bounds("L", 5.0, Some(r)), (3.0, 5.0), "L with R = {r}");
        assert_eq!(row_bounds("G", 5.0, Some(r)), (5.0, 7.0), "G with R = {r}");
    }
    assert_eq!(row_bounds("E", 5.0, Some(2.0)), (5.0, 7.0));
    assert_eq!(row_bounds("E", 5.0, Some(-2.0)), (3.0, 5.0));
    assert_eq!(row_bounds("E", 5.0, Some(0.0)), (5.0, 5.0));
    // Infinite RHS: a free row.
    assert_eq!(row_bounds("L", INF, None), (-INF, INF));
}

#[test]
fn rhs_defaults_and_objective_constant() {
    let m = free("ROWS\n N obj\n G c\n E d\nCOLUMNS\n x c 1 d 2\nRHS\n RHS obj 7.5\nENDATA\n");
    assert_eq!(m.problem.c0, -7.5);
    assert_eq!((m.problem.l.clone(), m.problem.u.clone()), (vec![0.0, 0.0], vec![INF, 0.0]));
    let (line, msg) = err("ROWS\n N obj\nCOLUMNS\n x obj 1\nRHS\n RHS obj Inf\nENDATA\n", Format::Free);
    assert_eq!(line, 6);
    assert!(msg.contains("objective constant"), "{msg}");
    let (line, msg) = err("ROWS\n N obj\n E c\nCOLUMNS\n x c 1\nRHS\n RHS c Inf\nENDATA\n", Format::Free);
    assert_eq!(line, 7);
    assert!(msg.contains("row 'c'"), "{msg}");
}

const SMALL_QP: &str = "NAME small\nROWS\n N obj\n L c\nCOLUMNS\n x obj 1 c 1\n y obj -2 c 1\nRHS\n RHS c 4\n RHS obj 3\n";

#[test]
fn objsense_max_negates_the_objective() {
    let body = format!("{SMALL_QP}QUADOBJ\n x x 2\n x y 1\nENDATA\n");
    let min = free(&body);
    for header in ["OBJSENSE\n    MAX\n", "OBJSENSE MAX\n", "OBJSENSE\n MAXIMIZE\n"] {
        let text = body.replacen("ROWS\n", &format!("{header}ROWS\n"), 1);
        let max = free(&text);
        assert!(max.maximize, "{header}");
        assert_eq!(max.problem.q, vec![-1.0, 2.0]);
        assert_eq!(max.problem.c0, 3.0);
        assert_eq!(dense(&max.problem.p), vec![vec![-2.0, -1.0], vec![-1.0, 0.0]]);
        assert_eq!(min.problem.c0, -3.0);
        // The writer restores the file's objective and sense.
        for f in [Format::Free, Format::Fixed] {
            let back = parse_str(&write_string(&max, f).unwrap(), f).unwrap();
            same_model(&max, &back).unwrap();
        }
    }
    let min2 = free(&body.replacen("ROWS\n", "OBJSENSE\n    MIN\nROWS\n", 1));
    assert!(!min2.maximize);
    same_model(&min, &min2).unwrap();
    let (line, msg) = err(&body.replacen("ROWS\n", "OBJSENSE\n    UP\nROWS\n", 1), Format::Free);
    assert_eq!((line, msg.contains("'UP'")), (3, true), "{msg}");
}

#[test]
fn quadobj_and_qmatrix_give_the_same_p() {
    let quadobj = free(&format!("{SMALL_QP}QUADOBJ\n x x 2\n y x 1.5\n y y 4\nENDATA\n"));
    let upper = free(&format!("{SMALL_QP}QUADOBJ\n x x 2\n x y 1.5\n y y 4\nENDATA\n"));
    let qsection = free(&format!("{SMALL_QP}QSECTION obj\n x x 2\n x y 1.5\n y y 4\nENDATA\n"));
    let qmatrix = free(&format!("{SMALL_QP}QMATRIX\n x x 2\n x y 1.5\n y x 1.5\n y y 4\nENDATA\n"));
    let want = vec![vec![2.0, 1.5], vec![1.5, 4.0]];
    for m in [&quadobj, &upper, &qsection, &qmatrix] {
        assert_eq!(dense(&m.problem.p), want);
        m.problem.validate().unwrap();
    }
    // QUADOBJ listing both triangles is a duplicate.
    let (line, msg) = err(&format!("{SMALL_QP}QUADOBJ\n x y 1.5\n y x 1.5\nENDATA\n"), Format::Free);
    assert_eq!(line, 13);
    assert!(msg.contains("duplicate") && msg.contains("QMATRIX"), "{msg}");
    // QMATRIX missing a mirror, or with a different mirror.
    let (line, msg) = err(&format!("{SMALL_QP}QMATRIX\n x x 2\n x y 1.5\nENDATA\n"), Format::Free);
    assert_eq!(line, 13);
    assert!(msg.contains("no mirror"), "{msg}");
    let (line, msg) = err(&format!("{SMALL_QP}QMATRIX\n x y 1.5\n y x 1.25\nENDATA\n"), Format::Free);
    assert!(line == 12 || line == 13, "{line}");
    assert!(msg.contains("not symmetric"), "{msg}");
    // A QSECTION for a constraint row is a quadratic constraint.
    let (line, msg) = err(&format!("{SMALL_QP}QSECTION c\n x x 1\nENDATA\n"), Format::Free);
    assert_eq!((line, msg.contains("quadratic constraint")), (11, true), "{msg}");
    let (_, msg) = err(&format!("{SMALL_QP}QCMATRIX c\n x x 1\nENDATA\n"), Format::Free);
    assert!(msg.contains("QCMATRIX"), "{msg}");
    // Only one quadratic section.
    let (line, _) = err(&format!("{SMALL_QP}QUADOBJ\n x x 1\nQMATRIX\n y y 1\nENDATA\n"), Format::Free);
    assert_eq!(line, 13);
}

#[test]
fn objective_row_need_not_be_first_and_extra_n_rows_are_free_rows() {
    let m = free(
        "* comment\n\nNAME t\nROWS\n L c\n N cost\n N other\n G d\nCOLUMNS\n x c 1 cost 5\n x other 9 d 2\nRHS\n B other 4 d 1\nRANGES\n R other 3\nBOUNDS\nENDATA\ntrailing junk is ignored\n",
    );
    assert_eq!(m.objective_name, "cost");
    assert_eq!(m.row_names, ["c", "other", "d"]);
    assert_eq!(m.problem.q, vec![5.0]);
    assert_eq!(dense(&m.problem.a), vec![vec![1.0], vec![9.0], vec![2.0]]);
    // The free row's RHS and RANGES entries are ignored.
    assert_eq!((m.problem.l.clone(), m.problem.u.clone()), (vec![-INF, -INF, 1.0], vec![0.0, INF, INF]));
    assert_eq!(m.problem.c0, 0.0);
    // OBJNAME picks another N row; the first becomes a free row.
    let m = free("OBJNAME other\nROWS\n N cost\n N other\nCOLUMNS\n x cost 5 other 9\nENDATA\n");
    assert_eq!((m.objective_name.as_str(), m.problem.q[0]), ("other", 9.0));
    assert_eq!((m.row_names.clone(), m.problem.l.clone(), m.problem.u.clone()), (vec!["cost".to_string()], vec![-INF], vec![INF]));
}

/// A free row is written as an N row (CPLEX refuses an RHS of `Inf`) and reads back
/// as the same free row.
#[test]
fn a_free_row_is_written_as_an_n_row() {
    let m = free("ROWS\n N obj\n N f\n L c\nCOLUMNS\n x obj 1 f 2\n x c 3\nRHS\n B c 4\nENDATA\n");
    let text = write_string(&m, Format::Free).unwrap();
    assert!(!text.contains("Inf"), "{text}");
    assert!(text.lines().any(|l| l.split_whitespace().collect::<Vec<_>>() == ["N", "f"]), "{text}");
    let back = free(&text);
    assert_eq!(back.row_names, m.row_names);
    assert_eq!((back.problem.l.clone(), back.problem.u.clone()), (vec![-INF, -INF], vec![INF, 4.0]));
    assert_eq!(dense(&back.problem.a), dense(&m.problem.a));
}

#[test]
fn fixed_format_names_with_spaces() {
    /// A data line with the six fields in their fixed columns.
    fn fx(f1: &str, f2: &str, f3: &str, f4: &str, f5: &str, f6: &str) -> String {
        format!(" {f1:<2} {f2:<8}  {f3:<8}  {f4:>12}   {f5:<8}  {f6:>12}").trim_end().to_string()
    }
    let mut text = String::from("NAME          SPACES\nROWS\n N  COST\n L  LIM 1\n G  LIM 2\nCOLUMNS\n");
    for l in [
        fx("", "X ONE", "COST", "1.0", "LIM 1", "1.0"),
        fx("", "X ONE", "LIM 2", "1.0", "", ""),
        fx("", "Y TWO", "COST", "2.0", "LIM 2", "-1.5"),
        "RHS".into(),
        fx("", "RHS 1", "LIM 1", "4.0", "LIM 2", "1.0"),
        "BOUNDS".into(),
        fx("UP", "BND 1", "X ONE", "4.0", "", ""),
        fx("MI", "", "Y TWO", "", "", ""),
        "ENDATA".into(),
    ] {
        text.push_str(&l);
        text.push('\n');
    }
    let text = text.as_str();
    let m = parse_str(text, Format::Fixed).unwrap();
    assert_eq!(m.name, "SPACES");
    assert_eq!(m.col_names, ["X ONE", "Y TWO"]);
    assert_eq!(m.row_names, ["LIM 1", "LIM 2"]);
    assert_eq!(dense(&m.problem.a), vec![vec![1.0, 0.0], vec![1.0, -1.5]]);
    assert_eq!(m.problem.q, vec![1.0, 2.0]);
    assert_eq!((m.problem.u[0], m.problem.l[1]), (4.0, 1.0));
    assert_eq!((m.problem.ub[0], m.problem.lb[1]), (4.0, -INF));
    // Free format cannot read it; auto detection falls back to fixed.
    assert!(parse_str(text, Format::Free).is_err());
    same_model(&m, &parse_auto(text).unwrap()).unwrap();
    // And it writes back in fixed format but not free.
    let back = parse_str(&write_string(&m, Format::Fixed).unwrap(), Format::Fixed).unwrap();
    same_model(&m, &back).unwrap();
    match write_string(&m, Format::Free) {
        Err(Error::Io(msg)) => assert!(msg.contains("whitespace") && msg.contains("X ONE"), "{msg}"),
        other => panic!("free format must refuse names with spaces: {other:?}"),
    }
}

#[test]
fn fixed_format_rejects_misaligned_lines_with_the_column() {
    let text = "ROWS\n N  obj\nCOLUMNS\n    longcolumnname obj 1\nENDATA\n";
    let (line, msg) = err(text, Format::Fixed);
    assert_eq!(line, 4);
    assert!(msg.contains("column 13"), "{msg}");
    // Free format reads it.
    assert_eq!(parse_auto(text).unwrap().col_names, ["longcolumnname"]);
}

#[test]
fn errors_name_the_problem_and_the_line() {
    let cases: &[(&str, usize, &str)] = &[
        ("ROWS\n N obj\nCOLUMNS\n x nope 1\nENDATA\n", 4, "unknown row 'nope'"),
        ("ROWS\n N obj\nCOLUMNS\n x obj 1\nBOUNDS\n UP B y 1\nENDATA\n", 6, "unknown column 'y'"),
        ("ROWS\n N obj\nCOLUMNS\n x obj 1\nQUADOBJ\n x z 1\nENDATA\n", 6, "unknown column 'z'"),
        ("ROWS\n N obj\nCOLUMNS\n x obj abc\nENDATA\n", 4, "'abc' is not a number"),
        ("ROWS\n N obj\nCOLUMNS\n x obj NaN\nENDATA\n", 4, "NaN"),
        ("ROWS\n N obj\nCOLUMNS\n x obj Inf\nENDATA\n", 4, "finite"),
        ("ROWS\n N obj\n L c\nCOLUMNS\n x c 1\n x c 2\nENDATA\n", 6, "duplicate entry for column 'x' in row 'c'"),
        ("ROWS\n N obj\nCOLUMNS\n x obj 1\n x obj 2\nENDATA\n", 5, "duplicate entry"),
        ("ROWS\n N obj\n L c\nCOLUMNS\n x c 1\nRHS\n B c 1\n B c 2\nENDATA\n", 8, "duplicate RHS entry for row 'c'"),
        ("ROWS\n N obj\n L c\nCOLUMNS\n x c 1\nRANGES\n B c 1 c 2\nENDATA\n", 7, "duplicate RANGES entry"),
        ("ROWS\n N obj\n L c\n G c\nENDATA\n", 4, "row 'c' is declared twice"),
        ("ROWS\n N obj\n L c\nCOLUMNS\n x c 1\n y c 1\n x obj 1\nENDATA\n", 7, "contiguous"),
        ("ROWS\n N obj\n X c\nENDATA\n", 3, "row type 'X'"),
        ("ROWS\n N obj\nCOLUMNS\n x obj 1\nRHS\n B obj 1\n C obj 2\nENDATA\n", 7, "only one RHS set"),
        ("ROWS\n N obj\nCOLUMNS\n x obj 1\n", 5, "ENDATA is missing"),
        ("ROWS\n N obj\nFOO\nENDATA\n", 3, "unknown section 'FOO'"),
        ("ROWS\n N obj\nROWS\nENDATA\n", 3, "appears twice"),
        ("COLUMNS\n x obj 1\nENDATA\n", 1, "COLUMNS before ROWS"),
        ("ROWS\n N obj\nCOLUMNS\nROWS\nENDATA\n", 4, ""),
        (" x obj 1\nENDATA\n", 1, "outside of any section"),
        ("ROWS\n N obj\nCOLUMNS\n x obj 1 2\nENDATA\n", 4, "found 4 fields"),
        ("ROWS extra\nENDATA\n", 1, "unexpected text 'extra'"),
        ("ROWS\n N obj\nCOLUMNS\n x obj 1\nBOUNDS\n UP x\nENDATA\n", 6, "malformed BOUNDS line"),
        ("OBJNAME zz\nROWS\n N obj\nENDATA\n", 4, "OBJNAME row 'zz'"),
    ];
    for &(text, line, needle) in cases {
        let (l, msg) = err(text, Format::Free);
        assert_eq!(l, line, "{text}\n-> {msg}");
        assert!(msg.contains(needle), "{text}\n-> {msg}");
    }
}

#[test]
fn fortran_exponents_and_crlf() {
    let m = free("ROWS\r\n N obj\r\nCOLUMNS\r\n x obj 1.5D+01\r\nENDATA\r\n");
    assert_eq!(m.problem.q, vec![15.0]);
}

#[test]
fn empty_model() {
    let m = free("NAME\nENDATA\n");
    assert_eq!((m.problem.n(), m.problem.m(), m.name.as_str(), m.objective_name.as_str()), (0, 0, "", ""));
    // Written with a generated objective name, read back the same otherwise.
    let back = free(&write_string(&m, Format::Free).unwrap());
    assert_eq!((back.problem.n(), back.problem.m(), back.objective_name.as_str()), (0, 0, "obj"));
}

fn tiny(names: (&str, &str, &str)) -> MpsModel {
    let mut m = free(&format!("{SMALL_QP}ENDATA\n"));
    m.col_names = vec![names.0.to_string(), names.1.to_string()];
    m.row_names = vec![names.2.to_string()];
    m
}

#[test]
fn writer_refuses_names_that_do_not_fit() {
    let refused = |m: &MpsModel, f: Format, needle: &str| match write_string(m, f) {
        Err(Error::Io(msg)) => assert!(msg.contains(needle), "{msg}"),
        other => panic!("expected a refusal containing {needle:?}, got {other:?}"),
    };
    refused(&tiny(("x", "verylongname", "c")), Format::Fixed, "has 12 characters; fixed format allows at most 8");
    assert!(write_string(&tiny(("x", "verylongname", "c")), Format::Free).is_ok());
    refused(&tiny(("x", "x", "c")), Format::Free, "column name 'x' is used twice");
    refused(&tiny(("x", "y", "obj")), Format::Free, "row name 'obj' is used twice");
    refused(&tiny(("x", "", "c")), Format::Free, "empty");
    refused(&tiny(("x", " y", "c")), Format::Fixed, "leading/trailing");
    refused(&tiny(("x", "y", "'MARKER'")), Format::Free, "reserved");
    refused(&tiny(("x", "a\tb", "c")), Format::Fixed, "control");
    let mut m = tiny(("x", "y", "c"));
    m.col_names.pop();
    assert!(matches!(write_string(&m, Format::Free), Err(Error::DimensionMismatch { what: "col_names", .. })));
}

#[test]
fn writer_refuses_unrepresentable_ranges_and_keeps_representable_ones() {
    let mut m = tiny(("x", "y", "c"));
    m.problem.l = vec![-(1.0 - 2f64.powi(-53))];
    m.problem.u = vec![1.0 + 2f64.powi(-52)];
    match write_string(&m, Format::Free) {
        Err(Error::Io(msg)) => assert!(msg.contains("row 'c'") && msg.contains("cannot represent"), "{msg}"),
        other => panic!("expected a refusal, got {other:?}"),
    }
    m.problem.l = vec![-0.1];
    m.problem.u = vec![0.7];
    let back = free(&write_string(&m, Format::Free).unwrap());
    same_model(&m, &back).unwrap();
}

#[test]
fn from_problem_names() {
    let base = tiny(("a", "b", "c"));
    let m = MpsModel::from_problem(base.problem.clone());
    assert_eq!(m.col_names, ["x0", "x1"]);
    assert_eq!(m.row_names, ["r0"]);
    assert_eq!(m.objective_name, "obj");
    for f in [Format::Free, Format::Fixed] {
        same_model(&m, &parse_str(&write_string(&m, f).unwrap(), f).unwrap()).unwrap();
    }
}

#[cfg(feature = "std")]
#[test]
fn file_helpers() {
    let dir = std::env::temp_dir().join(format!("mps-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.qps");
    let m = tiny(("x", "y", "c"));
    solver::mps::write_file(&path, &m, Format::Fixed).unwrap();
    same_model(&m, &solver::mps::read_file(&path).unwrap()).unwrap();
    std::fs::write(&path, b"NAME t\nROWS\n N \xff\nENDATA\n").unwrap();
    match solver::mps::read_file(&path) {
        Err(Error::Parse { line, message }) => assert_eq!((line, message.contains("UTF-8")), (3, true)),
        other => panic!("{other:?}"),
    }
    assert!(matches!(solver::mps::read_file(&dir.join("missing.qps")), Err(Error::Io(_))));
    std::fs::remove_dir_all(&dir).unwrap();
}
