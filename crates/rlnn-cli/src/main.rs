//! `rlnn`: train, evaluate and compare obstacle-avoidance learners; inspect and generate maps.

mod cli;
mod commands;
mod progress;

use std::process::ExitCode;

use clap::Parser;
use clap::error::ErrorKind;
use rlnn_core::one_line;

/// Every product of the batched passes goes through matrixmultiply, which allocates a 64-byte
/// aligned packing buffer per call; glibc serves each such allocation by consolidating its
/// free lists (measured in docs/BENCHMARKS.md). mimalloc serves them from a per-thread free list.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let argv: Vec<_> = std::env::args_os().collect();
    let outcome = match cli::ray_sweep(&argv) {
        Some(args) => commands::sweep::hand_over(args),
        None => match cli::Cli::try_parse_from(&argv) {
            Ok(cli) => commands::run(cli),
            Err(error) => return clap_exit(&error),
        },
    };
    exit_code(outcome)
}

fn exit_code(outcome: commands::CommandResult) -> ExitCode {
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(commands::Failure::Usage(message)) => {
            eprintln!("error: {}", one_line(&message));
            ExitCode::from(2)
        }
        Err(commands::Failure::Interrupted(message)) => {
            eprintln!("{message}");
            ExitCode::from(130)
        }
        #[cfg(not(unix))]
        Err(commands::Failure::Exit(code)) => ExitCode::from(code),
        // The reader went away (`rlnn config | head -1`): nothing is wrong with the command.
        Err(commands::Failure::Output(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            ExitCode::SUCCESS
        }
        Err(commands::Failure::Output(e)) => {
            eprintln!("error: standard output: {e}");
            ExitCode::from(2)
        }
    }
}

/// Arguments that do not parse: help and version as clap prints them (exit 0, or 2 for a bare
/// `rlnn` or `rlnn map`, which print the help), every other error as one line, exit 2.
fn clap_exit(error: &clap::Error) -> ExitCode {
    if matches!(
        error.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = error.print(); // a closed stdout is no reason to panic
        return ExitCode::from(if error.use_stderr() { 2 } else { 0 });
    }
    let mut line = usage_line(&error.render().to_string());
    if error.kind() == ErrorKind::UnknownArgument && line.ends_with("(see `rlnn sweep --help`)") {
        line.push_str(
            "; Ray's own options need --backend ray (`python -m rlnn sweep --help` lists them)",
        );
    }
    eprintln!("{line}");
    ExitCode::from(2)
}

/// clap's usage error (the error, an indented detail or a tip, a usage line, a pointer to
/// `--help`, on separate lines) as one line: `error: unexpected argument '--epoch' found; tip: a
/// similar argument exists: '--epochs' (see `rlnn train --help`)`.
fn usage_line(text: &str) -> String {
    let mut line = String::new();
    let mut command = "rlnn".to_string();
    for part in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if let Some(usage) = part.strip_prefix("Usage: ") {
            let words: Vec<&str> = usage
                .split_whitespace()
                .take_while(|w| !w.starts_with(['-', '<', '[']))
                .collect();
            command = words.join(" ");
        } else if part.starts_with("For more information") {
            continue;
        } else if line.is_empty() {
            line.push_str(part);
        } else {
            line.push_str(if part.starts_with("tip:") { "; " } else { " " });
            line.push_str(part);
        }
    }
    format!("{} (see `{command} --help`)", one_line(&line))
}
