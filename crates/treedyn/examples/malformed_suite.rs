//! Loads every file of the malformed-URDF suite (`crates/treedyn/tests/malformed/`, or the folder
//! given as the first argument) and checks its expected message; exits with status 1 on a
//! mismatch. `make memcheck` runs it under valgrind.

#[path = "../tests/malformed_check/mod.rs"]
mod malformed_check;

fn main() {
    let dir = std::env::args().nth(1).map(std::path::PathBuf::from).unwrap_or_else(malformed_check::suite_dir);
    let cases = match malformed_check::cases(&dir) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let mut failed = 0;
    for case in &cases {
        match malformed_check::check(case) {
            Ok(o) => println!("ok    {} ({:.1} ms)", case.path.display(), o.elapsed.as_secs_f64() * 1e3),
            Err(e) => {
                failed += 1;
                println!("FAIL  {e}");
            }
        }
    }
    println!("{} files, {failed} failed", cases.len());
    if failed > 0 || cases.is_empty() {
        std::process::exit(1);
    }
}
