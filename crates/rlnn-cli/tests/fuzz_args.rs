//! Fuzzing the command line: random argument vectors run against the real `rlnn` binary.
//!
//! Each case picks a command path (a real subcommand, a partial one, none, or junk), then up to
//! seven flags drawn from every subcommand's real flags (so most are misplaced) and a few made-up
//! ones, each followed by a value drawn for its kind: numbers that break parsers (negative,
//! fractional, `nan`, beyond 64 bits, non-ASCII digits), paths to valid and broken files, folders,
//! devices (`/dev/zero`, `/dev/null`) and places that take no files, strings with newlines,
//! non-UTF-8 bytes. It asserts that the process
//!
//! - ends within 30 s (no hang) by exiting, not by a signal, within 8 GiB of address space;
//! - exits 0 or 2, never 101 (a panic) or anything else;
//! - on exit 2 writes exactly one line to stderr, starting `error: ` (except a bare `rlnn`,
//!   `rlnn map` or `rlnn bench`, which print their help, as clap does).
//!
//! Budgets are kept small so that valid runs finish in milliseconds: `--epochs`,
//! `--steps-per-epoch`, `--steps` and `--seeds` take small or broken values only, and a train,
//! compare, eval or bench command always gets them (a second copy drawn at random makes clap
//! refuse the repeat, which is also tested). Huge valid budgets are the core's range checks,
//! fuzzed in rlnn-core's `fuzz_inputs.rs`.
//!
//! `cargo test` runs 24 cases; `RLNN_FUZZ_CASES=10000` runs a long campaign (the counts
//! measured are in docs/RELIABILITY.md).

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{TestCaseError, TestRunner};

use crate::common;

use common::{BIN, rlnn as output};

/// Longer than any valid command the generator can build takes (a few seconds at most).
const TIMEOUT: Duration = Duration::from_secs(30);

/// Files the cases point at, made once: valid and broken maps, configs and a finished run.
struct Fixtures {
    dir: PathBuf,
}

impl Fixtures {
    /// The finished run's files and their bytes, by name: a refused command must leave them so.
    fn run_files(&self) -> Vec<(String, Vec<u8>)> {
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(self.dir.join("run"))
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| e.file_type().unwrap().is_file())
            .map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                (name, std::fs::read(e.path()).unwrap())
            })
            .collect();
        files.sort();
        files
    }
}

fn fixtures() -> &'static Fixtures {
    static FIXTURES: OnceLock<Fixtures> = OnceLock::new();
    FIXTURES.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("rlnn-fuzz-args-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("work")).unwrap();
        let write = |name: &str, text: &[u8]| std::fs::write(dir.join(name), text).unwrap();
        write(
            "small.toml",
            b"epochs = 2\nsteps_per_epoch = 20\ncheckpoint_every = 1\n",
        );
        write("bad-config.toml", b"[rlnn]\ngamma = 1.5\n");
        write("unknown-key.toml", b"epoch_count = 3\n");
        write(
            "bad-map.toml",
            b"name = \"b\"\n[arena]\nwidth = 5.0\nheight = 5.0\n[start]\nx = 1.0\ny = 1.0\n[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = -2.0\n",
        );
        write("garbage.bin", &[0xff, 0x00, 0xfe, 0x7f, 0x80, 0x0a, 0x5b]);
        write("empty.toml", b"");
        write(
            "sweep.toml",
            b"seeds = [0]\n[base]\nepochs = 2\nsteps_per_epoch = 20\n[params]\n\"rlnn.network.hidden\" = [4, 8]\n",
        );
        let run = |args: &[&str]| {
            let out = Command::new(BIN).args(args).output().unwrap();
            assert!(out.status.success(), "{:?}: {out:?}", args);
        };
        let path = |name: &str| dir.join(name).to_str().unwrap().to_string();
        run(&["map", "gen", "--seed", "1", "--obstacles", "4", "--out", &path("map.toml")]);
        run(&[
            "train",
            "--config",
            &path("small.toml"),
            "--map",
            &path("map.toml"),
            "--out",
            &path("run"),
            "--quiet",
        ]);
        Fixtures { dir }
    })
}

/// A value for a flag, chosen by kind. `Fixture` values name files under the fixtures folder.
#[derive(Debug, Clone)]
enum Value {
    Text(&'static str),
    Fixture(&'static str),
    Bytes(Vec<u8>),
    Owned(String),
}

impl Value {
    fn to_os(&self, fixtures: &Fixtures) -> OsString {
        match self {
            Value::Text(t) => OsString::from(t),
            Value::Fixture(name) => fixtures.dir.join(name).into_os_string(),
            Value::Bytes(b) => OsString::from_vec(b.clone()),
            Value::Owned(s) => OsString::from(s),
        }
    }
}

/// Numbers that break parsers, for flags whose large values are harmless.
const NUMBERS: &[&str] = &[
    "0",
    "1",
    "2",
    "7",
    "-1",
    "+3",
    "1.5",
    "-0",
    "nan",
    "inf",
    "1e3",
    "0x10",
    "",
    " ",
    "٣",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999",
    "many",
];
/// Budgets: small or broken, never a large valid count.
const BUDGETS: &[&str] = &["1", "2", "3", "+2"];
const BROKEN_BUDGETS: &[&str] = &[
    "0",
    "-1",
    "1.5",
    "nan",
    "",
    "٣",
    "0x2",
    "18446744073709551616",
    "-18446744073709551616",
    "few",
];

/// A budget: valid and small 3 times in 4.
fn budget() -> BoxedStrategy<Value> {
    prop_oneof![3 => pick(BUDGETS), 1 => pick(BROKEN_BUDGETS)].boxed()
}
const FLOATS: &[&str] = &[
    "8", "4", "0.7", "0", "-1", "nan", "inf", "-inf", "1e30", "1e-30", "1000", "1001", "0.1",
    "abc", "",
];
const MAPS: &[&str] = &["paper", "empty", "corridor", "nowhere", "", "PAPER", "-"];
const ALGOS: &[&str] = &["rlnn", "tabular", "sarsa", "", "RLNN"];
const BACKENDS: &[&str] = &["local", "ray", "slurm", ""];
/// Paths under the fixtures folder.
const FIXTURE_FILES: &[&str] = &[
    "small.toml",
    "bad-config.toml",
    "unknown-key.toml",
    "bad-map.toml",
    "map.toml",
    "garbage.bin",
    "empty.toml",
    "sweep.toml",
    "run",
    "run/config.toml",
    "run/model.safetensors",
    "run/checkpoint.bin",
    "missing.toml",
    "",
];
/// Paths outside it: absent, folders, devices, places that take no files.
const SYSTEM_PATHS: &[&str] = &[
    "/nonexistent/x.toml",
    "/proc/nope",
    "/sys/kernel",
    "/dev/null",
    "/dev/zero",
    "/dev/urandom",
    "/",
    ".",
    "",
    "-",
];
/// Output files (export's --onnx, render's --out): fresh names, the scratch folder's regular
/// file and pipe, a run's own files, a folder and a device.
const TARGETS: &[&str] = &[
    "out.onnx",
    "x.gif",
    "v.mp4",
    "file",
    "fifo",
    "run/model.safetensors",
    "run/metrics.csv",
    "run/checkpoint.bin",
    "run/config.toml",
    "run",
    "/dev/null",
    "",
];
/// Output folders: fresh ones in the case's scratch folder, a file, and unwritable places.
const OUTS: &[&str] = &[
    "a",
    "b/c",
    "file",
    ".",
    "runs/compare",
    "/proc/nope",
    "/sys/kernel",
    "",
];

#[derive(Debug, Clone, Copy)]
enum Kind {
    Switch,
    Number,
    Budget,
    Float,
    Map,
    Algo,
    Backend,
    Path,
    Run,
    Out,
    Target,
    Free,
}

/// Every flag of every subcommand, with the kind of value it takes.
const FLAGS: &[(&str, Kind)] = &[
    ("--seed", Kind::Number),
    ("--obstacles", Kind::Number),
    ("--width", Kind::Float),
    ("--height", Kind::Float),
    ("--min-gap", Kind::Float),
    ("--out", Kind::Out),
    ("--map", Kind::Map),
    ("--steps", Kind::Budget),
    ("--json", Kind::Switch),
    ("--config", Kind::Path),
    ("--epochs", Kind::Budget),
    ("--steps-per-epoch", Kind::Budget),
    ("--checkpoint-every", Kind::Number),
    ("--overwrite", Kind::Switch),
    ("--quiet", Kind::Switch),
    ("-q", Kind::Switch),
    ("--algo", Kind::Algo),
    ("--resume", Kind::Run),
    ("--model", Kind::Run),
    ("--seeds", Kind::Budget),
    ("--backend", Kind::Backend),
    ("--address", Kind::Free),
    ("--workers", Kind::Budget),
    ("--worlds", Kind::Budget),
    ("--max-trials", Kind::Budget),
    ("--lanes", Kind::Budget),
    ("--onnx", Kind::Target),
    ("--every", Kind::Budget),
    ("--fps", Kind::Float),
    ("--trajectory", Kind::Switch),
    ("--start", Kind::Free),
    ("--tensorboard", Kind::Out),
    ("--dry-run", Kind::Switch),
    ("--help", Kind::Switch),
    ("-h", Kind::Switch),
    ("--version", Kind::Switch),
    ("-V", Kind::Switch),
    ("--", Kind::Switch),
    ("--epoch", Kind::Budget),
    ("--nope", Kind::Free),
    ("-x", Kind::Switch),
];

const COMMANDS: &[&[&str]] = &[
    &[],
    &["maps"],
    &["map"],
    &["map", "check"],
    &["map", "gen"],
    &["bench"],
    &["bench", "env"],
    &["train"],
    &["train"],
    &["train"],
    &["eval"],
    &["compare"],
    &["config"],
    &["sweep"],
    &["export"],
    &["render"],
    &["help"],
    &["trian"],
    &["map", "chek"],
];

fn pick(list: &'static [&'static str]) -> impl Strategy<Value = Value> {
    proptest::sample::select(list).prop_map(Value::Text)
}

fn value(kind: Kind) -> BoxedStrategy<Value> {
    let junk = prop_oneof![
        "\\PC{0,12}".prop_map(Value::Owned),
        Just(Value::Text("a\nb")),
        Just(Value::Text("--epochs")),
        proptest::collection::vec(1u8..=255, 1..8).prop_map(Value::Bytes), // often not UTF-8
        Just(Value::Owned("x".repeat(5000))),
    ];
    match kind {
        Kind::Switch => Just(Value::Text("")).boxed(), // unused
        Kind::Number => prop_oneof![4 => pick(NUMBERS), 1 => junk].boxed(),
        Kind::Budget => prop_oneof![8 => budget(), 1 => junk].boxed(),
        Kind::Float => prop_oneof![4 => pick(FLOATS), 1 => junk].boxed(),
        Kind::Map => prop_oneof![
            3 => pick(MAPS),
            2 => proptest::sample::select(FIXTURE_FILES).prop_map(Value::Fixture),
            1 => pick(SYSTEM_PATHS),
            1 => junk
        ]
        .boxed(),
        Kind::Algo => prop_oneof![4 => pick(ALGOS), 1 => junk].boxed(),
        Kind::Backend => prop_oneof![4 => pick(BACKENDS), 1 => junk].boxed(),
        Kind::Path => prop_oneof![
            4 => proptest::sample::select(FIXTURE_FILES).prop_map(Value::Fixture),
            2 => pick(SYSTEM_PATHS),
            1 => junk
        ]
        .boxed(),
        Kind::Run => prop_oneof![
            3 => Just(Value::Fixture("run")),
            2 => proptest::sample::select(FIXTURE_FILES).prop_map(Value::Fixture),
            1 => pick(OUTS),
            1 => pick(SYSTEM_PATHS),
            1 => junk
        ]
        .boxed(),
        Kind::Out => prop_oneof![5 => pick(OUTS), 1 => junk].boxed(),
        // The run's own files by their fixture path, the rest in the case's scratch folder.
        Kind::Target => prop_oneof![
            5 => proptest::sample::select(TARGETS).prop_map(|t| if t.starts_with("run") {
                Value::Fixture(t)
            } else {
                Value::Text(t)
            }),
            1 => junk
        ]
        .boxed(),
        Kind::Free => prop_oneof![pick(NUMBERS), junk].boxed(),
    }
}

/// The flags `command` takes, for the plausible half of the cases.
fn own_flags(command: &[&str]) -> Vec<(&'static str, Kind)> {
    let names: &[&str] = match command {
        ["map", "gen"] => &[
            "--seed",
            "--obstacles",
            "--width",
            "--height",
            "--min-gap",
            "--out",
        ],
        ["bench", "env"] => &["--config", "--map", "--worlds", "--json"],
        ["train"] => &[
            "--config",
            "--map",
            "--checkpoint-every",
            "--overwrite",
            "--quiet",
            "-q",
            "--algo",
            "--seed",
            "--out",
            "--resume",
        ],
        ["eval"] => &["--model", "--map", "--seed", "--json"],
        ["export"] => &["--model", "--onnx"],
        ["render"] => &[
            "--model",
            "--map",
            "--every",
            "--fps",
            "--trajectory",
            "--start",
        ],
        ["compare"] => &[
            "--config",
            "--map",
            "--checkpoint-every",
            "--overwrite",
            "--quiet",
            "--out",
            "--lanes",
        ],
        ["sweep"] => &[
            "--out",
            "--backend",
            "--workers",
            "--max-trials",
            "--lanes",
            "--dry-run",
            "--quiet",
        ],
        _ => &["--help"],
    };
    FLAGS
        .iter()
        .filter(|(n, _)| names.contains(n))
        .copied()
        .collect()
}

/// One flag of `flags` and, unless it is a switch (or at random, to test a missing value), its
/// value.
fn flag(flags: Vec<(&'static str, Kind)>) -> impl Strategy<Value = Vec<Value>> {
    (proptest::sample::select(flags), 0..10u8).prop_flat_map(|((name, kind), dice)| {
        let name = Value::Text(name);
        if matches!(kind, Kind::Switch) || dice == 0 {
            Just(vec![name]).boxed()
        } else if dice == 1 {
            // `--flag=value`, glued.
            value(kind)
                .prop_map(move |v| {
                    let Value::Text(n) = name else { unreachable!() };
                    let v = match v {
                        Value::Text(t) => t.to_string(),
                        Value::Owned(s) => s,
                        other => format!("{other:?}"),
                    };
                    vec![Value::Owned(format!("{n}={v}"))]
                })
                .boxed()
        } else {
            value(kind).prop_map(move |v| vec![name.clone(), v]).boxed()
        }
    })
}

/// A positional argument (map check's map, sweep's spec), or junk in a wrong place.
fn positional() -> impl Strategy<Value = Value> {
    prop_oneof![
        3 => value(Kind::Map),
        2 => value(Kind::Path),
        1 => pick(NUMBERS),
    ]
}

/// An argument vector: half the time "wild" (flags of any subcommand, up to 7), half the time
/// "plausible" (up to 4 of the command's own flags, one positional where the command takes one),
/// so that valid commands run often enough to reach the code behind the parser.
fn argv() -> impl Strategy<Value = Vec<Value>> {
    (proptest::sample::select(COMMANDS), any::<bool>())
        .prop_flat_map(|(command, plausible)| {
            let (flags, most, positionals) = if plausible {
                let takes_one = matches!(command, ["map", "check"] | ["sweep"]);
                (own_flags(command), 4, if takes_one { 1..2 } else { 0..1 })
            } else {
                (FLAGS.to_vec(), 7, 0..2)
            };
            (
                Just(command),
                proptest::collection::vec(flag(flags), 0..most),
                proptest::collection::vec(positional(), positionals),
                any::<proptest::sample::Index>(),
                [budget(), budget(), budget()],
                Just(plausible),
                value(Kind::Run),
                value(Kind::Out),
                value(Kind::Target),
            )
        })
        .prop_map(
            |(command, flags, positionals, at, [b1, b2, b3], plausible, run, out, target)| {
                let mut args: Vec<Value> = command.iter().map(|c| Value::Text(c)).collect();
                // The small budgets every running command gets (see the module docs).
                let budgets: Vec<(&str, Value)> = match command {
                    ["train"] => vec![("--epochs", b1), ("--steps-per-epoch", b2)],
                    ["compare"] => {
                        vec![("--epochs", b1), ("--steps-per-epoch", b2), ("--seeds", b3)]
                    }
                    ["bench", "env"] | ["eval"] | ["render"] => vec![("--steps", b1)],
                    _ => vec![],
                };
                let mut rest: Vec<Value> = flags.into_iter().flatten().collect();
                // Plausible cases also get the flags their command requires.
                let required: Vec<(&str, Value)> = match (plausible, command) {
                    (true, ["eval"]) => vec![("--model", run)],
                    (true, ["map", "gen"] | ["sweep"]) => vec![("--out", out)],
                    (true, ["export"]) => vec![("--model", run), ("--onnx", target)],
                    (true, ["render"]) => vec![("--model", run), ("--out", target)],
                    _ => vec![],
                };
                for (name, v) in budgets.into_iter().chain(required) {
                    rest.push(Value::Text(name));
                    rest.push(v);
                }
                let i = at.index(rest.len() + 1);
                for p in positionals {
                    rest.insert(i.min(rest.len()), p);
                }
                args.extend(rest);
                args
            },
        )
}

/// Run the binary on `args` in a fresh scratch folder, its cwd (so relative output folders and
/// the default `runs/...` land there); `(exit code, stderr)` or a failure message.
fn run(args: &[Value]) -> Result<(i32, String), String> {
    let fixtures = fixtures();
    let work = fixtures.dir.join("work");
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(work.join("file"), b"a regular file").unwrap();
    let made = Command::new("mkfifo").arg(work.join("fifo")).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    let os: Vec<OsString> = args.iter().map(|a| a.to_os(fixtures)).collect();
    let stderr_path = fixtures.dir.join("stderr.txt");
    // Through `sh` to cap the child's address space at 8 GiB: a command that reads without end
    // (`rlnn sweep /dev/zero` did) then fails fast with an allocation error, reported below as a
    // death by signal, instead of filling the machine's memory until the timeout.
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 8388608 && exec \"$0\" \"$@\"")
        .arg(BIN)
        .args(&os)
        .current_dir(&work)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr_path).unwrap())
        .env_remove("RUST_BACKTRACE")
        .spawn()
        .map_err(|e| format!("spawn {os:?}: {e}"))?;
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("{os:?}: still running after {TIMEOUT:?}"));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let stderr = String::from_utf8_lossy(&std::fs::read(&stderr_path).unwrap()).into_owned();
    match status.code() {
        Some(code) => Ok((code, stderr)),
        None => Err(format!(
            "{os:?}: ended by a signal ({status:?}); stderr: {stderr}"
        )),
    }
}

/// The exit code, or what is wrong with how the binary ended.
fn check(args: &[Value]) -> Result<i32, String> {
    let before = fixtures().run_files();
    let (code, stderr) = run(args)?;
    let shown: Vec<OsString> = args.iter().map(|a| a.to_os(fixtures())).collect();
    if stderr.contains("panicked") || code == 101 {
        return Err(format!("{shown:?}: panicked (exit {code}): {stderr}"));
    }
    match code {
        0 => Ok(0),
        2 => {
            let after = fixtures().run_files();
            if after != before {
                let names =
                    |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
                let changed = after
                    .iter()
                    .zip(&before)
                    .find(|(a, b)| a != b)
                    .map(|(a, _)| a.0.clone());
                return Err(format!(
                    "{shown:?}: exit 2, yet it changed the run's files: {changed:?} ({:?}, were {:?})",
                    names(&after),
                    names(&before)
                ));
            }
            let help = stderr.contains("\nUsage: ") && stderr.contains("Commands:");
            // A retired flag's one-line `note:` (--lanes) may come before the error's one line.
            let error = stderr
                .strip_prefix("note: lanes were removed")
                .map_or(stderr.as_str(), |rest| {
                    rest.split_once('\n').map_or("", |(_, e)| e)
                });
            let lines = error.trim_end().lines().count();
            if help || (lines == 1 && error.starts_with("error: ")) {
                Ok(2)
            } else {
                Err(format!("{shown:?}: exit 2 with {lines} lines: {stderr}"))
            }
        }
        other => Err(format!("{shown:?}: exit {other}: {stderr}")),
    }
}

#[test]
fn random_argument_vectors_exit_0_or_2_with_one_line() {
    let mut runner = TestRunner::new(common::fuzz_config(24));
    // Cases by command and exit code, printed at the end (`-- --nocapture` shows them).
    let tally = Mutex::new(BTreeMap::<String, usize>::new());
    let started = Instant::now();
    let result = runner.run(&argv(), |args| {
        let code = check(&args).map_err(TestCaseError::fail)?;
        let command: Vec<String> = args
            .iter()
            .take(2)
            .filter_map(|a| match a {
                Value::Text(t) if COMMANDS.iter().any(|c| c.contains(t)) => Some(t.to_string()),
                _ => None,
            })
            .collect();
        let key = format!("{:<12} exit {code}", command.join(" "));
        *tally.lock().unwrap().entry(key).or_default() += 1;
        Ok(())
    });
    let tally = tally.into_inner().unwrap();
    let total: usize = tally.values().sum();
    eprintln!(
        "{total} argument vectors in {:.1} s:",
        started.elapsed().as_secs_f64()
    );
    for (key, n) in &tally {
        eprintln!("  {key}: {n}");
    }
    if let Err(e) = result {
        panic!("{e}");
    }
}

// Fixed cases: what the fuzzing found, and its neighbours.

/// `rlnn ARGS...` ends with exit 2 and one line starting `error: ` holding every needle.
fn assert_one_line_error(args: &[&str], needles: &[&str]) {
    let out = output(args);
    assert!(
        common::stderr(&out).starts_with("error: "),
        "{args:?}: {out:?}"
    );
    common::assert_usage_error(&out, needles);
}

#[test]
fn clap_usage_errors_are_one_line_naming_the_help_to_read() {
    assert_one_line_error(
        &["train", "--epoch", "3"],
        &[
            "unexpected argument '--epoch'",
            "tip: a similar argument exists: '--epochs'",
            "(see `rlnn train --help`)",
        ],
    );
    assert_one_line_error(
        &["eval"],
        &[
            "required arguments were not provided: --model <DIR>",
            "rlnn eval --help",
        ],
    );
    assert_one_line_error(
        &["train", "--algo", "sarsa"],
        &["invalid value 'sarsa'", "[possible values: rlnn, tabular]"],
    );
    assert_one_line_error(
        &["train", "--epochs", "3", "--epochs", "4"],
        &["cannot be used multiple times"],
    );
    assert_one_line_error(&["frobnicate"], &["unrecognized subcommand 'frobnicate'"]);
    // Arguments echoed back keep the message on one line.
    assert_one_line_error(&["map", "check", "a\nb"], &["unknown map `a\\nb`"]);
    assert_one_line_error(
        &["train", "--epochs", "x\ny"],
        &["invalid value 'x", "--epochs <EPOCHS>"],
    );
    // Help and version are not errors.
    assert!(output(&["train", "--help"]).status.success());
    assert!(output(&["--version"]).status.success());
}

#[test]
fn endless_devices_as_map_or_config_are_refused() {
    // These read forever before: /dev/zero never ends, and the whole of it went into memory.
    assert_one_line_error(
        &["map", "check", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    assert_one_line_error(
        &[
            "train",
            "--config",
            "/dev/zero",
            "--out",
            "/nonexistent/never",
        ],
        &["/dev/zero", "not a regular file"],
    );
}

#[test]
fn a_closed_or_full_stdout_is_not_a_panic() {
    // `rlnn config | head -1`: the reader goes away. println! panicked (exit 101).
    let mut child = Command::new(BIN)
        .args(["map", "check", "paper"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // close the read end before it writes
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
    if Path::new("/dev/full").exists() {
        let out = Command::new(BIN)
            .arg("config")
            .stdout(std::fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(
            err.trim_end(),
            "error: standard output: No space left on device (os error 28)"
        );
    }
}

#[test]
fn compare_refuses_a_folder_holding_a_run_before_any_training() {
    // Found by the fuzzing: the refusal came only when that job's turn came, after the other
    // runs had trained and printed their progress.
    let dir = common::tempdir("compare", "held");
    let held = dir.join("rlnn-seed1");
    let out = output(&[
        "train",
        "--epochs",
        "1",
        "--steps-per-epoch",
        "10",
        "--seed",
        "1",
        "--quiet",
        "--out",
        held.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    assert_one_line_error(
        &[
            "compare",
            "--seeds",
            "2",
            "--epochs",
            "2",
            "--steps-per-epoch",
            "10",
            "--out",
            dir.to_str().unwrap(),
        ],
        &["rlnn-seed1 already holds a run"],
    );
    for other in ["rlnn-seed0", "tabular-seed0", "tabular-seed1"] {
        assert!(
            !dir.join(other).join("metrics.csv").exists(),
            "{other} trained before the refusal"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
