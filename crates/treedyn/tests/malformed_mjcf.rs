//! The malformed-MJCF suite (`tests/malformed_mjcf/`, one small file per error and per warning of
//! the MJCF reader): each file states on its first lines what loading it must give
//! (`<!-- error: FRAGMENT -->`, or one `<!-- warning: FRAGMENT -->` per warning, exactly as many
//! as the reader gives) and the line the (first) message must name (`<!-- line: N -->`, 0 for a
//! message about the whole file); `<!-- options: mimic -->` loads with `MjcfOptions::mimic`;
//! every file gives its message within a second, and with `strict` every warning file is refused
//! with its first warning.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use treedyn::io::mjcf::{model_from_mjcf_file, MjcfOptions};

struct Case {
    path: PathBuf,
    errors: Vec<String>,
    warnings: Vec<String>,
    line: u32,
    mimic: bool,
}

fn cases() -> Vec<Case> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed_mjcf");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|x| x == "xml")).collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).unwrap();
            let mut c = Case { path: path.clone(), errors: Vec::new(), warnings: Vec::new(), line: u32::MAX, mimic: false };
            for l in text.lines() {
                let Some(body) = l.trim().strip_prefix("<!--").and_then(|l| l.strip_suffix("-->")) else { break };
                let (k, v) = body.trim().split_once(": ").unwrap_or_else(|| panic!("{}: bad header {l}", path.display()));
                match k {
                    "error" => c.errors.push(v.trim().into()),
                    "warning" => c.warnings.push(v.trim().into()),
                    "line" => c.line = v.trim().parse().unwrap(),
                    "options" if v.trim() == "mimic" => c.mimic = true,
                    _ => panic!("{}: unknown header {k}", path.display()),
                }
            }
            assert!(c.line != u32::MAX && (c.errors.is_empty() != c.warnings.is_empty()), "{}: needs a line and errors or warnings", path.display());
            c
        })
        .collect()
}

fn place(c: &Case) -> String {
    format!("{}:{}:", c.path.display(), c.line)
}

#[test]
fn every_malformed_mjcf_file_gives_its_message_and_line() {
    let cases = cases();
    assert!(cases.len() >= 25, "the suite lost files: {}", cases.len());
    let mut failures = Vec::new();
    for c in &cases {
        let name = c.path.to_str().unwrap();
        let start = Instant::now();
        let r = model_from_mjcf_file(name, &MjcfOptions { mimic: c.mimic, ..Default::default() });
        if start.elapsed() > Duration::from_secs(1) {
            failures.push(format!("{name}: took {:?}", start.elapsed()));
        }
        match (r, c.errors.is_empty()) {
            (Err(e), false) => {
                let msg = e.to_string();
                if let Some(f) = c.errors.iter().find(|f| !msg.contains(f.as_str())) {
                    failures.push(format!("{name}: the error\n  {msg}\nlacks\n  {f}"));
                }
                if c.line > 0 && !msg.starts_with(&place(c)) {
                    failures.push(format!("{name}: the error\n  {msg}\ndoes not start with {}", place(c)));
                }
            }
            (Err(e), true) => failures.push(format!("{name}: should load, but: {e}")),
            (Ok(_), false) => failures.push(format!("{name}: loaded, but should fail with {:?}", c.errors)),
            (Ok(m), true) => {
                if m.warnings.len() != c.warnings.len() {
                    failures.push(format!("{name}: {} warnings, expected {}: {:#?}", m.warnings.len(), c.warnings.len(), m.warnings));
                    continue;
                }
                for f in &c.warnings {
                    if !m.warnings.iter().any(|w| w.contains(f.as_str())) {
                        failures.push(format!("{name}: no warning contains {f:?}: {:#?}", m.warnings));
                    }
                }
                if c.line > 0 && !m.warnings[0].starts_with(&place(c)) {
                    failures.push(format!("{name}: the warning\n  {}\ndoes not start with {}", m.warnings[0], place(c)));
                }
                // strict refuses the file with its first warning
                match model_from_mjcf_file(name, &MjcfOptions { strict: true, mimic: c.mimic }) {
                    Ok(_) => failures.push(format!("{name}: strict loaded it")),
                    Err(e) if !e.to_string().contains("(refused: strict)") => failures.push(format!("{name}: strict: {e}")),
                    Err(_) => {}
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
