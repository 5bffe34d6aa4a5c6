//! The malformed-URDF suite in `tests/malformed/`: each file states at its top, in comments, what
//! loading it must give, and [`check`] verifies it. Used by the test `malformed.rs` and by the
//! example `malformed_suite` (which `make memcheck` runs under valgrind).
//!
//! Expectation lines (after an optional `<?xml ?>` declaration, one per line):
//! - `<!-- error: FRAGMENT -->`: loading fails and the message contains every such fragment;
//! - `<!-- warning: FRAGMENT -->`: the model loads with exactly as many warnings as such lines,
//!   each line matching its own warning (a line starting with `accepted because` is a further
//!   fragment of the previous line's warning);
//! - `<!-- loads: WHAT -->`: the model loads without warnings;
//! - `<!-- options: floating_base -->`: load with a free-flyer; `<!-- options: strict -->`: strictly;
//!   `<!-- options: mimic -->`: with the mimic couplings (`UrdfOptions::mimic`).
//!
//! Blank lines before the expectations (and before the declaration) are skipped.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use treedyn::urdf::{model_from_urdf_file, UrdfOptions};

/// One file of the suite and what it must give.
#[derive(Debug)]
pub struct Case {
    /// The file.
    pub path: PathBuf,
    /// Fragments of the one error message.
    pub errors: Vec<String>,
    /// Fragments of the warnings: `warnings[k]` is a list of fragments of one warning.
    pub warnings: Vec<Vec<String>>,
    /// Load with a floating base.
    pub floating_base: bool,
    /// Load with `strict`.
    pub strict: bool,
    /// Load with `mimic`.
    pub mimic: bool,
}

/// What loading a case gave.
pub struct Outcome {
    /// The error message or the warnings.
    pub messages: Vec<String>,
    /// Time to load.
    pub elapsed: Duration,
}

/// The cases of `dir`, sorted by file name.
pub fn cases(dir: &Path) -> Result<Vec<Case>, String> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
        .collect();
    paths.sort();
    paths.into_iter().map(parse_case).collect()
}

fn parse_case(path: PathBuf) -> Result<Case, String> {
    let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let text = String::from_utf8_lossy(&bytes);
    let mut case = Case { path, errors: Vec::new(), warnings: Vec::new(), floating_base: false, strict: false, mimic: false };
    let mut loads = false;
    for line in text.trim_start_matches('\u{feff}').lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with("<?xml") {
            continue;
        }
        let Some(body) = line.strip_prefix("<!--").and_then(|l| l.strip_suffix("-->")) else { break };
        let Some((key, value)) = body.trim().split_once(": ") else { break };
        let value = value.trim().to_string();
        match key {
            "error" => case.errors.push(value),
            // a fragment starting with "accepted because" continues the previous warning
            "warning" if value.starts_with("accepted because") && !case.warnings.is_empty() => {
                case.warnings.last_mut().unwrap().push(value)
            }
            "warning" => case.warnings.push(vec![value]),
            "loads" => loads = true,
            "options" if value == "floating_base" => case.floating_base = true,
            "options" if value == "strict" => case.strict = true,
            "options" if value == "mimic" => case.mimic = true,
            _ => break,
        }
    }
    let kinds = usize::from(!case.errors.is_empty()) + usize::from(!case.warnings.is_empty()) + usize::from(loads);
    if kinds != 1 {
        return Err(format!("{}: needs exactly one kind of expectation (error, warning or loads) on its first lines", case.path.display()));
    }
    Ok(case)
}

/// Loads the case and checks its expectation; `Err` describes the mismatch.
pub fn check(case: &Case) -> Result<Outcome, String> {
    let name = case.path.display().to_string();
    let opts = UrdfOptions { floating_base: case.floating_base, strict: case.strict, mimic: case.mimic, ..Default::default() };
    let start = Instant::now();
    let result = model_from_urdf_file(&name, &opts);
    let elapsed = start.elapsed();
    let messages = match (&result, case.errors.is_empty()) {
        (Err(e), false) => {
            let msg = e.to_string();
            if let Some(f) = case.errors.iter().find(|f| !msg.contains(f.as_str())) {
                return Err(format!("{name}: the error\n  {msg}\nlacks\n  {f}"));
            }
            vec![msg]
        }
        (Err(e), true) => return Err(format!("{name}: should load, but: {e}")),
        (Ok(_), false) => return Err(format!("{name}: loaded, but should fail with {:?}", case.errors)),
        (Ok(m), true) => {
            if m.warnings.len() != case.warnings.len() {
                return Err(format!("{name}: {} warnings, expected {}: {:#?}", m.warnings.len(), case.warnings.len(), m.warnings));
            }
            // each expected warning matches its own actual warning
            let mut unused: Vec<&String> = m.warnings.iter().collect();
            for frags in &case.warnings {
                let Some(k) = unused.iter().position(|w| frags.iter().all(|f| w.contains(f.as_str()))) else {
                    return Err(format!("{name}: no warning contains {frags:?}; warnings: {:#?}", m.warnings));
                };
                unused.remove(k);
            }
            m.warnings.clone()
        }
    };
    Ok(Outcome { messages, elapsed })
}

/// The suite's folder.
pub fn suite_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed")
}
