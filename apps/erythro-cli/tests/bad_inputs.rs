//! The bad inputs of `tests/bad_inputs/` at the workspace root: every case of its
//! `cases.toml` runs the erythro binary on its files and must end with the exit code and
//! the words the manifest gives, a message that shows no parser internals, and (for
//! refused input) nothing written.

use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `cases.toml`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    case: Vec<Case>,
}

/// One run of the binary.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    /// What the case shows, named in failures.
    name: String,
    /// Files of `tests/bad_inputs/` copied into the case's own scratch folder, their
    /// relative paths kept; the command runs there.
    #[serde(default)]
    files: Vec<String>,
    /// The command line after `erythro`.
    args: Vec<String>,
    /// The expected exit code (README.md, "Exit codes").
    code: i32,
    /// Words the message must contain: stderr for a failure, stdout and stderr otherwise.
    words: Vec<String>,
    /// The faults of the reliability issue the case covers (1 to 7).
    #[serde(default)]
    faults: Vec<u32>,
}

fn folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs")
}

fn manifest() -> Manifest {
    let path = folder().join("cases.toml");
    let text = std::fs::read_to_string(&path).expect("tests/bad_inputs/cases.toml is readable");
    toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every file below `dir`, as paths relative to it.
fn files_below(dir: &Path, prefix: &Path, out: &mut BTreeSet<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let entry = entry.unwrap();
        let rel = prefix.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            files_below(&entry.path(), &rel, out);
        } else {
            out.insert(rel);
        }
    }
}

/// What a message must not show: a parser's Debug output, escaped tabs, a panic, typos.
const LEAKS: &[&str] = &[
    "panicked",
    "Custom {",
    "kind: ",
    "Os {",
    "ParseError",
    "\\t",
    "\t",
    "Couln't",
    "RUST_BACKTRACE",
];

fn run_case(case: &Case) -> Result<(), String> {
    let scratch = tempfile::tempdir().unwrap();
    for f in &case.files {
        let to = scratch.path().join(f);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(folder().join(f), &to).map_err(|e| format!("copying {f}: {e}"))?;
    }
    let mut before = BTreeSet::new();
    files_below(scratch.path(), Path::new(""), &mut before);
    let out = Command::new(env!("CARGO_BIN_EXE_erythro"))
        .args(&case.args)
        .current_dir(scratch.path())
        .output()
        .expect("the erythro binary runs");
    let code = out.status.code().unwrap_or(-1);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let said = if code == 0 {
        format!("{stdout}{stderr}")
    } else {
        stderr.to_string()
    };
    let mut problems = Vec::new();
    if code != case.code {
        problems.push(format!("exit code {code}, expected {}", case.code));
    }
    if code != 0 && !stderr.starts_with("error: ") {
        problems.push("stderr does not start with \"error: \"".into());
    }
    for w in &case.words {
        if !said.contains(w.as_str()) {
            problems.push(format!("{w:?} is not in the message"));
        }
    }
    for leak in LEAKS {
        if stderr.contains(leak) {
            problems.push(format!("the message shows {leak:?}"));
        }
    }
    if case.code == 2 {
        let mut after = BTreeSet::new();
        files_below(scratch.path(), Path::new(""), &mut after);
        let new: Vec<_> = after.difference(&before).collect();
        if !new.is_empty() {
            problems.push(format!("refused input, yet it wrote {new:?}"));
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} (erythro {}):\n  {}\n  stdout: {stdout}\n  stderr: {stderr}",
            case.name,
            case.args.join(" "),
            problems.join("\n  ")
        ))
    }
}

#[test]
fn every_bad_input_ends_with_its_exit_code_and_a_clear_message() {
    let m = manifest();
    let mut on_disk = BTreeSet::new();
    files_below(&folder(), Path::new(""), &mut on_disk);
    on_disk.retain(|f| f != Path::new("cases.toml") && f != Path::new("README.md"));
    assert!(
        on_disk.len() >= 40,
        "only {} bad input files",
        on_disk.len()
    );
    let used: BTreeSet<PathBuf> = m
        .case
        .iter()
        .flat_map(|c| c.files.iter().map(PathBuf::from))
        .collect();
    let unused: Vec<_> = on_disk.difference(&used).collect();
    assert!(unused.is_empty(), "files no case uses: {unused:?}");
    let covered: BTreeSet<u32> = m.case.iter().flat_map(|c| c.faults.clone()).collect();
    for fault in 1..=6 {
        assert!(covered.contains(&fault), "no case covers fault {fault}");
    }
    let mut names = BTreeSet::new();
    for case in &m.case {
        assert!(names.insert(&case.name), "two cases named {}", case.name);
    }
    let failures: Vec<String> = m.case.iter().filter_map(|c| run_case(c).err()).collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n\n{}",
        failures.len(),
        m.case.len(),
        failures.join("\n\n")
    );
}
