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

/// Per-run means of collisions and reward over the last 50 epochs (the summary's window) of
/// `dir/metrics.csv`, summed in epoch order as the summary sums them.
fn last_50_means(dir: &Path) -> (f64, f64) {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (c, r) = (column("collisions"), column("reward"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let tail = &rows[rows.len().saturating_sub(50)..];
    let mean = |i: usize| {
        tail.iter()
            .map(|row| row[i].parse::<f32>().unwrap() as f64)
            .sum::<f64>()
            / tail.len() as f64
    };
    (mean(c), mean(r))
}

/// `estimate [low, high]` as three numbers.
fn interval(cell: &str) -> [f64; 3] {
    let numbers: Vec<f64> = cell
        .split(['[', ']', ','])
        .filter_map(|n| n.trim().parse().ok())
        .collect();
    assert_eq!(numbers.len(), 3, "{cell}");
    [numbers[0], numbers[1], numbers[2]]
}

/// `printed` is `value` to the summary's 3 decimals.
fn shows(printed: f64, value: f64) -> bool {
    (printed - value).abs() <= 0.0005 + 1e-9
}

#[test]
fn compare_prints_and_writes_a_summary_with_intervals() {
    let out = tempdir("summary");
    let run = compare(&out, "3", &["-q"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let printed = String::from_utf8_lossy(&run.stdout).into_owned();
    let written = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert_eq!(printed, written);
    let mut runs = Vec::new();
    for algo in ["rlnn", "tabular"] {
        let means: Vec<(f64, f64)> = (0..2)
            .map(|seed| last_50_means(&out.join(format!("{algo}-seed{seed}"))))
            .collect();
        let row = written
            .lines()
            .find(|l| l.starts_with(&format!("| {algo} |")))
            .unwrap_or_else(|| panic!("no {algo} row in {written}"));
        // learner, runs, clean, then mean and IQM of collisions, mean and IQM of reward.
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        assert_eq!(cells.len(), 7, "{row}");
        assert_eq!(cells[1], "2", "{row}");
        let clean = means.iter().filter(|(c, _)| *c == 0.0).count();
        assert_eq!(cells[2], format!("{clean}/2"), "{row}");
        for (k, pick) in [(3, 0), (4, 0), (5, 1), (6, 1)] {
            let values: Vec<f64> = means.iter().map(|m| [m.0, m.1][pick]).collect();
            let [estimate, low, high] = interval(cells[k]);
            // Of two runs, the mean and the interquartile mean are both their mean; a bootstrap
            // interval of either lies between the two runs' values.
            let mean = (values[0] + values[1]) / 2.0;
            assert!(
                shows(estimate, mean),
                "{algo} cell {k}: {row}, runs {values:?}"
            );
            let (least, most) = (values[0].min(values[1]), values[0].max(values[1]));
            assert!(
                low <= estimate && estimate <= high,
                "{algo} cell {k}: {row}"
            );
            assert!(
                low >= least - 0.0005 && high <= most + 0.0005,
                "{algo} cell {k}: {row}, runs {values:?}"
            );
        }
        runs.push(means);
    }
    // The probability of improvement: over the 4 pairs of an RLNN and a tabular run, the share
    // the RLNN run wins, ties counting half.
    let share = |better: fn(f64, f64) -> Option<bool>, pick: fn(&(f64, f64)) -> f64| {
        let mut wins = 0.0;
        for r in &runs[0] {
            for t in &runs[1] {
                wins += match better(pick(r), pick(t)) {
                    Some(true) => 1.0,
                    Some(false) => 0.0,
                    None => 0.5,
                };
            }
        }
        wins / 4.0
    };
    let fewer = share(|a, b| (a != b).then_some(a < b), |m| m.0);
    let more = share(|a, b| (a != b).then_some(a > b), |m| m.1);
    let sentence = written
        .lines()
        .find(|l| l.starts_with("Probability that an RLNN run beats a tabular run"))
        .unwrap_or_else(|| panic!("no probability of improvement in {written}"));
    let after = |what: &str| {
        interval(
            sentence
                .split(what)
                .nth(1)
                .unwrap()
                .split(']')
                .next()
                .unwrap(),
        )
    };
    assert!(
        shows(after("fewer collisions ")[0], fewer),
        "{sentence}: fewer collisions {fewer}"
    );
    assert!(
        shows(after("more reward ")[0], more),
        "{sentence}: more reward {more}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
