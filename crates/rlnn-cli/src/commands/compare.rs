//! `rlnn compare`: both learners over seeds 0..K on the core's sweep engine, into
//! `DIR/<algo>-seed<k>/` and `DIR/compare.csv`; a rerun skips the runs already finished. The
//! summary with intervals goes to stdout and `DIR/summary.md`.

use rlnn_core::experiment::{self, Algo, SweepOptions};

use super::{CommandResult, Failure};
use crate::cli::CompareArgs;
use crate::progress::ParallelProgress;

pub fn compare(args: CompareArgs) -> CommandResult {
    let seeds = experiment::compare_seeds("--seeds", args.seeds).map_err(|e| e.to_string())?;
    super::print_notices(&[], args.lanes.is_some());
    let (config, _) =
        super::train::resolve_config(&args.run, None, None).map_err(|e| e.to_string())?;
    let trials =
        experiment::compare_trials(&config, &Algo::ALL, &seeds).map_err(|e| e.to_string())?;
    let progress = ParallelProgress::new(&trials, config.epochs, args.run.quiet);
    crate::progress::install_stop_handler();
    let options = SweepOptions {
        overwrite: args.run.overwrite,
        ..SweepOptions::default()
    };
    let report = experiment::run_trials(
        &trials,
        &args.out,
        &options,
        &progress,
        experiment::write_compare_table,
    )
    .map_err(|e| e.to_string())?;
    progress.finish();
    if report.interrupted {
        return Err(Failure::Interrupted(format!(
            "interrupted with {} of {} runs unfinished; their checkpoints stand: rerun the same command to continue",
            report.trials - report.skipped - report.ran,
            report.trials
        )));
    }
    let summary = experiment::compare_summary(&trials, &args.out).map_err(|e| e.to_string())?;
    let summary_path = args.out.join("summary.md");
    experiment::write_atomic(&summary_path, summary.as_bytes()).map_err(|e| e.to_string())?;
    if !args.run.quiet {
        eprintln!(
            "{} runs: {} trained, {} already finished; wrote {} and {}",
            report.trials,
            report.ran,
            report.skipped,
            report.table.display(),
            summary_path.display()
        );
    }
    super::write_stdout(format_args!("{summary}"))
}
