//! The comparison on the sweep engine: both learners over seeds into `<algo>-seed<k>/` folders
//! and one `compare.csv`, the runs the same as alone, a rerun skipping finished runs, a folder
//! holding another config refused before any training, and `overwrite` training afresh.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rlnn_core::Error;
use rlnn_core::experiment::{
    Algo, COMPARE_TABLE, ExperimentConfig, RunOptions, Silent, SilentSweep, SweepObserver,
    SweepOptions, Trial, ValidConfig, compare, compare_trials, files, train,
};

fn config() -> ExperimentConfig {
    ExperimentConfig {
        epochs: 3,
        steps_per_epoch: 100,
        checkpoint_every: 0,
        ..ExperimentConfig::default()
    }
}

fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rlnn-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap()
}

/// Counts the trials that ran (not those skipped as finished).
#[derive(Default)]
struct Started(AtomicUsize);

impl SweepObserver for Started {
    fn trial_started(&self, _: &Trial) {
        self.0.fetch_add(1, Ordering::SeqCst);
    }
}

#[test]
fn compare_runs_both_learners_and_writes_one_table_of_their_metrics() {
    let dir = tempdir("table");
    let report = compare(
        &config(),
        &Algo::ALL,
        &[0, 1],
        &dir,
        &SweepOptions::default(),
        &SilentSweep,
    )
    .unwrap();
    assert!(report.complete && report.ran == 4, "{report:?}");
    assert_eq!(report.table, dir.join(COMPARE_TABLE));
    let table = String::from_utf8(read(&dir, COMPARE_TABLE)).unwrap();
    let mut expected = String::from("algo,seed,");
    expected.push_str(
        std::str::from_utf8(&read(&dir.join("rlnn-seed0"), files::METRICS))
            .unwrap()
            .lines()
            .next()
            .unwrap(),
    );
    expected.push('\n');
    // Learner by learner, seeds fastest; each row the run's own metrics.csv row.
    for (algo, seed) in [("rlnn", 0), ("rlnn", 1), ("tabular", 0), ("tabular", 1)] {
        let metrics = read(&dir.join(format!("{algo}-seed{seed}")), files::METRICS);
        for row in std::str::from_utf8(&metrics).unwrap().lines().skip(1) {
            expected.push_str(&format!("{algo},{seed},{row}\n"));
        }
    }
    assert_eq!(table, expected);
    assert_eq!(table.lines().count(), 1 + 4 * 3);
    // The same run alone gives the same files: the engine changes nothing.
    let alone = tempdir("alone");
    train(
        &ValidConfig::new(ExperimentConfig {
            algo: Algo::Tabular,
            seed: 1,
            ..config()
        })
        .unwrap(),
        &RunOptions {
            out: Some(alone.clone()),
            overwrite: false,
            ..RunOptions::default()
        },
        &mut Silent,
    )
    .unwrap();
    for file in [files::METRICS, files::MODEL] {
        assert_eq!(
            read(&alone, file),
            read(&dir.join("tabular-seed1"), file),
            "{file}"
        );
    }
}

#[test]
fn a_rerun_skips_finished_runs_and_overwrite_trains_them_again() {
    let dir = tempdir("rerun");
    let seeds = [0];
    compare(
        &config(),
        &[Algo::Tabular],
        &seeds,
        &dir,
        &SweepOptions::default(),
        &SilentSweep,
    )
    .unwrap();
    let first = read(&dir, COMPARE_TABLE);
    let started = Started::default();
    let report = compare(
        &config(),
        &[Algo::Tabular, Algo::Rlnn],
        &seeds,
        &dir,
        &SweepOptions::default(),
        &started,
    )
    .unwrap();
    assert_eq!((report.skipped, report.ran), (1, 1));
    assert_eq!(started.0.load(Ordering::SeqCst), 1);
    let both = String::from_utf8(read(&dir, COMPARE_TABLE)).unwrap();
    assert!(both.starts_with(std::str::from_utf8(&first).unwrap()));
    let again = Started::default();
    let fresh = SweepOptions {
        overwrite: true,
        ..SweepOptions::default()
    };
    let report = compare(
        &config(),
        &[Algo::Tabular, Algo::Rlnn],
        &seeds,
        &dir,
        &fresh,
        &again,
    )
    .unwrap();
    assert_eq!((report.skipped, report.ran), (0, 2));
    assert_eq!(again.0.load(Ordering::SeqCst), 2);
    assert_eq!(String::from_utf8(read(&dir, COMPARE_TABLE)).unwrap(), both);
}

#[test]
fn a_folder_holding_a_run_of_another_config_is_refused_before_any_training() {
    let dir = tempdir("held");
    compare(
        &config(),
        &[Algo::Tabular],
        &[1],
        &dir,
        &SweepOptions::default(),
        &SilentSweep,
    )
    .unwrap();
    let longer = ExperimentConfig {
        epochs: 4,
        ..config()
    };
    let started = Started::default();
    let err = compare(
        &longer,
        &Algo::ALL,
        &[0, 1],
        &dir,
        &SweepOptions::default(),
        &started,
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("tabular-seed1 already holds a run of another config"),
        "{err}"
    );
    assert_eq!(started.0.load(Ordering::SeqCst), 0);
    assert!(!dir.join("rlnn-seed0").exists());
}

#[test]
fn bad_learner_and_seed_lists_are_refused() {
    let c = config();
    for (algos, seeds, needle) in [
        (&[][..], &[0][..], "at least one of algos"),
        (&[Algo::Rlnn][..], &[][..], "at least one of seeds"),
        (&[Algo::Rlnn][..], &[2, 2][..], "seeds list 2 twice"),
        (
            &[Algo::Rlnn, Algo::Rlnn][..],
            &[0][..],
            "algos list rlnn twice",
        ),
    ] {
        let err = compare_trials(&c, algos, seeds).unwrap_err();
        assert!(matches!(err, Error::InvalidArgument(_)), "{err}");
        assert!(err.to_string().contains(needle), "{err}");
    }
    let bad = ExperimentConfig {
        epochs: 0,
        ..config()
    };
    assert!(matches!(
        compare_trials(&bad, &[Algo::Rlnn], &[0]),
        Err(Error::InvalidConfig { .. })
    ));
    let names: Vec<String> = compare_trials(&c, &Algo::ALL, &[3, 1])
        .unwrap()
        .into_iter()
        .map(|t| t.name)
        .collect();
    assert_eq!(
        names,
        ["rlnn-seed3", "rlnn-seed1", "tabular-seed3", "tabular-seed1"]
    );
}
