//! `rlnn compare` on the sweep engine: the run folders and compare.csv, a rerun that keeps the
//! finished runs, `--overwrite` training them again, and a folder of another config refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rlnn-compare-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// `rlnn compare` of 2 seeds, `epochs` epochs of 50 steps, into `out`.
fn compare(out: &Path, epochs: &str, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlnn"))
        .args([
            "compare",
            "--seeds",
            "2",
            "--steps-per-epoch",
            "50",
            "--epochs",
            epochs,
        ])
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("the binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The command succeeded and its last words said `summary`.
fn assert_done(out: &Output, summary: &str) {
    assert!(out.status.success(), "{}", stderr(out));
    assert!(stderr(out).contains(summary), "{}", stderr(out));
}

#[test]
fn compare_writes_every_run_and_the_table_and_a_rerun_keeps_them() {
    let out = tempdir("runs");
    assert_done(
        &compare(&out, "2", &[]),
        "4 runs: 4 trained, 0 already finished",
    );
    let table = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + 4 * 2, "{table}");
    for name in ["rlnn-seed0", "rlnn-seed1", "tabular-seed0", "tabular-seed1"] {
        let metrics = std::fs::read_to_string(out.join(name).join("metrics.csv")).unwrap();
        let (algo, seed) = name.split_once("-seed").unwrap();
        for row in metrics.lines().skip(1) {
            assert!(
                table.contains(&format!("\n{algo},{seed},{row}\n")),
                "{name}: {row}"
            );
        }
    }
    assert_done(
        &compare(&out, "2", &[]),
        "4 runs: 0 trained, 4 already finished",
    );
    let fresh = compare(&out, "2", &["--overwrite", "--quiet"]);
    assert!(fresh.status.success(), "{}", stderr(&fresh));
    assert!(stderr(&fresh).is_empty(), "{}", stderr(&fresh));
    assert_eq!(
        std::fs::read_to_string(out.join("compare.csv")).unwrap(),
        table
    );
    // Other settings into the same folder: refused in one line, naming the run.
    let other = compare(&out, "3", &[]);
    let err = stderr(&other);
    assert_eq!(other.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("rlnn-seed0 already holds a run of another config"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn compare_prints_and_writes_a_summary_with_intervals() {
    let out = tempdir("summary");
    let run = compare(&out, "3", &["-q"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let printed = String::from_utf8_lossy(&run.stdout).into_owned();
    let written = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert_eq!(printed, written);
    let rows: Vec<&str> = written
        .lines()
        .filter(|l| l.starts_with("| rlnn") || l.starts_with("| tabular"))
        .collect();
    assert_eq!(rows.len(), 2, "{written}");
    for row in rows {
        // learner, runs, clean, then four "estimate [low, high]" cells.
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        assert_eq!(cells[1], "2", "{row}");
        for cell in &cells[3..7] {
            let numbers: Vec<f64> = cell
                .split(['[', ']', ','])
                .filter_map(|n| n.trim().parse().ok())
                .collect();
            assert_eq!(numbers.len(), 3, "{cell}");
            assert!(
                numbers[1] <= numbers[0] && numbers[0] <= numbers[2],
                "{cell}"
            );
        }
    }
    assert!(
        written.contains("Probability that an RLNN run beats a tabular run"),
        "{written}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
