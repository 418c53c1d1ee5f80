//! The sample log: one JSON object per line, written with one `write` and flushed
//! every sample, so a killed process loses at most the sample in progress.
//!
//! Lines are formatted into a buffer kept across samples (no allocation once it has
//! grown to a line's size). Non-finite numbers are written as `null`.

use std::fmt::Write as _;
use std::io::Write;

/// Appends JSON lines to a writer.
#[derive(Debug)]
pub struct SampleLog<W: Write> {
    out: W,
    line: String,
    fields: usize,
}

impl<W: Write> SampleLog<W> {
    /// A log on `out` (a file opened for append, usually).
    pub fn new(out: W) -> Self {
        SampleLog { out, line: String::with_capacity(1024), fields: 0 }
    }

    /// Starts a line of the given record type.
    pub fn begin(&mut self, record: &str) -> &mut Self {
        self.line.clear();
        self.line.push('{');
        self.fields = 0;
        self.str("record", record)
    }

    fn key(&mut self, k: &str) {
        if self.fields > 0 {
            self.line.push(',');
        }
        self.fields += 1;
        self.line.push('"');
        self.line.push_str(k);
        self.line.push_str("\":");
    }

    /// A number field.
    pub fn num(&mut self, k: &str, v: f64) -> &mut Self {
        self.key(k);
        if v.is_finite() {
            let _ = write!(self.line, "{v}");
        } else {
            self.line.push_str("null");
        }
        self
    }

    /// An integer field.
    pub fn int(&mut self, k: &str, v: u64) -> &mut Self {
        self.key(k);
        let _ = write!(self.line, "{v}");
        self
    }

    /// A boolean field.
    pub fn bool(&mut self, k: &str, v: bool) -> &mut Self {
        self.key(k);
        self.line.push_str(if v { "true" } else { "false" });
        self
    }

    /// A string field (escaped).
    pub fn str(&mut self, k: &str, v: &str) -> &mut Self {
        self.key(k);
        push_json_string(&mut self.line, v);
        self
    }

    /// A field holding any `Display` value as a string (escaped).
    pub fn display(&mut self, k: &str, v: &dyn core::fmt::Display) -> &mut Self {
        self.key(k);
        let start = self.line.len();
        let _ = write!(self.line, "{v}");
        let text: String = self.line.split_off(start);
        push_json_string(&mut self.line, &text);
        self
    }

    /// An array of numbers.
    pub fn nums(&mut self, k: &str, v: &[f64]) -> &mut Self {
        self.key(k);
        self.line.push('[');
        for (i, x) in v.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            if x.is_finite() {
                let _ = write!(self.line, "{x}");
            } else {
                self.line.push_str("null");
            }
        }
        self.line.push(']');
        self
    }

    /// Ends the line, writes it in one call and flushes.
    pub fn end(&mut self) -> std::io::Result<()> {
        self.line.push_str("}\n");
        self.out.write_all(self.line.as_bytes())?;
        self.out.flush()
    }

    /// The writer.
    pub fn into_inner(self) -> W {
        self.out
    }
}

fn push_json_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_valid_json() {
        let mut log = SampleLog::new(Vec::new());
        log.begin("sample").num("t", 0.3).num("nan", f64::NAN).int("k", 7).bool("ok", true);
        log.str("why", "a \"quoted\"\nline").nums("q", &[1.0, f64::INFINITY]);
        log.display("e", &format_args!("x{}", 1));
        log.end().unwrap();
        log.begin("end").end().unwrap();
        let text = String::from_utf8(log.into_inner()).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
        assert_eq!(v["record"], "sample");
        assert_eq!(v["k"], 7);
        assert!(v["nan"].is_null());
        assert_eq!(v["why"], "a \"quoted\"\nline");
        assert!(v["q"][1].is_null());
        assert_eq!(v["e"], "x1");
    }
}
