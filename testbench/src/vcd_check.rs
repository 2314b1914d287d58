//! A small, independent VCD checker (IEEE 1364 section 18 plus the `string` variables GTKWave and
//! wellen read), for tests: it shares no code with the writer ([`crate::vcd_out`]) or the `vcd` crate.
//!
//! [`check`] reads a whole file, streaming, and returns the first rule it breaks with its line number:
//!
//! * the header: `$timescale` of 1, 10 or 100 `s|ms|us|ns|ps|fs`; `$scope TYPE NAME` / `$upscope`
//!   balanced, every `$var` inside a scope, declared once per scope, width 1..=64 (`string` and `real`
//!   variables any width), aliases (one id, several vars) of one width; `$enddefinitions` present;
//! * the body: `#T` times that never decrease; value changes only for declared ids, of the variable's
//!   kind (scalar `0 1 x z` for 1-bit variables, `b...` vectors no wider than the variable, `r...` for
//!   reals, `s...` for strings); a `$dumpvars` block, and every declared variable given a value in the
//!   first one; every command closed by `$end`.
//!
//! [`VcdSummary`] tells what the file holds (variables with their full names, times, counts), for
//! further checks by the caller.

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::io::{self, BufRead};
use thiserror::Error;

/// A variable declaration.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VarDecl {
    /// Full name: scopes and the reference joined by dots (`cde_decoder.frontier.head`).
    pub path: String,
    /// The VCD type keyword (`wire`, `reg`, `string`, ...).
    pub var_type: String,
    pub width: u32,
    pub id: String,
    /// Line of the `$var`.
    pub line: usize,
}

/// What a valid file holds.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct VcdSummary {
    /// `$timescale`: magnitude and unit.
    pub timescale: Option<(u32, String)>,
    pub vars: Vec<VarDecl>,
    /// Scopes declared.
    pub scopes: usize,
    /// Deepest scope nesting.
    pub max_depth: usize,
    /// Time of the first `$dumpvars`.
    pub dumpvars_time: Option<u64>,
    pub first_time: Option<u64>,
    pub last_time: Option<u64>,
    /// `#T` lines.
    pub timesteps: u64,
    /// Value changes, `$dumpvars` included.
    pub changes: u64,
    /// `$date` / `$version` seen (a reproducible file has neither).
    pub has_date: bool,
    pub has_version: bool,
}

/// Which rule a file breaks.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum CheckErrorKind {
    #[error("cannot read: {0}")]
    Io(String),
    #[error("`{0}` is not closed by $end")]
    Unterminated(String),
    #[error("unknown command `{0}`")]
    UnknownCommand(String),
    #[error("`{0}` in the body, after $enddefinitions")]
    HeaderCommandInBody(String),
    #[error("`{0}` before $enddefinitions")]
    BodyInHeader(String),
    #[error("no $enddefinitions")]
    MissingEnddefinitions,
    #[error("bad $timescale `{0}` (1, 10 or 100 of s, ms, us, ns, ps, fs)")]
    BadTimescale(String),
    #[error("malformed `{0}`")]
    Malformed(String),
    #[error("$upscope without an open scope")]
    UnbalancedUpscope,
    #[error("{0} scope(s) still open at $enddefinitions")]
    UnclosedScopes(usize),
    #[error("$var `{0}` outside any scope")]
    VarOutsideScope(String),
    #[error("`{0}` declared twice")]
    DuplicateVar(String),
    #[error("width {width} of `{name}` (1..=64)")]
    BadWidth { name: String, width: String },
    #[error("identifier `{id}` declared with widths {first} and {second}")]
    AliasWidth { id: String, first: u32, second: u32 },
    #[error("time #{got} after #{prev}: time went back")]
    TimeBackwards { prev: u64, got: u64 },
    #[error("bad time `{0}`")]
    BadTime(String),
    #[error("value change for undeclared identifier `{0}`")]
    UndeclaredId(String),
    #[error("value `{value}` for `{name}` has {bits} bits, more than its width {width}")]
    TooWide { name: String, value: String, bits: usize, width: u32 },
    #[error("bad value `{value}` for `{name}`")]
    BadValue { name: String, value: String },
    #[error("{kind} change for `{name}`, a {var_type} variable of width {width}")]
    KindMismatch { name: String, kind: &'static str, var_type: String, width: u32 },
    #[error("no $dumpvars")]
    MissingDumpvars,
    #[error("`{name}` (id `{id}`) has no value in $dumpvars")]
    NotInitialised { name: String, id: String },
}

/// A broken rule and the line it was found on (1-based; for [`CheckErrorKind::NotInitialised`] and the
/// other end-of-file rules, the last line).
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub struct CheckError {
    pub line: usize,
    pub kind: CheckErrorKind,
}

impl fmt::Display for CheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.kind)
    }
}

/// Tokens with their line numbers.
struct Tokens<R: BufRead> {
    r: R,
    line: usize,
    buf: Vec<String>,
    pos: usize,
    text: String,
}

impl<R: BufRead> Tokens<R> {
    fn next(&mut self) -> Result<Option<(String, usize)>, CheckError> {
        loop {
            if self.pos < self.buf.len() {
                self.pos += 1;
                return Ok(Some((std::mem::take(&mut self.buf[self.pos - 1]), self.line)));
            }
            self.text.clear();
            let n = self
                .r
                .read_line(&mut self.text)
                .map_err(|e| CheckError { line: self.line + 1, kind: CheckErrorKind::Io(e.to_string()) })?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            self.buf.clear();
            self.buf.extend(self.text.split_ascii_whitespace().map(str::to_string));
            self.pos = 0;
        }
    }

    /// The tokens up to `$end` (excluded) of the command started on line `start`.
    fn until_end(&mut self, cmd: &str, start: usize) -> Result<Vec<String>, CheckError> {
        let mut v = Vec::new();
        loop {
            match self.next()? {
                Some((t, _)) if t == "$end" => return Ok(v),
                Some((t, _)) => v.push(t),
                None => return Err(CheckError { line: start, kind: CheckErrorKind::Unterminated(cmd.to_string()) }),
            }
        }
    }
}

#[derive(Clone, Debug)]
struct IdInfo {
    width: u32,
    var_type: String,
    /// First declared name (for messages).
    name: String,
}

fn is_scalar_value(c: u8) -> bool {
    matches!(c, b'0' | b'1' | b'x' | b'X' | b'z' | b'Z')
}

fn err(line: usize, kind: CheckErrorKind) -> CheckError {
    CheckError { line, kind }
}

const HEADER_CMDS: [&str; 7] = ["$timescale", "$scope", "$upscope", "$var", "$enddefinitions", "$date", "$version"];

/// The checker's state between tokens.
struct Checker<R: BufRead> {
    tk: Tokens<R>,
    sum: VcdSummary,
    scopes: Vec<String>,
    names: HashSet<String>,
    ids: HashMap<String, IdInfo>,
    in_body: bool,
    /// Ids given a value in the first $dumpvars; `None` before it.
    dumped: Option<HashSet<String>>,
    in_dumpvars: bool,
    first_dumpvars_done: bool,
    last_time: Option<u64>,
}

/// Checks a VCD file read from `r`; see the module documentation for the rules.
pub fn check(r: impl BufRead) -> Result<VcdSummary, CheckError> {
    let mut c = Checker {
        tk: Tokens { r, line: 0, buf: Vec::new(), pos: 0, text: String::new() },
        sum: VcdSummary::default(),
        scopes: Vec::new(),
        names: HashSet::new(),
        ids: HashMap::new(),
        in_body: false,
        dumped: None,
        in_dumpvars: false,
        first_dumpvars_done: false,
        last_time: None,
    };
    while let Some((tok, line)) = c.tk.next()? {
        if c.in_body {
            c.body(tok, line)?;
        } else {
            c.header(tok, line)?;
        }
    }
    c.finish()
}

impl<R: BufRead> Checker<R> {
    /// One command of the header (before `$enddefinitions`).
    fn header(&mut self, tok: String, line: usize) -> Result<(), CheckError> {
        match tok.as_str() {
            "$comment" => {
                self.tk.until_end(&tok, line)?;
            }
            "$date" => {
                self.tk.until_end(&tok, line)?;
                self.sum.has_date = true;
            }
            "$version" => {
                self.tk.until_end(&tok, line)?;
                self.sum.has_version = true;
            }
            "$timescale" => {
                let t = self.tk.until_end(&tok, line)?.concat();
                let digits: String = t.chars().take_while(|c| c.is_ascii_digit()).collect();
                let unit = &t[digits.len()..];
                let mag: u32 = digits.parse().unwrap_or(0);
                if !matches!(mag, 1 | 10 | 100) || !matches!(unit, "s" | "ms" | "us" | "ns" | "ps" | "fs") {
                    return Err(err(line, CheckErrorKind::BadTimescale(t)));
                }
                self.sum.timescale = Some((mag, unit.to_string()));
            }
            "$scope" => {
                let a = self.tk.until_end(&tok, line)?;
                if a.len() != 2 {
                    return Err(err(line, CheckErrorKind::Malformed(format!("$scope {}", a.join(" ")))));
                }
                self.scopes.push(a[1].clone());
                self.sum.scopes += 1;
                self.sum.max_depth = self.sum.max_depth.max(self.scopes.len());
            }
            "$upscope" => {
                let a = self.tk.until_end(&tok, line)?;
                if !a.is_empty() {
                    return Err(err(line, CheckErrorKind::Malformed(format!("$upscope {}", a.join(" ")))));
                }
                if self.scopes.pop().is_none() {
                    return Err(err(line, CheckErrorKind::UnbalancedUpscope));
                }
            }
            "$var" => {
                let a = self.tk.until_end(&tok, line)?;
                self.var(a, line)?;
            }
            "$enddefinitions" => {
                self.tk.until_end(&tok, line)?;
                if !self.scopes.is_empty() {
                    return Err(err(line, CheckErrorKind::UnclosedScopes(self.scopes.len())));
                }
                self.in_body = true;
            }
            t if t.starts_with('$') => return Err(err(line, CheckErrorKind::UnknownCommand(tok))),
            _ => return Err(err(line, CheckErrorKind::BodyInHeader(tok))),
        }
        Ok(())
    }

    /// A `$var` declaration's tokens: type, width, id, reference (and an optional bit range).
    fn var(&mut self, a: Vec<String>, line: usize) -> Result<(), CheckError> {
        if !(4..=5).contains(&a.len()) {
            return Err(err(line, CheckErrorKind::Malformed(format!("$var {}", a.join(" ")))));
        }
        let (var_type, id) = (a[0].clone(), a[2].clone());
        let mut reference = a[3].clone();
        if a.len() == 5 {
            reference.push_str(&a[4]);
        }
        if self.scopes.is_empty() {
            return Err(err(line, CheckErrorKind::VarOutsideScope(reference)));
        }
        let path = format!("{}.{}", self.scopes.join("."), reference);
        let free_width = matches!(var_type.as_str(), "string" | "real" | "realtime" | "event");
        let width: u32 = match a[1].parse() {
            Ok(w) if free_width || (1..=64).contains(&w) => w,
            _ => return Err(err(line, CheckErrorKind::BadWidth { name: path, width: a[1].clone() })),
        };
        if !self.names.insert(path.clone()) {
            return Err(err(line, CheckErrorKind::DuplicateVar(path)));
        }
        if let Some(prev) = self.ids.get(&id) {
            if prev.width != width {
                return Err(err(line, CheckErrorKind::AliasWidth { id, first: prev.width, second: width }));
            }
        } else {
            self.ids.insert(id.clone(), IdInfo { width, var_type: var_type.clone(), name: path.clone() });
        }
        self.sum.vars.push(VarDecl { path, var_type, width, id, line });
        Ok(())
    }

    /// One token of the body: a timestep, a command or a value change.
    fn body(&mut self, tok: String, line: usize) -> Result<(), CheckError> {
        match tok.as_bytes()[0] {
            b'#' => self.time(&tok, line),
            b'$' => self.body_command(tok, line),
            c if is_scalar_value(c) => {
                let id = &tok[1..];
                let info = self.ids.get(id).ok_or_else(|| err(line, CheckErrorKind::UndeclaredId(id.to_string())))?;
                if info.width != 1 || matches!(info.var_type.as_str(), "string" | "real" | "realtime") {
                    let (name, var_type, width) = (info.name.clone(), info.var_type.clone(), info.width);
                    return Err(err(line, CheckErrorKind::KindMismatch { name, kind: "scalar", var_type, width }));
                }
                self.changed(id);
                Ok(())
            }
            b'b' | b'B' | b'r' | b'R' | b's' | b'S' => self.value_change(tok, line),
            _ => Err(err(line, CheckErrorKind::BadValue { name: String::new(), value: tok })),
        }
    }

    fn time(&mut self, tok: &str, line: usize) -> Result<(), CheckError> {
        let t: u64 = tok[1..].parse().map_err(|_| err(line, CheckErrorKind::BadTime(tok.to_string())))?;
        if let Some(p) = self.last_time {
            if t < p {
                return Err(err(line, CheckErrorKind::TimeBackwards { prev: p, got: t }));
            }
        }
        if self.sum.first_time.is_none() {
            self.sum.first_time = Some(t);
        }
        self.last_time = Some(t);
        self.sum.last_time = Some(t);
        self.sum.timesteps += 1;
        Ok(())
    }

    fn body_command(&mut self, tok: String, line: usize) -> Result<(), CheckError> {
        match tok.as_str() {
            "$dumpvars" | "$dumpall" | "$dumpon" | "$dumpoff" => {
                if self.in_dumpvars {
                    return Err(err(line, CheckErrorKind::Unterminated("$dumpvars".into())));
                }
                if tok == "$dumpvars" && !self.first_dumpvars_done {
                    self.dumped = Some(HashSet::new());
                    self.sum.dumpvars_time = Some(self.last_time.unwrap_or(0));
                }
                self.in_dumpvars = true;
            }
            "$end" if self.in_dumpvars => {
                self.in_dumpvars = false;
                if self.dumped.is_some() {
                    self.first_dumpvars_done = true;
                }
            }
            "$comment" => {
                self.tk.until_end(&tok, line)?;
            }
            t if HEADER_CMDS.contains(&t) => return Err(err(line, CheckErrorKind::HeaderCommandInBody(tok))),
            _ => return Err(err(line, CheckErrorKind::UnknownCommand(tok))),
        }
        Ok(())
    }

    /// A vector (`bVALUE ID`), real (`rVALUE ID`) or string (`sVALUE ID`) change.
    fn value_change(&mut self, tok: String, vline: usize) -> Result<(), CheckError> {
        let value = tok[1..].to_string();
        let (id, _) = self.tk.next()?.ok_or_else(|| err(vline, CheckErrorKind::Malformed(tok.clone())))?;
        let info = self.ids.get(&id).ok_or_else(|| err(vline, CheckErrorKind::UndeclaredId(id.clone())))?;
        let is_string = info.var_type == "string";
        let is_real = matches!(info.var_type.as_str(), "real" | "realtime");
        let kind = match tok.as_bytes()[0] {
            b'b' | b'B' => "vector",
            b'r' | b'R' => "real",
            _ => "string",
        };
        let ok_kind = match kind {
            "vector" => !is_string && !is_real,
            "real" => is_real,
            _ => is_string,
        };
        let name = info.name.clone();
        if !ok_kind {
            let (var_type, width) = (info.var_type.clone(), info.width);
            return Err(err(vline, CheckErrorKind::KindMismatch { name, kind, var_type, width }));
        }
        match kind {
            "vector" => {
                if value.is_empty() || !value.bytes().all(is_scalar_value) {
                    return Err(err(vline, CheckErrorKind::BadValue { name, value }));
                }
                if value.len() > info.width as usize {
                    return Err(err(
                        vline,
                        CheckErrorKind::TooWide { name, bits: value.len(), value, width: info.width },
                    ));
                }
            }
            "real" if value.parse::<f64>().is_err() => {
                return Err(err(vline, CheckErrorKind::BadValue { name, value }))
            }
            _ => {}
        }
        self.changed(&id);
        Ok(())
    }

    /// Counts a value change of `id` (and its initialisation inside the first `$dumpvars`).
    fn changed(&mut self, id: &str) {
        note(&mut self.dumped, self.first_dumpvars_done, self.in_dumpvars, id);
        self.sum.changes += 1;
    }

    /// The checks at the end of the file.
    fn finish(self) -> Result<VcdSummary, CheckError> {
        let end = self.tk.line.max(1);
        if !self.in_body {
            return Err(err(end, CheckErrorKind::MissingEnddefinitions));
        }
        if self.in_dumpvars {
            return Err(err(end, CheckErrorKind::Unterminated("$dumpvars".into())));
        }
        let dumped = self.dumped.ok_or_else(|| err(end, CheckErrorKind::MissingDumpvars))?;
        for v in &self.sum.vars {
            if !dumped.contains(&v.id) {
                return Err(err(end, CheckErrorKind::NotInitialised { name: v.path.clone(), id: v.id.clone() }));
            }
        }
        Ok(self.sum)
    }
}

/// Records `id` as initialised when inside the first `$dumpvars`.
fn note(dumped: &mut Option<HashSet<String>>, first_done: bool, in_dumpvars: bool, id: &str) {
    if in_dumpvars && !first_done {
        if let Some(d) = dumped {
            d.insert(id.to_string());
        }
    }
}

/// [`check`] on bytes in memory.
pub fn check_bytes(b: &[u8]) -> Result<VcdSummary, CheckError> {
    check(io::Cursor::new(b))
}

/// [`check`] on a file.
pub fn check_file(path: &std::path::Path) -> Result<VcdSummary, CheckError> {
    let f = std::fs::File::open(path).map_err(|e| CheckError { line: 0, kind: CheckErrorKind::Io(e.to_string()) })?;
    check(io::BufReader::new(f))
}
