//! Lane groups: lane k of a group ends bit-identical to a single run of seed k (metrics, model,
//! checkpoint), for groups of 1, 3, 5 and 11 lanes (11: a full chunk of 8 and a partial one), on
//! the defaults, on the paper's learner and with batches drawn partly from the collision memory;
//! a group stopped and resumed ends as one never stopped.

use std::ops::ControlFlow;
use std::path::Path;

use rlnn_core::Error;
use rlnn_core::experiment::{
    Algo, SilentSweep, SweepObserver, SweepOptions, SweepReport, Trial, TrialRun, compare,
};
use rlnn_core::experiment::{
    EpochReport, ExperimentConfig, LaneRun, Observer, RunOptions, Silent, ValidConfig, drive_lanes,
    files, fits_lanes, load_checkpoint, reopen_run, start_run, train,
};

/// The learner of a test's runs.
#[derive(Clone, Copy)]
enum Learner {
    Defaults,
    Paper,
    /// A quarter of every batch owed to collisions, so that most batches end with transitions
    /// of the collision memory (a lane group gathers those after the replay buffer's).
    Memory,
}

fn config(seed: u64, learner: Learner) -> ValidConfig {
    let rlnn = match learner {
        Learner::Defaults => rlnn_core::agent::RlnnConfig::default(),
        Learner::Paper => rlnn_core::agent::RlnnConfig::paper(),
        Learner::Memory => rlnn_core::agent::RlnnConfig {
            collision_share: 0.25,
            ..rlnn_core::agent::RlnnConfig::default()
        },
    };
    let base = ExperimentConfig {
        rlnn,
        ..ExperimentConfig::default()
    };
    ValidConfig::new(ExperimentConfig {
        seed,
        epochs: 4,
        steps_per_epoch: 400,
        checkpoint_every: 2,
        ..base
    })
    .unwrap()
}

/// A temporary folder of this test process, removed when dropped.
struct Scratch(std::path::PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("rlnn-lanes-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn run_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = [files::METRICS, files::TRAJECTORIES, files::MODEL]
        .iter()
        .map(|name| (name.to_string(), std::fs::read(dir.join(name)).unwrap()))
        .collect();
    // The checkpoint also holds wall times, which differ from run to run: compare what it holds
    // of the run itself.
    let (_, state) = load_checkpoint(&dir.join(files::CHECKPOINT)).unwrap();
    let held = (state.epoch, &state.learner, &state.env, &state.metrics);
    out.push((
        "checkpoint state".into(),
        serde_json::to_vec(&held).unwrap(),
    ));
    out
}

fn assert_same(alone: &Path, grouped: &Path, what: &str) {
    for ((name, a), (_, b)) in run_files(alone).into_iter().zip(run_files(grouped)) {
        assert!(a == b, "{what}: {name} differs from the single run's");
    }
}

fn single(seed: u64, learner: Learner, dir: &Path) {
    let options = RunOptions {
        out: Some(dir.to_path_buf()),
        overwrite: false,
    };
    train(&config(seed, learner), &options, &mut Silent).unwrap();
}

#[test]
fn lane_k_is_bit_identical_to_the_single_run_of_seed_k() {
    let tmp = Scratch::new("identical");
    for (lanes, learner) in [
        (1, Learner::Defaults),
        (3, Learner::Paper),
        (5, Learner::Memory),
        (11, Learner::Defaults),
    ] {
        let seeds: Vec<u64> = (0..lanes).map(|k| 5 + k as u64).collect();
        let mut observers: Vec<Silent> = seeds.iter().map(|_| Silent).collect();
        let runs = seeds
            .iter()
            .zip(&mut observers)
            .map(|(&seed, observer)| {
                let dir = tmp.path().join(format!("lanes{lanes}-{seed}"));
                let options = RunOptions {
                    out: Some(dir.clone()),
                    overwrite: false,
                };
                LaneRun {
                    trainer: start_run(&config(seed, learner), &options).unwrap(),
                    dir: Some(dir),
                    observer: observer as &mut dyn Observer,
                }
            })
            .collect();
        for result in drive_lanes(runs).unwrap() {
            result.unwrap();
        }
        for &seed in &seeds {
            let alone = tmp.path().join(format!("single{lanes}-{seed}"));
            single(seed, learner, &alone);
            let grouped = tmp.path().join(format!("lanes{lanes}-{seed}"));
            assert_same(&alone, &grouped, &format!("{lanes} lanes, seed {seed}"));
        }
    }
}

/// Stops the group after `at` epochs.
struct StopAt(usize);

impl Observer for StopAt {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()> {
        if report.metrics.epoch >= self.0 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

#[test]
fn a_group_stopped_and_resumed_ends_as_one_never_stopped() {
    let tmp = Scratch::new("resume");
    let seeds = [0_u64, 1, 2];
    let dir = |seed: u64| tmp.path().join(format!("seed{seed}"));
    // Stopped after epoch 3: between the periodic checkpoints of epochs 2 and 4.
    let mut stops: Vec<StopAt> = seeds.iter().map(|_| StopAt(3)).collect();
    let runs = seeds
        .iter()
        .zip(&mut stops)
        .map(|(&seed, observer)| {
            let options = RunOptions {
                out: Some(dir(seed)),
                overwrite: false,
            };
            LaneRun {
                trainer: start_run(&config(seed, Learner::Defaults), &options).unwrap(),
                dir: Some(dir(seed)),
                observer: observer as &mut dyn Observer,
            }
        })
        .collect();
    for result in drive_lanes(runs).unwrap() {
        assert!(matches!(result, Err(Error::Interrupted { epoch: 3 })));
    }
    let mut silent: Vec<Silent> = seeds.iter().map(|_| Silent).collect();
    let runs = seeds
        .iter()
        .zip(&mut silent)
        .map(|(&seed, observer)| LaneRun {
            trainer: reopen_run(&dir(seed)).unwrap(),
            dir: Some(dir(seed)),
            observer: observer as &mut dyn Observer,
        })
        .collect();
    for result in drive_lanes(runs).unwrap() {
        assert_eq!(result.unwrap().metrics.len(), 4);
    }
    for seed in seeds {
        let alone = tmp.path().join(format!("alone{seed}"));
        single(seed, Learner::Defaults, &alone);
        assert_same(&alone, &dir(seed), &format!("resumed group, seed {seed}"));
    }
}

#[test]
fn groups_refuse_runs_that_cannot_share_them() {
    let other_gamma = ValidConfig::new(ExperimentConfig {
        rlnn: rlnn_core::agent::RlnnConfig {
            gamma: 0.9,
            ..Default::default()
        },
        ..(*config(1, Learner::Defaults)).clone()
    })
    .unwrap();
    let mut observers = [Silent, Silent];
    let [a, b] = &mut observers;
    let runs = vec![
        LaneRun {
            trainer: start_run(&config(0, Learner::Defaults), &RunOptions::default()).unwrap(),
            dir: None,
            observer: a,
        },
        LaneRun {
            trainer: start_run(&other_gamma, &RunOptions::default()).unwrap(),
            dir: None,
            observer: b,
        },
    ];
    let err = drive_lanes(runs).expect_err("configs differ");
    assert!(err.to_string().contains("but for the seed"), "{err}");
    let tabular = ValidConfig::new(ExperimentConfig {
        algo: rlnn_core::experiment::Algo::Tabular,
        ..(*config(0, Learner::Defaults)).clone()
    })
    .unwrap();
    assert!(!fits_lanes(&tabular));
    assert!(fits_lanes(&config(0, Learner::Defaults)));
}

/// Both learners over seeds `0..seeds`, `epochs` of `steps` steps each without checkpoints, on
/// two workers in lane groups of at most `lanes`, into `out`.
fn compare_both(
    out: &Path,
    seeds: u64,
    (epochs, steps): (usize, usize),
    lanes: usize,
    observer: &dyn SweepObserver,
) -> SweepReport {
    let base = ExperimentConfig {
        epochs,
        steps_per_epoch: steps,
        checkpoint_every: 0,
        ..ExperimentConfig::default()
    };
    let options = SweepOptions {
        workers: 2,
        lanes,
        ..SweepOptions::default()
    };
    let seeds: Vec<u64> = (0..seeds).collect();
    let algos = [Algo::Rlnn, Algo::Tabular];
    compare(&base, &algos, &seeds, out, &options, observer).unwrap()
}

#[test]
fn a_comparison_in_lane_groups_writes_the_table_of_its_runs_alone() {
    let tmp = Scratch::new("compare");
    let table = |lanes: usize| {
        let out = tmp.path().join(format!("lanes{lanes}"));
        let report = compare_both(&out, 5, (3, 300), lanes, &SilentSweep);
        assert!(report.complete && report.ran == 10);
        // Lanes 3 on 2 threads: the five RLNN runs in groups of 3 and 2, the tabular runs alone.
        let grouped = if lanes > 1 { 5 } else { 0 };
        assert_eq!(report.in_lanes, grouped, "runs trained in lane groups");
        std::fs::read(out.join("compare.csv")).unwrap()
    };
    assert!(table(3) == table(1), "the tables differ");
}

/// Records, trial by trial, when each started and finished.
#[derive(Default)]
struct Timeline(std::sync::Mutex<Vec<(Algo, bool, std::time::Instant)>>);

impl SweepObserver for Timeline {
    fn trial_started(&self, trial: &Trial) {
        let now = std::time::Instant::now();
        self.0.lock().unwrap().push((trial.config.algo, true, now));
    }

    fn trial_done(&self, trial: &Trial, _run: &TrialRun) {
        let now = std::time::Instant::now();
        self.0.lock().unwrap().push((trial.config.algo, false, now));
    }
}

#[test]
fn lane_groups_start_before_the_runs_alone() {
    // Two lane groups and four short tabular runs on two threads: both groups must start at
    // once. A parallel iterator's halves put the second group behind the tabular runs of its
    // thread's half, where it started only after they had finished.
    let tmp = Scratch::new("order");
    let timeline = Timeline::default();
    let report = compare_both(tmp.path(), 4, (2, 400), 2, &timeline);
    assert!(report.complete && report.in_lanes == 4);
    let events = timeline.0.into_inner().unwrap();
    let last_lane_start = events
        .iter()
        .filter(|&&(algo, started, _)| algo == Algo::Rlnn && started)
        .map(|&(_, _, at)| at)
        .max()
        .unwrap();
    let first_alone_end = events
        .iter()
        .filter(|&&(algo, started, _)| algo == Algo::Tabular && !started)
        .map(|&(_, _, at)| at)
        .min()
        .unwrap();
    assert!(
        last_lane_start < first_alone_end,
        "a lane group waited for a run alone to finish"
    );
}

/// Each report's epoch, and its place among the group's reports of the epoch and their count.
type Seen = Vec<(usize, Option<(usize, usize)>)>;

/// Records where each epoch report of a group falls among the group's reports.
struct Places<'a>(&'a std::cell::RefCell<Seen>);

impl Observer for Places<'_> {
    fn epoch_done(&mut self, report: &EpochReport<'_>) -> ControlFlow<()> {
        let slot = report.lane.map(|s| (s.index, s.count));
        self.0.borrow_mut().push((report.metrics.epoch, slot));
        ControlFlow::Continue(())
    }
}

#[test]
fn each_lane_report_says_its_place_among_the_epochs_reports() {
    let seen = std::cell::RefCell::new(Vec::new());
    let mut observers: Vec<Places<'_>> = (0..3).map(|_| Places(&seen)).collect();
    let runs = observers
        .iter_mut()
        .enumerate()
        .map(|(seed, observer)| LaneRun {
            trainer: start_run(
                &config(seed as u64, Learner::Defaults),
                &RunOptions::default(),
            )
            .unwrap(),
            dir: None,
            observer: observer as &mut dyn Observer,
        })
        .collect();
    for result in drive_lanes(runs).unwrap() {
        result.unwrap();
    }
    let expected: Vec<_> = (1..=4)
        .flat_map(|epoch| (0..3).map(move |k| (epoch, Some((k, 3)))))
        .collect();
    assert_eq!(*seen.borrow(), expected);
    // A run alone is in no group.
    seen.borrow_mut().clear();
    train(
        &config(0, Learner::Defaults),
        &RunOptions::default(),
        &mut Places(&seen),
    )
    .unwrap();
    assert_eq!(
        *seen.borrow(),
        (1..=4).map(|e| (e, None)).collect::<Vec<_>>()
    );
}

#[test]
fn lane_groups_split_each_config_over_the_workers_and_leave_the_rest_alone() {
    let spec = rlnn_core::experiment::SweepSpec::from_toml_str(
        "seeds = [0, 1, 2, 3, 4]\nalgos = [\"rlnn\", \"tabular\"]\n[params]\n\"rlnn.network.hidden\" = [8, 16]\n",
        "spec",
        None,
    )
    .unwrap();
    let trials = spec.expand().unwrap();
    let pending: Vec<&Trial> = trials.iter().collect();
    let groups = rlnn_core::experiment::lane_groups(&pending, 4, 2);
    let described: Vec<Vec<(&str, usize, u64)>> = groups
        .iter()
        .map(|g| {
            g.iter()
                .map(|&i| {
                    let c = &trials[i].config;
                    (c.algo.name(), c.rlnn.network.hidden, c.seed)
                })
                .collect()
        })
        .collect();
    // Five seeds of a config on two workers: groups of three and two (at most the cap of 4).
    let rlnn = |hidden, seeds: &[u64]| seeds.iter().map(|&s| ("rlnn", hidden, s)).collect();
    let expected_groups: Vec<Vec<_>> = vec![
        rlnn(8, &[0, 1, 2]),
        rlnn(8, &[3, 4]),
        rlnn(16, &[0, 1, 2]),
        rlnn(16, &[3, 4]),
    ];
    assert_eq!(described[..4], expected_groups[..]);
    // The tabular trials after them, each alone, in the sweep's order.
    let alone: Vec<usize> = groups[4..].iter().map(|g| g[0]).collect();
    assert!(groups[4..].iter().all(|g| g.len() == 1));
    let tabular: Vec<usize> = (0..trials.len())
        .filter(|&i| trials[i].config.algo.name() == "tabular")
        .collect();
    assert_eq!(alone, tabular);
    // A cap of 1: every trial alone, in order.
    let one = rlnn_core::experiment::lane_groups(&pending, 1, 2);
    assert_eq!(one, (0..trials.len()).map(|i| vec![i]).collect::<Vec<_>>());
}
