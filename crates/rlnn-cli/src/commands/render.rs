//! `rlnn render`: a GIF or MP4 of a run, its model driving greedily or a recorded trajectory.

use rlnn_core::agent::Agent;
use rlnn_core::experiment::{TrajectoryKind, load_run, load_run_model};
use rlnn_core::render::{
    AnimationOptions, animate_policy, animate_trajectory, open_animation, renderer_for,
};
use rlnn_core::world::Map;

use super::{CommandResult, outln};
use crate::cli::RenderArgs;

pub fn render(args: RenderArgs) -> CommandResult {
    let e = |e: rlnn_core::Error| e.to_string();
    let options = AnimationOptions {
        steps: args.steps as usize,
        seed: args.seed,
        every: args.every as usize,
        width: args.width,
        ..AnimationOptions::default()
    };
    let (config, learner) = load_run_model(&args.model).map_err(e)?;
    // The run's start goes with the run's map; another map brings its own.
    let start = args.start.or(config.start.filter(|_| args.map.is_none()));
    let (map, _) =
        Map::resolve_starting_at(args.map.as_deref().unwrap_or(&config.map), start).map_err(e)?;
    // The frame size, before a file is created or ffmpeg started.
    let renderer = renderer_for(&map, &config.env, args.width).map_err(e)?;
    let points = if args.trajectory {
        let run = load_run(&args.model).map_err(e)?;
        let chosen = match args.epoch {
            Some(epoch) => run
                .trajectories
                .iter()
                .filter(|t| t.epoch == epoch)
                .collect(),
            None => {
                let last = run.trajectories.iter().map(|t| t.epoch).max();
                run.trajectories
                    .iter()
                    .filter(|t| Some(t.epoch) == last)
                    .collect::<Vec<_>>()
            }
        };
        // An epoch's full trajectory where it was recorded, else its longest stretch.
        let trajectory = chosen
            .iter()
            .find(|t| t.kind == TrajectoryKind::Full)
            .or(chosen.first())
            .ok_or_else(|| match args.epoch {
                Some(epoch) => format!(
                    "{}: no trajectory of epoch {epoch} recorded (trajectories.csv holds epochs {})",
                    args.model.display(),
                    epochs(&run.trajectories)
                ),
                None => format!(
                    "{}: no trajectories recorded (train with [trajectories] set to record some)",
                    args.model.display()
                ),
            })?;
        Some(trajectory.points.clone())
    } else {
        None
    };
    let mut out =
        open_animation(&args.out, renderer.width(), renderer.height(), args.fps).map_err(e)?;
    let done = match &points {
        Some(points) => animate_trajectory(&map, &config.env, points, &options, out.as_mut()),
        None => animate_policy(
            &map,
            &config.env,
            |obs| learner.greedy_action(obs),
            &options,
            out.as_mut(),
        ),
    }
    .and_then(|frames| out.finish().map(|()| frames));
    let frames = done.map_err(|error| {
        // No half-written animation left behind.
        let _ = std::fs::remove_file(&args.out);
        error.to_string()
    })?;
    outln!(
        "wrote {} ({frames} frames, {} x {})",
        args.out.display(),
        renderer.width(),
        renderer.height()
    );
    Ok(())
}

fn epochs(trajectories: &[rlnn_core::experiment::Trajectory]) -> String {
    let mut epochs: Vec<usize> = trajectories.iter().map(|t| t.epoch).collect();
    epochs.dedup();
    match epochs.as_slice() {
        [] => "none".into(),
        [one] => one.to_string(),
        [first, .., last] => format!("{first} to {last}"),
    }
}
