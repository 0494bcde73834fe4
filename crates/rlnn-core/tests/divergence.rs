//! A learning rate far too high: the run stops with `Error::Diverged` naming the epoch and the
//! likely cause, and the checkpoint left in the run folder is the last good one (finite, from
//! before the diverged epoch), from which a resume diverges again at the same epoch.

use rlnn_core::Error;
use rlnn_core::experiment::{
    ExperimentConfig, RunOptions, Silent, ValidConfig, files, load_checkpoint, resume, train,
};

/// Learning starts after 1000 transitions (in epoch 6 of 200 steps), and the first updates at
/// a learning rate of a million blow the network up.
fn diverging() -> ExperimentConfig {
    let mut config = ExperimentConfig::from_toml_str(
        "epochs = 30\nsteps_per_epoch = 200\ncheckpoint_every = 1\n\
         [rlnn]\nlearning_starts = 1000\n\
         [rlnn.optimizer]\nlearning_rate = 1e6\nmax_grad_norm = 0.0\n",
        "diverging.toml",
    )
    .unwrap()
    .into_inner();
    config.seed = 5;
    config
}

#[test]
fn a_huge_learning_rate_stops_with_the_epoch_after_the_last_good_checkpoint() {
    let dir = std::env::temp_dir().join(format!("rlnn-diverge-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let options = RunOptions {
        out: Some(dir.clone()),
        overwrite: false,
        ..RunOptions::default()
    };
    let err = train(
        &ValidConfig::new(diverging()).unwrap(),
        &options,
        &mut Silent,
    )
    .expect_err("must diverge");
    let Error::Diverged { epoch, ref message } = err else {
        panic!("expected Diverged, got {err}");
    };
    eprintln!("{err}");
    assert!((1..=30).contains(&epoch), "{err}");
    assert!(message.contains("learning rate"), "{err}");
    assert!(err.to_string().contains(&format!("epoch {epoch}")), "{err}");
    if epoch > 1 {
        let (_, state) = load_checkpoint(&dir.join(files::CHECKPOINT)).unwrap();
        assert_eq!(
            state.epoch,
            epoch - 1,
            "the checkpoint is the last good epoch"
        );
        assert!(state.learner.is_finite());
        assert_eq!(state.metrics.len(), epoch - 1);
        // Deterministic: resuming diverges again, at the same epoch.
        match resume(&dir, &mut Silent) {
            Err(Error::Diverged { epoch: again, .. }) => assert_eq!(again, epoch),
            other => panic!("expected Diverged again, got {other:?}"),
        }
    } else {
        panic!("learning starts in epoch 6, so epoch 1 cannot diverge: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The run folder's metrics.csv and model after `diverging()` with `checkpoint_every = k`.
fn diverged_with_checkpoints_every(k: usize, name: &str) -> (usize, String, Vec<u8>, usize) {
    let dir = std::env::temp_dir().join(format!("rlnn-diverge-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let options = RunOptions {
        out: Some(dir.clone()),
        overwrite: false,
        ..RunOptions::default()
    };
    let mut config = diverging();
    config.checkpoint_every = k;
    let err =
        train(&ValidConfig::new(config).unwrap(), &options, &mut Silent).expect_err("must diverge");
    let Error::Diverged { epoch, message } = err else {
        panic!("expected Diverged, got {err}");
    };
    assert!(
        message.contains(&format!("holds epoch {}, the last good one", epoch - 1)),
        "{message}"
    );
    let (_, state) = load_checkpoint(&dir.join(files::CHECKPOINT)).unwrap();
    let metrics = std::fs::read_to_string(dir.join(files::METRICS)).unwrap();
    let model = std::fs::read(dir.join(files::MODEL)).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (epoch, metrics, model, state.epoch)
}

#[test]
fn the_last_good_epoch_is_kept_whatever_the_checkpoint_interval() {
    // Before, with checkpoint_every = k the folder kept the last periodic checkpoint, up to
    // k - 1 epochs before the divergence. Now the run rebuilds the last good epoch (training is
    // deterministic) and writes it: the same files as with a checkpoint after every epoch.
    let (epoch, metrics, model, saved) = diverged_with_checkpoints_every(1, "every1");
    assert_eq!(saved, epoch - 1);
    for (k, name) in [(4, "every4"), (0, "never")] {
        let (e, m, w, s) = diverged_with_checkpoints_every(k, name);
        assert_eq!((e, s), (epoch, epoch - 1), "checkpoint_every = {k}");
        assert_eq!(m, metrics, "checkpoint_every = {k}: metrics.csv");
        assert_eq!(w, model, "checkpoint_every = {k}: model.safetensors");
    }
}
