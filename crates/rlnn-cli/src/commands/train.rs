//! `rlnn train`, `rlnn eval`: settings from flags and config, then the core.

use std::path::PathBuf;

use rlnn_core::Error;
use rlnn_core::experiment::{
    self, Algo, Learner, Overrides, RunOptions, ValidConfig, evaluate, evaluate_episodes,
    load_run_model, run_map, summarize_episodes,
};
use rlnn_core::world::Map;

use super::{CommandResult, failure, outln};
use crate::cli::{EvalArgs, RunArgs, TrainArgs};
use crate::progress::RunProgress;

/// The config of `args`: the file (or defaults) with the flags over it (and `algo` and `seed`,
/// which only `train` has), validated, and its map.
pub(super) fn resolve_config(
    args: &RunArgs,
    algo: Option<Algo>,
    seed: Option<u64>,
) -> Result<(ValidConfig, Map), Error> {
    let overrides = Overrides {
        map: args.map.clone(),
        algo,
        epochs: args.epochs,
        steps_per_epoch: args.steps_per_epoch,
        seed,
        checkpoint_every: args.checkpoint_every,
        robots: args.robots,
        learners: args.learners,
        start: args.start,
    };
    let config = overrides.resolve(args.config.as_deref())?;
    let map = config.load_map()?;
    Ok((config, map))
}

fn report_done(output: &experiment::RunOutput, quiet: bool) {
    if quiet {
        return;
    }
    let s = &output.summary;
    eprintln!(
        "{} seed {}: {} epochs in {:.2} s ({:.0} steps/s); last {} epochs: {:.2} collisions, {:.2} reward, {:.1}% coverage per epoch",
        s.algo.name(),
        s.seed,
        s.epochs,
        s.wall_seconds,
        s.steps_per_second,
        s.last_50.epochs,
        s.last_50.collisions,
        s.last_50.reward,
        100.0 * s.last_50.coverage
    );
    if let Some(dir) = &output.dir {
        eprintln!("wrote {}", dir.display());
    }
}

pub fn train(args: TrainArgs) -> CommandResult {
    let quiet = args.run.quiet;
    if let Some(dir) = &args.resume {
        let (config, state) = experiment::load_checkpoint(&dir.join(experiment::files::CHECKPOINT))
            .map_err(|e| e.to_string())?;
        let mut progress = RunProgress::new(
            &format!("{} seed {}", config.algo.name(), config.seed),
            config.epochs,
            state.epoch,
            quiet,
        );
        drop(state);
        crate::progress::install_stop_handler();
        let output = experiment::resume_with(dir, args.tensorboard.as_deref(), &mut progress)
            .map_err(|e| failure(e, Some(dir)))?;
        progress.finish();
        report_done(&output, quiet);
        return Ok(());
    }
    let (config, map) =
        resolve_config(&args.run, args.algo, args.seed).map_err(|e| e.to_string())?;
    let out = args.out.unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/{}__{}__{}",
            map.name,
            config.algo.name(),
            config.seed
        ))
    });
    let mut progress = RunProgress::new(
        &format!("{} seed {}", config.algo.name(), config.seed),
        config.epochs,
        0,
        quiet,
    );
    let options = RunOptions {
        out: Some(out.clone()),
        overwrite: args.run.overwrite,
        tensorboard: args.tensorboard,
    };
    crate::progress::install_stop_handler();
    // A value the config passed but the run refused (a too-fine coverage_cell) names the file.
    let source = args.run.config.as_ref().map(|p| p.display().to_string());
    let output =
        experiment::train(&config, &options, &mut progress).map_err(|e| match &source {
            Some(source) => failure(e.in_source(source), Some(&out)),
            None => failure(e, Some(&out)),
        })?;
    progress.finish();
    report_done(&output, quiet);
    Ok(())
}

pub fn eval(args: EvalArgs) -> CommandResult {
    let (config, learner) = load_run_model(&args.model).map_err(|e| e.to_string())?;
    // The run's start goes with the run's map; another map brings its own.
    let map = match &args.map {
        Some(name) => Map::resolve_starting_at(name, args.start).map(|(map, _)| map),
        None => run_map(&args.model, &config, args.start),
    }
    .map_err(|e| e.to_string())?;
    if let Some(episodes) = args.episodes {
        return eval_episodes(&args, &config, &learner, &map, episodes);
    }
    let result = evaluate(
        &learner,
        &map,
        &config.env,
        &config.task,
        args.steps,
        args.seed,
        config.coverage_cell,
    )
    .map_err(|e| e.to_string())?;
    if args.json {
        outln!("{}", serde_json::to_string(&result).expect("serialisable"));
    } else {
        outln!(
            "{} on `{}`, {} greedy steps: {} collisions, reward {:.2}, coverage {:.1}%, forward {:.1}%",
            learner.algo().name(),
            map.name,
            result.steps,
            result.collisions,
            result.reward,
            100.0 * result.coverage,
            100.0 * result.forward_share
        );
        if let Some(goal) = &result.goal {
            outln!(
                "goal task: {} episodes ended, {} reached ({:.1}% success), {} timeouts, {} \
                 collisions, SPL {:.3}, {:.1} steps to a goal",
                goal.episodes,
                goal.successes,
                100.0 * goal.success_rate,
                goal.timeouts,
                goal.collision_ends,
                goal.spl,
                goal.mean_steps_to_goal
            );
        }
    }
    Ok(())
}

/// `rlnn eval --episodes N`: one greedy episode per seed `--seed`..`--seed + N`.
fn eval_episodes(
    args: &EvalArgs,
    config: &ValidConfig,
    learner: &Learner,
    map: &Map,
    episodes: usize,
) -> CommandResult {
    let seeds: Vec<u64> = (0..episodes as u64)
        .map(|k| args.seed.wrapping_add(k))
        .collect();
    let records = evaluate_episodes(learner, map, &config.env, &config.task, &seeds)
        .map_err(|e| e.to_string())?;
    let summary = summarize_episodes(&records);
    if args.json {
        let out = serde_json::json!({ "summary": summary, "episodes": records });
        outln!("{out}");
        return Ok(());
    }
    let collided = summary.collision_ends as f64 / summary.episodes as f64;
    outln!(
        "{} on `{}`, {} greedy episodes (seeds {}..{}): {:.1}% success, SPL {:.3}, {:.2} \
         collisions an episode, {} timeouts, {:.1} steps to a goal",
        learner.algo().name(),
        map.name,
        summary.episodes,
        args.seed,
        args.seed.wrapping_add(episodes as u64 - 1),
        100.0 * summary.success_rate,
        summary.spl,
        collided,
        summary.timeouts,
        summary.mean_steps_to_goal
    );
    Ok(())
}
