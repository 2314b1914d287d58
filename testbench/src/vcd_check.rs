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

/// Checks a VCD file read from `r`; see the module documentation for the rules.
pub fn check(r: impl BufRead) -> Result<VcdSummary, CheckError> {
    let mut tk = Tokens { r, line: 0, buf: Vec::new(), pos: 0, text: String::new() };
    let mut sum = VcdSummary::default();
    let mut scopes: Vec<String> = Vec::new();
    let mut names: HashSet<String> = HashSet::new();
    let mut ids: HashMap<String, IdInfo> = HashMap::new();
    let mut in_body = false;
    // Ids given a value in the first $dumpvars; `None` before it.
    let mut dumped: Option<HashSet<String>> = None;
    let mut in_dumpvars = false;
    let mut first_dumpvars_done = false;
    let mut last_time: Option<u64> = None;
    let err = |line: usize, kind: CheckErrorKind| CheckError { line, kind };
    let header_cmds = ["$timescale", "$scope", "$upscope", "$var", "$enddefinitions", "$date", "$version"];

    while let Some((tok, line)) = tk.next()? {
        if !in_body {
            match tok.as_str() {
                "$comment" => {
                    tk.until_end(&tok, line)?;
                }
                "$date" => {
                    tk.until_end(&tok, line)?;
                    sum.has_date = true;
                }
                "$version" => {
                    tk.until_end(&tok, line)?;
                    sum.has_version = true;
                }
                "$timescale" => {
                    let t = tk.until_end(&tok, line)?.concat();
                    let digits: String = t.chars().take_while(|c| c.is_ascii_digit()).collect();
                    let unit = &t[digits.len()..];
                    let mag: u32 = digits.parse().unwrap_or(0);
                    if !matches!(mag, 1 | 10 | 100) || !matches!(unit, "s" | "ms" | "us" | "ns" | "ps" | "fs") {
                        return Err(err(line, CheckErrorKind::BadTimescale(t)));
                    }
                    sum.timescale = Some((mag, unit.to_string()));
                }
                "$scope" => {
                    let a = tk.until_end(&tok, line)?;
                    if a.len() != 2 {
                        return Err(err(line, CheckErrorKind::Malformed(format!("$scope {}", a.join(" ")))));
                    }
                    scopes.push(a[1].clone());
                    sum.scopes += 1;
                    sum.max_depth = sum.max_depth.max(scopes.len());
                }
                "$upscope" => {
                    let a = tk.until_end(&tok, line)?;
                    if !a.is_empty() {
                        return Err(err(line, CheckErrorKind::Malformed(format!("$upscope {}", a.join(" ")))));
                    }
                    if scopes.pop().is_none() {
                        return Err(err(line, CheckErrorKind::UnbalancedUpscope));
                    }
                }
                "$var" => {
                    let a = tk.until_end(&tok, line)?;
                    if !(4..=5).contains(&a.len()) {
                        return Err(err(line, CheckErrorKind::Malformed(format!("$var {}", a.join(" ")))));
                    }
                    let (var_type, id) = (a[0].clone(), a[2].clone());
                    let mut reference = a[3].clone();
                    if a.len() == 5 {
                        reference.push_str(&a[4]);
                    }
                    if scopes.is_empty() {
                        return Err(err(line, CheckErrorKind::VarOutsideScope(reference)));
                    }
                    let path = format!("{}.{}", scopes.join("."), reference);
                    let free_width = matches!(var_type.as_str(), "string" | "real" | "realtime" | "event");
                    let width: u32 = match a[1].parse() {
                        Ok(w) if free_width || (1..=64).contains(&w) => w,
                        _ => return Err(err(line, CheckErrorKind::BadWidth { name: path, width: a[1].clone() })),
                    };
                    if !names.insert(path.clone()) {
                        return Err(err(line, CheckErrorKind::DuplicateVar(path)));
                    }
                    if let Some(prev) = ids.get(&id) {
                        if prev.width != width {
                            return Err(err(line, CheckErrorKind::AliasWidth { id, first: prev.width, second: width }));
                        }
                    } else {
                        ids.insert(id.clone(), IdInfo { width, var_type: var_type.clone(), name: path.clone() });
                    }
                    sum.vars.push(VarDecl { path, var_type, width, id, line });
                }
                "$enddefinitions" => {
                    tk.until_end(&tok, line)?;
                    if !scopes.is_empty() {
                        return Err(err(line, CheckErrorKind::UnclosedScopes(scopes.len())));
                    }
                    in_body = true;
                }
                t if t.starts_with('$') => return Err(err(line, CheckErrorKind::UnknownCommand(tok))),
                _ => return Err(err(line, CheckErrorKind::BodyInHeader(tok))),
            }
            continue;
        }
        // Body.
        let b = tok.as_bytes();
        match b[0] {
            b'#' => {
                let t: u64 = tok[1..].parse().map_err(|_| err(line, CheckErrorKind::BadTime(tok.clone())))?;
                if let Some(p) = last_time {
                    if t < p {
                        return Err(err(line, CheckErrorKind::TimeBackwards { prev: p, got: t }));
                    }
                }
                if sum.first_time.is_none() {
                    sum.first_time = Some(t);
                }
                last_time = Some(t);
                sum.last_time = Some(t);
                sum.timesteps += 1;
            }
            b'$' => match tok.as_str() {
                "$dumpvars" | "$dumpall" | "$dumpon" | "$dumpoff" => {
                    if in_dumpvars {
                        return Err(err(line, CheckErrorKind::Unterminated("$dumpvars".into())));
                    }
                    if tok == "$dumpvars" && !first_dumpvars_done {
                        dumped = Some(HashSet::new());
                        sum.dumpvars_time = Some(last_time.unwrap_or(0));
                    }
                    in_dumpvars = true;
                }
                "$end" if in_dumpvars => {
                    in_dumpvars = false;
                    if dumped.is_some() {
                        first_dumpvars_done = true;
                    }
                }
                "$comment" => {
                    tk.until_end(&tok, line)?;
                }
                t if header_cmds.contains(&t) => return Err(err(line, CheckErrorKind::HeaderCommandInBody(tok))),
                _ => return Err(err(line, CheckErrorKind::UnknownCommand(tok))),
            },
            c if is_scalar_value(c) => {
                let id = &tok[1..];
                let info = ids.get(id).ok_or_else(|| err(line, CheckErrorKind::UndeclaredId(id.to_string())))?;
                if info.width != 1 || matches!(info.var_type.as_str(), "string" | "real" | "realtime") {
                    return Err(err(
                        line,
                        CheckErrorKind::KindMismatch {
                            name: info.name.clone(),
                            kind: "scalar",
                            var_type: info.var_type.clone(),
                            width: info.width,
                        },
                    ));
                }
                note(&mut dumped, first_dumpvars_done, in_dumpvars, id);
                sum.changes += 1;
            }
            b'b' | b'B' | b'r' | b'R' | b's' | b'S' => {
                let (vline, value) = (line, tok[1..].to_string());
                let (id, _) = tk.next()?.ok_or_else(|| err(vline, CheckErrorKind::Malformed(tok.clone())))?;
                let info = ids.get(&id).ok_or_else(|| err(vline, CheckErrorKind::UndeclaredId(id.clone())))?;
                let is_string = info.var_type == "string";
                let is_real = matches!(info.var_type.as_str(), "real" | "realtime");
                let kind = match b[0] {
                    b'b' | b'B' => "vector",
                    b'r' | b'R' => "real",
                    _ => "string",
                };
                let ok_kind = match kind {
                    "vector" => !is_string && !is_real,
                    "real" => is_real,
                    _ => is_string,
                };
                if !ok_kind {
                    return Err(err(
                        vline,
                        CheckErrorKind::KindMismatch {
                            name: info.name.clone(),
                            kind,
                            var_type: info.var_type.clone(),
                            width: info.width,
                        },
                    ));
                }
                match kind {
                    "vector" => {
                        if value.is_empty() || !value.bytes().all(is_scalar_value) {
                            return Err(err(vline, CheckErrorKind::BadValue { name: info.name.clone(), value }));
                        }
                        if value.len() > info.width as usize {
                            return Err(err(
                                vline,
                                CheckErrorKind::TooWide {
                                    name: info.name.clone(),
                                    bits: value.len(),
                                    value,
                                    width: info.width,
                                },
                            ));
                        }
                    }
                    "real" if value.parse::<f64>().is_err() => {
                        return Err(err(vline, CheckErrorKind::BadValue { name: info.name.clone(), value }));
                    }
                    _ => {}
                }
                note(&mut dumped, first_dumpvars_done, in_dumpvars, &id);
                sum.changes += 1;
            }
            _ => return Err(err(line, CheckErrorKind::BadValue { name: String::new(), value: tok })),
        }
    }
    let end = tk.line.max(1);
    if !in_body {
        return Err(err(end, CheckErrorKind::MissingEnddefinitions));
    }
    if in_dumpvars {
        return Err(err(end, CheckErrorKind::Unterminated("$dumpvars".into())));
    }
    let dumped = dumped.ok_or_else(|| err(end, CheckErrorKind::MissingDumpvars))?;
    for v in &sum.vars {
        if !dumped.contains(&v.id) {
            return Err(err(end, CheckErrorKind::NotInitialised { name: v.path.clone(), id: v.id.clone() }));
        }
    }
    Ok(sum)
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
