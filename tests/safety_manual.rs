//! The safety manual (`docs/safety.md`) and the tests stay one: every
//! test name it cites (`s_NN_…`) is a test function of the repository,
//! every test named after a rule is cited, and every rule `S-n` either
//! names a test of its own or says why it has none.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use std::collections::BTreeSet;
use std::path::Path;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            if !name.starts_with('.') && name != "target" {
                rust_files(&p, out);
            }
        } else if name.ends_with(".rs") {
            out.push(p);
        }
    }
}

/// `s_NN_…` identifiers in `text` (a word boundary before, the rest of
/// the identifier after).
fn rule_names(text: &str, after: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices(&format!("{after}s_")) {
        let start = i + after.len();
        let word: String = text[start..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        let b = word.as_bytes();
        if b.len() > 5 && b[2].is_ascii_digit() && b[3].is_ascii_digit() && b[4] == b'_' {
            out.insert(word);
        }
    }
    out
}

#[test]
fn the_safety_manual_cites_the_tests_that_exist() {
    let manual = std::fs::read_to_string(format!("{ROOT}/docs/safety.md")).unwrap();
    let cited = rule_names(&manual, "`");
    let mut files = Vec::new();
    for d in ["service", "client", "shm-types", "tests"] {
        rust_files(&Path::new(ROOT).join(d), &mut files);
    }
    let mut defined = BTreeSet::new();
    for f in &files {
        defined.extend(rule_names(&std::fs::read_to_string(f).unwrap(), "fn "));
    }
    let missing: Vec<_> = cited.difference(&defined).collect();
    assert!(
        missing.is_empty(),
        "cited in docs/safety.md, no such test: {missing:?}"
    );
    let uncited: Vec<_> = defined.difference(&cited).collect();
    assert!(
        uncited.is_empty(),
        "tests named after a rule, not cited: {uncited:?}"
    );
    // Every rule S-n: a test named s_nn_…, or the words "no test".
    let mut rules = 0;
    for part in manual.split("**S-").skip(1) {
        let n: String = part.chars().take_while(char::is_ascii_digit).collect();
        let Ok(n) = n.parse::<u32>() else { continue };
        if !part[n.to_string().len()..].starts_with(" — ") {
            continue;
        }
        rules += 1;
        let prefix = format!("s_{n:02}_");
        let body = part.split("\n\n").next().unwrap_or("");
        let tested = defined.iter().any(|t| t.starts_with(&prefix));
        assert!(
            tested || body.to_lowercase().contains("no test"),
            "S-{n} names no test and does not say why"
        );
    }
    assert!(
        rules >= 30,
        "only {rules} rules found: has the manual's format changed?"
    );
}
