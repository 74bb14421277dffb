//! Property-based fuzzing of the two loaders: the service settings
//! (`ServiceConfig::from_toml_str`) and the robot model
//! (`RobotModel::from_toml_str`).
//!
//! Properties:
//! - `arbitrary_text_*`: any string (random Unicode, TOML-like ASCII,
//!   splices of the shipped files) gives `Ok` or a typed error with a
//!   message, never a panic;
//! - `value_edits_*`: one edit of a shipped file (`config/service.toml`,
//!   `config/panda.toml`, read at compile time): a value replaced by a
//!   hostile one (NaN, ±∞, −1, 0, 1e308, a huge integer, a string, a
//!   table...), a line removed, a key given twice. An error names the
//!   field (its path, e.g. `joints[3].limits.q_max`, or the partner of a
//!   relation, e.g. `q_min` for `q_max`); a removed line or a duplicated
//!   key is always an error (no silent defaults); an accepted file meets
//!   the documented ranges.
//!
//! Cases per property: `SSM_FUZZ_CASES` (default 512; docs/fuzzing.md).
//! `PROPTEST_RNG_SEED` fixes the seed. No failure files are written.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

// Only the property-test helpers of `common` (the rest needs the `ssm`
// binary and iceoryx2).
#[path = "common/fuzz.rs"]
mod fuzz;

use fuzz::{count, run_property};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use ssm_core::config::{ConfigError, ServiceConfig};
use ssm_core::model::{ModelError, RobotModel};
use std::collections::BTreeMap;
use std::ops::Range;

const SERVICE: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../config/service.toml"
));
const PANDA: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../config/panda.toml"
));

// ---------------------------------------------------------------------------
// Configuration

// ---------------------------------------------------------------------------
// The two files and their loaders

/// Which shipped file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum File {
    Service,
    Model,
}

impl File {
    fn text(self) -> &'static str {
        match self {
            File::Service => SERVICE,
            File::Model => PANDA,
        }
    }
}

/// A loader's verdict: the accepted value, or the error as a kind and its
/// message.
enum Loaded {
    Service(Box<ServiceConfig>),
    Model(Box<RobotModel>),
    /// A format error (TOML syntax, unknown/missing field, wrong type).
    Format(String),
    /// A value out of range or not one of the choices; the field path and
    /// the message.
    Invalid(String, String),
}

fn load(file: File, text: &str) -> Loaded {
    match file {
        File::Service => match ServiceConfig::from_toml_str(text) {
            Ok(c) => Loaded::Service(Box::new(c)),
            Err(e @ ConfigError::Format(_)) => Loaded::Format(e.to_string()),
            // A text that is not one of the choices is an invalid value
            // naming its field, as one out of range.
            Err(
                ref e @ (ConfigError::Invalid { field, .. } | ConfigError::Choice { field, .. }),
            ) => Loaded::Invalid(field.to_string(), e.to_string()),
        },
        File::Model => match RobotModel::from_toml_str(text) {
            Ok(m) => Loaded::Model(Box::new(m)),
            Err(e @ ModelError::Format(_)) => Loaded::Format(e.to_string()),
            Err(ref e @ ModelError::Invalid { ref field, .. }) => {
                Loaded::Invalid(field.clone(), e.to_string())
            }
        },
    }
}

fn label(l: &Loaded) -> String {
    match l {
        Loaded::Service(_) | Loaded::Model(_) => "accepted".into(),
        Loaded::Format(m) => {
            // The first line after the location, e.g. "invalid type: ...".
            // Up to the first quoted name or value.
            let why = m.lines().last().unwrap_or("").trim();
            let why: String = why
                .chars()
                .take_while(|c| !"`\"".contains(*c))
                .take(48)
                .collect();
            format!("format: {}", why.trim_end())
        }
        Loaded::Invalid(field, _) => format!("invalid: {field}"),
    }
}

/// Checks on every outcome: an error has a message that says something;
/// an accepted file meets the documented ranges.
fn check_loaded(l: &Loaded) -> Result<(), TestCaseError> {
    match l {
        Loaded::Service(c) => check_service(c),
        Loaded::Model(m) => check_model(m),
        Loaded::Format(m) | Loaded::Invalid(_, m) => {
            prop_assert!(m.trim().len() > 20, "error without explanation: {:?}", m);
            Ok(())
        }
    }
}

fn within(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), TestCaseError> {
    prop_assert!(
        v.is_finite() && v >= lo && v <= hi,
        "accepted {} = {} outside {}..={}",
        name,
        v,
        lo,
        hi
    );
    Ok(())
}

/// The documented ranges of the settings (`config/service.toml`,
/// `ServiceConfig::from_raw`).
fn check_service(c: &ServiceConfig) -> Result<(), TestCaseError> {
    within("period", c.period, 1.0 / 2000.0, 1.0)?;
    within("controller_dt", c.controller_dt, 1e-4, 0.1)?;
    prop_assert!(
        c.controller_dt <= c.period,
        "controller slower than the check"
    );
    prop_assert_eq!(c.verify.dt, c.controller_dt);
    within("reaction_time", c.reaction_time, c.period, 1.0)?;
    within("human_speed", c.human_speed, f64::MIN_POSITIVE, 10.0)?;
    within("perception_error", c.perception_error, 0.0, 2.0)?;
    within("restart_margin", c.restart_margin, 0.0, 2.0)?;
    within("restart_lookahead", c.restart_lookahead, c.period, 10.0)?;
    let s = &c.search;
    within("w0", s.w0, f64::MIN_POSITIVE, 1e6)?;
    within("w1", s.w1, f64::MIN_POSITIVE, 1e6)?;
    within("t_wc", s.t_wc, 1e-3, 10.0)?;
    within("t_min", s.t_min, 1e-4, s.t_wc)?;
    within("resolution", s.resolution, 1e-5, 0.1)?;
    within("relative_resolution", s.relative_resolution, 0.0, 0.1)?;
    prop_assert!((1..=64).contains(&s.max_verifications));
    prop_assert!((16..=100_000).contains(&s.work_budget));
    within("target_utilization", s.target, 0.5, 1.0)?;
    within("max_robot_age", c.max_robot_age, 1e-4, 1.0)?;
    within("max_human_age", c.max_human_age, 1e-4, 2.0)?;
    within("path_tolerance", c.path_tolerance, 0.0, 1.0)?;
    within("speed_tolerance", c.speed_tolerance, 0.0, 10.0)?;
    within("gamma_tolerance", c.gamma_tolerance, 0.0, 0.1)?;
    within("rate_tolerance", c.rate_tolerance, 0.0, 10.0)?;
    within("timing_tolerance", c.timing_tolerance, 0.0, 0.1)?;
    within("jump_tolerance", c.jump_tolerance, 0.0, 1.0)?;
    within("limit_tolerance", c.limit_tolerance, 0.0, 1.0)?;
    within("max_future", c.max_future, 0.0, 0.1)?;
    within("max_human_radius", c.max_human_radius, 1e-3, 10.0)?;
    within("max_coordinate", c.max_coordinate, 1e-3, 1e4)?;
    let rt = &c.realtime;
    prop_assert!(rt.fifo_priority.is_none_or(|p| (1..=99).contains(&p)));
    prop_assert!(rt.cpu_affinity.windows(2).all(|w| w[0] < w[1]));
    prop_assert!(rt.cpu_affinity.iter().all(|&c| c <= 1023));
    Ok(())
}

/// What a validated model guarantees: every number finite, bounds
/// ordered, limits and masses positive, and the uncertainty box and its
/// derived tables finite (the robust dynamics computes with them).
fn check_model(m: &RobotModel) -> Result<(), TestCaseError> {
    let fin = |name: &str, xs: &[f64]| -> Result<(), TestCaseError> {
        prop_assert!(
            xs.iter().all(|x| x.is_finite()),
            "accepted model has a non-finite {}: {:?}",
            name,
            xs
        );
        Ok(())
    };
    fin("gravity", &m.gravity)?;
    prop_assert!((1..=ssm_shm_types::MAX_DOF).contains(&m.dof));
    for (i, d) in m.joints.iter().enumerate() {
        fin(&format!("joints[{i}].pos"), &d.pos)?;
        for row in &d.rot.0 {
            fin(&format!("joints[{i}].rot"), row)?;
        }
    }
    let l = &m.limits;
    for i in 0..m.dof {
        fin("q limits", &[l.q_min[i], l.q_max[i]])?;
        prop_assert!(l.q_min[i] < l.q_max[i]);
        for (name, v) in [
            ("qd_max", l.qd_max[i]),
            ("qdd_max", l.qdd_max[i]),
            ("jerk_max", l.jerk_max[i]),
            ("tau_max", l.tau_max[i]),
            ("tau_rate_max", l.tau_rate_max[i]),
            ("mass", m.links[i].mass),
        ] {
            prop_assert!(v.is_finite() && v > 0.0, "accepted {}[{}] = {}", name, i, v);
        }
        let f = &m.friction[i];
        prop_assert!(f.viscous.is_finite() && f.viscous >= 0.0);
        prop_assert!(f.coulomb.is_finite() && f.coulomb >= 0.0);
        fin("com", &m.links[i].com.0)?;
        fin("inertia", &m.links[i].inertia)?;
    }
    let p = &m.payload;
    prop_assert!(p.mass_max.is_finite() && p.mass_max >= 0.0);
    for k in 0..3 {
        fin("payload com", &[p.com_min[k], p.com_max[k]])?;
        prop_assert!(p.com_min[k] <= p.com_max[k]);
    }
    for s in &m.ssl {
        prop_assert!(s.radius.is_finite() && s.radius > 0.0);
        prop_assert!(s.a.frame <= m.dof + 1 && s.b.frame <= m.dof + 1);
        fin("ssl points", &[s.a.point, s.b.point].concat())?;
    }
    let u = &m.uncertainty;
    for i in 0..m.dof {
        let b = &u.links[i];
        let ivs = [b.mass]
            .iter()
            .chain(&b.com.0)
            .chain(&b.inertia)
            .chain(&[u.friction[i].viscous, u.friction[i].coulomb])
            .copied()
            .collect::<Vec<_>>();
        for iv in ivs {
            prop_assert!(
                iv.is_valid(),
                "accepted model has an invalid uncertainty interval for link {}: {:?}",
                i + 1,
                iv
            );
        }
    }
    for (j, body) in m.bary().intervals.iter().enumerate() {
        for iv in body {
            prop_assert!(
                iv.is_valid(),
                "accepted model has a non-finite barycentric box for body {}: {:?}",
                j,
                iv
            );
        }
    }
    let t = &m.tables();
    for j in 0..t.m_lo.len() {
        fin(
            "box tables",
            &[
                &[t.m_lo[j], t.m_hi[j]][..],
                &t.c_mid[j],
                &t.c_rad[j],
                &t.i_mid[j],
                &t.i_rad[j],
            ]
            .concat(),
        )?;
    }
    Ok(())
}

#[test]
fn shipped_files_load_and_meet_their_ranges() {
    for file in [File::Service, File::Model] {
        let l = load(file, file.text());
        assert!(
            matches!(l, Loaded::Service(_) | Loaded::Model(_)),
            "{file:?}: {}",
            label(&l)
        );
        check_loaded(&l).unwrap();
    }
    // The scanner below finds the values (else the edits would test
    // nothing).
    eprintln!(
        "values: service {}, model {}",
        scan(SERVICE).len(),
        scan(PANDA).len()
    );
    assert!(scan(SERVICE).len() >= 20, "{:?}", scan(SERVICE));
    assert!(scan(PANDA).len() >= 200, "{}", scan(PANDA).len());
}

// ---------------------------------------------------------------------------
// Where the values are: a scanner for the TOML subset of the shipped files

/// The kind of a value as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Float,
    Integer,
    Bool,
    Str,
    /// An inline table or array as a whole.
    Compound,
}

/// One value in a file: where it is, its field path (as the loaders name
/// fields: `joints[3].limits.q_max`, `payload.com_min[1]`), its kind, and
/// the line it is on.
#[derive(Debug, Clone)]
struct Value {
    range: Range<usize>,
    path: String,
    kind: Kind,
    line: usize,
    /// Path of the key that starts the line (differs inside an inline
    /// table or array).
    line_path: String,
}

/// Every value of `text` (a TOML subset: `[table]`, `[[array]]`,
/// `key = value` with numbers, booleans, strings, arrays and inline
/// tables on one line, `#` comments).
fn scan(text: &str) -> Vec<Value> {
    let mut out = Vec::new();
    let mut prefix = String::new();
    let mut arrays: BTreeMap<String, usize> = BTreeMap::new();
    let mut offset = 0;
    for (n, raw_line) in text.split_inclusive('\n').enumerate() {
        let line = strip_comment(raw_line);
        let t = line.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|s| s.strip_suffix("]]")) {
            let name = name.trim().to_string();
            let k = arrays.entry(name.clone()).or_insert(0);
            prefix = format!("{name}[{k}]");
            *k += 1;
        } else if let Some(name) = t.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            prefix = name.trim().to_string();
        } else if let Some(eq) = line.find('=') {
            let key = line[..eq].trim();
            let path = join(&prefix, key);
            let mut p = Parser {
                s: line.as_bytes(),
                at: eq + 1,
                base: offset,
                line: n,
                line_path: path.clone(),
                out: &mut out,
            };
            p.value(&path);
        }
        offset += raw_line.len();
    }
    out
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// The line without its comment (a `#` outside a string).
fn strip_comment(line: &str) -> &str {
    let mut in_str = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' => in_str = !in_str,
            '#' if !in_str => return &line[..i],
            _ => {}
        }
    }
    line.trim_end_matches('\n')
}

struct Parser<'a> {
    s: &'a [u8],
    at: usize,
    base: usize,
    line: usize,
    line_path: String,
    out: &'a mut Vec<Value>,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.at < self.s.len() && (self.s[self.at] as char).is_whitespace() {
            self.at += 1;
        }
    }

    fn push(&mut self, range: Range<usize>, path: &str, kind: Kind) {
        self.out.push(Value {
            range: self.base + range.start..self.base + range.end,
            path: path.to_string(),
            kind,
            line: self.line,
            line_path: self.line_path.clone(),
        });
    }

    fn value(&mut self, path: &str) {
        self.skip_ws();
        let start = self.at;
        match self.s.get(self.at) {
            Some(b'{') => {
                self.at += 1;
                loop {
                    self.skip_ws();
                    match self.s.get(self.at) {
                        Some(b'}') => {
                            self.at += 1;
                            break;
                        }
                        Some(b',') => self.at += 1,
                        None => break,
                        Some(_) => {
                            let k0 = self.at;
                            while self.at < self.s.len() && self.s[self.at] != b'=' {
                                self.at += 1;
                            }
                            let key = String::from_utf8_lossy(&self.s[k0..self.at]);
                            let key = key.trim().to_string();
                            self.at += 1;
                            self.value(&join(path, &key));
                        }
                    }
                }
                self.push(start..self.at, path, Kind::Compound);
            }
            Some(b'[') => {
                self.at += 1;
                let mut k = 0;
                loop {
                    self.skip_ws();
                    match self.s.get(self.at) {
                        Some(b']') => {
                            self.at += 1;
                            break;
                        }
                        Some(b',') => self.at += 1,
                        None => break,
                        Some(_) => {
                            self.value(&format!("{path}[{k}]"));
                            k += 1;
                        }
                    }
                }
                self.push(start..self.at, path, Kind::Compound);
            }
            Some(b'"') => {
                self.at += 1;
                while self.at < self.s.len() && self.s[self.at] != b'"' {
                    self.at += 1;
                }
                self.at += 1;
                self.push(start..self.at, path, Kind::Str);
            }
            Some(_) => {
                while self.at < self.s.len() && !b",]}".contains(&self.s[self.at]) {
                    self.at += 1;
                }
                let tok = String::from_utf8_lossy(&self.s[start..self.at]);
                let tok = tok.trim_end();
                let end = start + tok.len();
                let kind = if tok == "true" || tok == "false" {
                    Kind::Bool
                } else if tok.parse::<i64>().is_ok() {
                    Kind::Integer
                } else {
                    Kind::Float
                };
                self.push(start..end, path, kind);
            }
            None => {}
        }
    }
}

#[test]
fn scanner_names_fields_like_the_loaders() {
    let paths: Vec<String> = scan(PANDA).into_iter().map(|v| v.path).collect();
    for p in [
        "gravity[2]",
        "joints[0].dh.d",
        "joints[3].limits.q_max",
        "joints[6].link.inertia[5]",
        "joints[6].link.inertia",
        "flange.dh.d",
        "uncertainty.mass",
        "payload.com_min[1]",
        "ssl[3].b.point[2]",
        "ssl[3].b.frame",
        "name",
    ] {
        assert!(paths.iter().any(|x| x == p), "{p} not found");
    }
    let paths: Vec<String> = scan(SERVICE).into_iter().map(|v| v.path).collect();
    for p in [
        "model",
        "check.rate_hz",
        "stop_time.max_verifications",
        "stop_time.work_budget",
        "inputs.max_future",
    ] {
        assert!(paths.iter().any(|x| x == p), "{p} not found");
    }
    // Every value the scanner finds is where it says.
    for v in scan(PANDA) {
        if v.kind == Kind::Float {
            assert!(PANDA[v.range.clone()].parse::<f64>().is_ok(), "{v:?}");
        }
    }
}

// ---------------------------------------------------------------------------
// (a) arbitrary text

fn splice() -> impl Strategy<Value = (File, String)> {
    // Cut the shipped text at two points and put random TOML-ish text in
    // between (or nothing).
    (
        prop_oneof![Just(File::Service), Just(File::Model)],
        any::<prop::sample::Index>(),
        0usize..200,
        "[a-z_0-9=.,\\[\\]{}\"#+\\- \n]{0,40}",
    )
        .prop_map(|(file, at, cut, insert)| {
            let text = file.text();
            let mut a = at.index(text.len() + 1);
            while !text.is_char_boundary(a) {
                a -= 1;
            }
            let mut b = (a + cut).min(text.len());
            while !text.is_char_boundary(b) {
                b -= 1;
            }
            (file, format!("{}{}{}", &text[..a], insert, &text[b..]))
        })
}

fn arbitrary_text() -> impl Strategy<Value = (File, String)> {
    let file = prop_oneof![Just(File::Service), Just(File::Model)];
    prop_oneof![
        1 => (file.clone(), any::<String>()),
        1 => (file, "[a-z_0-9=.,\\[\\]{}\"#+\\- \n]{0,400}"),
        3 => splice(),
    ]
}

#[test]
fn arbitrary_text_never_panics() {
    run_property("arbitrary_text", arbitrary_text(), |(file, text)| {
        let l = load(file, &text);
        count(format!("{file:?} {}", label(&l)));
        check_loaded(&l)
    });
}

// ---------------------------------------------------------------------------
// (b) one edit of a shipped file

/// A hostile replacement for a value, as TOML text.
fn hostile_text() -> impl Strategy<Value = String> {
    let fixed = prop::sample::select(vec![
        "nan",
        "+nan",
        "-nan",
        "inf",
        "+inf",
        "-inf",
        "-1",
        "-1.0",
        "0",
        "0.0",
        "-0.0",
        "1",
        "2",
        "64",
        "65",
        "99",
        "100",
        "256",
        "1023",
        "1024",
        "1e308",
        "-1e308",
        "1.7976931348623157e308",
        "-1.7976931348623157e308",
        "1e309",
        "5e-324",
        "1e-320",
        "2.2250738585072014e-308",
        "99999999999999999999",
        "9223372036854775807",
        "-9223372036854775808",
        "4294967295",
        "4294967296",
        "18446744073709551615",
        "0x10",
        "1_000",
        "1e",
        ".5",
        "\"string\"",
        "\"\"",
        "true",
        "[]",
        "[1.0]",
        "{}",
        "",
        "[1024]",
        "[1, 1]",
        "[3, 0, 2]",
        "[0, 4294967295]",
        "[-1]",
    ]);
    prop_oneof![
        6 => fixed.prop_map(String::from),
        1 => any::<f64>().prop_map(|x| format!("{x:e}")),
        1 => any::<i64>().prop_map(|x| x.to_string()),
        1 => (-400i32..=400).prop_map(|e| format!("1e{e}")),
    ]
}

/// How a value is changed relative to itself.
#[derive(Debug, Clone)]
enum Replacement {
    /// By this text.
    Text(String),
    /// Multiplied by a factor (floats only; else the factor as text).
    Scale(f64),
}

/// One edit of a file.
#[derive(Debug, Clone)]
enum Edit {
    /// The value at this index (into [`scan`]) replaced.
    Replace(prop::sample::Index, Replacement),
    /// The line at this index removed.
    RemoveLine(prop::sample::Index),
    /// The key of the value at this index given twice (its line repeated,
    /// or `key = value` repeated inside its inline table).
    DuplicateKey(prop::sample::Index),
}

fn edit() -> impl Strategy<Value = Edit> {
    let replacement = prop_oneof![
        4 => hostile_text().prop_map(Replacement::Text),
        1 => prop::sample::select(vec![-1.0, 0.0, 0.5, 2.0, 10.0, 1e6, 1.0 + 1e-9, 1.0 - 1e-9])
            .prop_map(Replacement::Scale),
    ];
    prop_oneof![
        8 => (any::<prop::sample::Index>(), replacement).prop_map(|(i, r)| Edit::Replace(i, r)),
        1 => any::<prop::sample::Index>().prop_map(Edit::RemoveLine),
        1 => any::<prop::sample::Index>().prop_map(Edit::DuplicateKey),
    ]
}

/// What an edit did: the new text, and what the verdict must respect.
struct Edited {
    text: String,
    /// The edited value (for a replacement or a duplicated key).
    value: Option<Value>,
    /// The replacement text (for a replacement).
    new: Option<String>,
    /// The edit must be rejected.
    must_fail: bool,
    what: String,
}

/// The leaf key of a field path: `joints[3].link.com[1]` → `com`.
fn leaf_key(path: &str) -> &str {
    let last = path.rsplit('.').next().unwrap_or(path);
    last.split('[').next().unwrap_or(last)
}

fn apply_edit(file: File, edit: &Edit) -> Edited {
    let text = file.text();
    let values = scan(text);
    match edit {
        Edit::Replace(i, r) => {
            let v = values[i.index(values.len())].clone();
            let old = &text[v.range.clone()];
            let new = match r {
                Replacement::Text(t) => t.clone(),
                Replacement::Scale(f) => match old.parse::<f64>() {
                    Ok(x) if v.kind == Kind::Float => format!("{:?}", x * f),
                    _ => format!("{f:?}"),
                },
            };
            Edited {
                text: format!("{}{}{}", &text[..v.range.start], new, &text[v.range.end..]),
                what: format!("{} = {} (was {})", v.path, new, old),
                new: Some(new),
                value: Some(v),
                must_fail: false,
            }
        }
        Edit::RemoveLine(i) => {
            let lines: Vec<&str> = text.split_inclusive('\n').collect();
            let n = i.index(lines.len());
            let removed = lines[n];
            // No silent defaults: a line with a key or a table header is
            // required (comments and blank lines are not).
            let must_fail = !strip_comment(removed).trim().is_empty();
            let mut t = String::new();
            for (k, l) in lines.iter().enumerate() {
                if k != n {
                    t.push_str(l);
                }
            }
            Edited {
                text: t,
                value: None,
                new: None,
                must_fail,
                what: format!("line {} removed: {:?}", n + 1, removed.trim_end()),
            }
        }
        Edit::DuplicateKey(i) => {
            let v = values[i.index(values.len())].clone();
            let lines: Vec<&str> = text.split_inclusive('\n').collect();
            let key = leaf_key(&v.path);
            let nested = v.path != v.line_path && !v.path.ends_with(']');
            let t = if nested && !v.path.ends_with(']') {
                // `key = value` again right after the value, in its
                // inline table.
                let insert = format!(", {key} = {}", &text[v.range.clone()]);
                format!("{}{}{}", &text[..v.range.end], insert, &text[v.range.end..])
            } else {
                // The whole line again (a top-level key of its table).
                let mut t = String::new();
                for (k, l) in lines.iter().enumerate() {
                    t.push_str(l);
                    if k == v.line {
                        t.push_str(l);
                        if !l.ends_with('\n') {
                            t.push('\n');
                        }
                    }
                }
                t
            };
            Edited {
                text: t,
                what: format!("key {} given twice", v.path),
                value: Some(v),
                new: None,
                must_fail: true,
            }
        }
    }
}

/// A field named in an error fits the edited value: the value's own path,
/// the path of the array or table holding it (an inertia tensor is
/// checked as a whole), or the partner of a relation between two fields.
fn names_the_field(edited: &str, message: &str) -> bool {
    let mut candidates = vec![edited.to_string()];
    // `a.b[2]` → `a.b`; `a.b.c` → `a.b` (an inline table: `ssl[0].a`
    // for its frame and point).
    let mut p = edited.to_string();
    for _ in 0..2 {
        if let Some(cut) = p.rfind(['.', '[']) {
            p.truncate(cut);
            if !p.is_empty() && !p.ends_with(']') {
                candidates.push(p.clone());
            }
        }
    }
    let partners: [(&str, &str); 6] = [
        ("limits.q_max", "limits.q_min"),
        ("payload.com_max", "payload.com_min"),
        ("check.rate_hz", "check.controller_rate_hz"),
        ("stop_time.worst_case", "stop_time.min"),
        // Both ends of a capsule in the same place: reported at `b`.
        (".a.", ".b"),
        (".a.", ".a"),
    ];
    for (from, to) in partners {
        if let Some(at) = edited.find(from) {
            candidates.push(format!("{}{}", &edited[..at], to));
        }
    }
    candidates
        .iter()
        .any(|c| message.contains(&format!("`{c}`")) || message.contains(c.as_str()))
}

fn check_edit(file: File, edit: &Edit) -> Result<(), TestCaseError> {
    let e = apply_edit(file, edit);
    let l = load(file, &e.text);
    count(format!("{file:?} {}", label(&l)));
    check_loaded(&l).map_err(|err| TestCaseError::fail(format!("{}: {err}", e.what)))?;
    let accepted = matches!(l, Loaded::Service(_) | Loaded::Model(_));
    if e.must_fail {
        prop_assert!(!accepted, "{}: accepted (a silent default?)", e.what);
    }
    match (&l, &e.value) {
        (Loaded::Invalid(field, msg), Some(v)) => {
            // A value out of its range: the error names that field.
            prop_assert!(
                names_the_field(&v.path, msg),
                "{}: the error names field `{}`, not the edited one: {}",
                e.what,
                field,
                msg
            );
        }
        (Loaded::Format(msg), Some(v)) => {
            // Syntax or type: the message shows the line (toml's snippet)
            // or names the key.
            let key = leaf_key(&v.path);
            prop_assert!(
                msg.contains(key),
                "{}: the format error does not name `{}`: {}",
                e.what,
                key,
                msg
            );
        }
        _ => {}
    }
    // An accepted replacement by a non-finite number is impossible: every
    // number in both files must be finite.
    if accepted && let Some(new) = &e.new {
        let t = new.trim_start_matches(['+', '-']);
        prop_assert!(
            !(t == "nan" || t == "inf" || t == "1e309"),
            "{}: a non-finite value was accepted",
            e.what
        );
    }
    Ok(())
}

/// Finding D (first big run, docs/fuzzing.md): a centre of mass of
/// 1e154 m loaded and the barycentric box (`m c²` terms) was infinite.
/// (In the check such a model only ever gave the unverified fallback
/// `t_wc`: it failed safe, but it is a model nobody can have meant.) Now
/// every number of a model file is within ±1e6 and the error names it.
#[test]
fn finding_d_huge_finite_model_value_overflows_the_uncertainty_box() {
    let text = PANDA.replacen("com = [0.003875,", "com = [1e154,", 1);
    assert!(text != PANDA);
    // Found: Ok, with bary.intervals[0][4] = [1.8e308, inf].
    let sut = RobotModel::from_toml_str(&text);
    let e = sut.map(|m| m.bary().intervals[0]).unwrap_err();
    assert!(e.to_string().contains("joints[0].link.com[0]"), "{e}");
}

#[test]
fn value_edits_of_the_service_settings() {
    run_property("value_edits_service", edit(), |edit| {
        check_edit(File::Service, &edit)
    });
}

#[test]
fn value_edits_of_the_robot_model() {
    run_property("value_edits_model", edit(), |edit| {
        check_edit(File::Model, &edit)
    });
}

/// Hand-picked edits: the oracle is not vacuous.
#[test]
fn edit_examples() {
    let idx = |file: File, path: &str| {
        let values = scan(file.text());
        let k = values.iter().position(|v| v.path == path).unwrap();
        // An Index that maps to k for this length.
        (k, values.len())
    };
    let replace = |file: File, path: &str, new: &str| {
        let (k, n) = idx(file, path);
        let values = scan(file.text());
        assert_eq!(values.len(), n);
        let v = &values[k];
        let text = file.text();
        format!("{}{}{}", &text[..v.range.start], new, &text[v.range.end..])
    };
    let cases = [
        (File::Service, "check.rate_hz", "nan", "check.rate_hz"),
        (
            File::Service,
            "inputs.max_future",
            "-1",
            "inputs.max_future",
        ),
        (
            File::Model,
            "joints[3].limits.qd_max",
            "0",
            "joints[3].limits.qd_max",
        ),
        (
            File::Model,
            "joints[3].limits.q_max",
            "-3.5",
            "joints[3].limits.q_min",
        ),
        (
            File::Model,
            "joints[0].link.inertia[2]",
            "inf",
            "joints[0].link.inertia[2]",
        ),
        (
            File::Model,
            "payload.com_max[1]",
            "-1",
            "payload.com_min[1]",
        ),
    ];
    for (file, path, new, named) in cases {
        match load(file, &replace(file, path, new)) {
            Loaded::Invalid(field, msg) => {
                assert_eq!(field, named, "{msg}");
                assert!(names_the_field(path, &msg), "{path}: {msg}");
            }
            other => panic!("{path} = {new}: {}", label(&other)),
        }
    }
    // A string for a number: a format error showing the key.
    match load(
        File::Model,
        &replace(File::Model, "joints[2].dh.d", "\"x\""),
    ) {
        Loaded::Format(msg) => assert!(msg.contains("d ="), "{msg}"),
        other => panic!("{}", label(&other)),
    }
}
