//! Fuzzing every file rlnn reads: map and config TOML, checkpoints and model files.
//!
//! Each property starts from a valid file, mutates it (byte flips, truncation, key/value swaps,
//! huge, NaN and infinite numbers, deleted and duplicated lines) and asserts that loading and
//! validation never panic; text inputs must fail, if they fail, with one line naming the source.
//! `cargo test` runs 64 cases per property; `RLNN_FUZZ_CASES=100000` runs a long campaign
//! (the counts measured are in docs/RELIABILITY.md).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use proptest::prelude::*;
use proptest::test_runner::Config;
use rlnn_core::experiment::{
    ExperimentConfig, Trainer, TrainerState, ValidConfig, load_checkpoint, load_model, model_bytes,
    payload_checksum, save_checkpoint,
};
use rlnn_core::world::{BUILTIN_MAPS, Map, MapGenerator, generate_map};

use crate::common;

/// Cases per property: 64 unless `RLNN_FUZZ_CASES` says otherwise.
fn config() -> Config {
    common::fuzz_config(64)
}

/// Values that break naive parsers and validators.
const NASTY: &[&str] = &[
    "nan",
    "+nan",
    "-nan",
    "inf",
    "-inf",
    "1e39",
    "-1e39",
    "1e308",
    "1e-45",
    "1e-30",
    "-0.0",
    "0",
    "-1",
    "0.0",
    "18446744073709551615",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "1000000000",
    "\"\"",
    "\"paper\"",
    "\"/dev/null\"",
    "[]",
    "[nan, inf]",
    "{}",
    "true",
    "1979-05-27",
];

/// One edit of a text file.
#[derive(Clone, Debug)]
enum Mutation {
    FlipBit { at: usize, bit: u8 },
    SetByte { at: usize, byte: u8 },
    Truncate { at: usize },
    DeleteLine { line: usize },
    DuplicateLine { line: usize },
    SwapValues { a: usize, b: usize },
    SwapKeys { a: usize, b: usize },
    Nasty { line: usize, value: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let n = usize::MAX / 2;
    prop_oneof![
        (0..n, 0u8..8).prop_map(|(at, bit)| Mutation::FlipBit { at, bit }),
        (0..n, any::<u8>()).prop_map(|(at, byte)| Mutation::SetByte { at, byte }),
        (0..n).prop_map(|at| Mutation::Truncate { at }),
        (0..n).prop_map(|line| Mutation::DeleteLine { line }),
        (0..n).prop_map(|line| Mutation::DuplicateLine { line }),
        (0..n, 0..n).prop_map(|(a, b)| Mutation::SwapValues { a, b }),
        (0..n, 0..n).prop_map(|(a, b)| Mutation::SwapKeys { a, b }),
        (0..n, 0..NASTY.len()).prop_map(|(line, value)| Mutation::Nasty { line, value }),
        (0..n, 0..NASTY.len()).prop_map(|(line, value)| Mutation::Nasty { line, value }),
    ]
}

/// Lines of the form `key = value`, by index into `lines`.
fn assignments(lines: &[String]) -> Vec<usize> {
    (0..lines.len())
        .filter(|&i| lines[i].contains(" = ") && !lines[i].trim_start().starts_with('#'))
        .collect()
}

fn apply(text: &[u8], m: &Mutation) -> Vec<u8> {
    let mut bytes = text.to_vec();
    let byte_ops = |bytes: &mut Vec<u8>| {
        if bytes.is_empty() {
            return;
        }
        let len = bytes.len();
        match *m {
            Mutation::FlipBit { at, bit } => bytes[at % len] ^= 1 << bit,
            Mutation::SetByte { at, byte } => bytes[at % len] = byte,
            Mutation::Truncate { at } => bytes.truncate(at % len),
            _ => {}
        }
    };
    match m {
        Mutation::FlipBit { .. } | Mutation::SetByte { .. } | Mutation::Truncate { .. } => {
            byte_ops(&mut bytes);
            bytes
        }
        _ => {
            let mut lines: Vec<String> = String::from_utf8_lossy(&bytes)
                .lines()
                .map(str::to_string)
                .collect();
            let assigns = assignments(&lines);
            if lines.is_empty() || assigns.is_empty() {
                return bytes;
            }
            let pick = |i: usize| assigns[i % assigns.len()];
            let split = |l: &str| {
                let (k, v) = l.split_once(" = ").expect("an assignment");
                (k.to_string(), v.to_string())
            };
            match *m {
                Mutation::DeleteLine { line } => {
                    lines.remove(line % lines.len());
                }
                Mutation::DuplicateLine { line } => {
                    let l = lines[line % lines.len()].clone();
                    lines.insert(line % lines.len(), l);
                }
                Mutation::SwapValues { a, b } => {
                    let (a, b) = (pick(a), pick(b));
                    let ((ka, va), (kb, vb)) = (split(&lines[a]), split(&lines[b]));
                    lines[a] = format!("{ka} = {vb}");
                    lines[b] = format!("{kb} = {va}");
                }
                Mutation::SwapKeys { a, b } => {
                    let (a, b) = (pick(a), pick(b));
                    let ((ka, va), (kb, vb)) = (split(&lines[a]), split(&lines[b]));
                    lines[a] = format!("{kb} = {va}");
                    lines[b] = format!("{ka} = {vb}");
                }
                Mutation::Nasty { line, value } => {
                    let i = pick(line);
                    let (k, v) = split(&lines[i]);
                    // Inside an array, replace one element; otherwise the whole value.
                    let inner = v.strip_prefix('[').and_then(|v| v.strip_suffix(']'));
                    lines[i] = if let Some(inner) = inner.filter(|i| !i.is_empty()) {
                        let items: Vec<&str> = inner.split(", ").collect();
                        let j = value % items.len();
                        let mut items: Vec<String> = items.iter().map(|s| s.to_string()).collect();
                        items[j] = NASTY[value].to_string();
                        format!("{k} = [{}]", items.join(", "))
                    } else {
                        format!("{k} = {}", NASTY[value])
                    };
                }
                _ => unreachable!(),
            }
            let mut out = lines.join("\n");
            out.push('\n');
            out.into_bytes()
        }
    }
}

fn mutate(seed: &str, edits: &[Mutation]) -> String {
    let bytes = edits
        .iter()
        .fold(seed.as_bytes().to_vec(), |b, m| apply(&b, m));
    String::from_utf8_lossy(&bytes).into_owned()
}

fn map_seeds() -> &'static [String] {
    static SEEDS: OnceLock<Vec<String>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        // A grid map's walls come from its image, which a text alone cannot reach: it seeds the
        // fuzzer written out in full (its wall boxes and movers as obstacles).
        let mut seeds: Vec<String> = BUILTIN_MAPS
            .iter()
            .map(|(name, text)| match text.contains("[grid]") {
                true => Map::builtin(name).unwrap().to_toml_string(),
                false => text.to_string(),
            })
            .collect();
        let generated = generate_map(&MapGenerator::default(), 7).expect("the generator works");
        seeds.push(generated.to_toml_string());
        seeds
    })
}

fn config_seeds() -> &'static [String] {
    static SEEDS: OnceLock<Vec<String>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let small = ExperimentConfig {
            epochs: 3,
            steps_per_epoch: 50,
            ..ExperimentConfig::default()
        };
        let mut tabular = small.clone();
        tabular.algo = rlnn_core::experiment::Algo::Tabular;
        tabular.tabular.bin_edges = Some(vec![0.33, 0.66]);
        let mut random = small.clone();
        random.random_map_each_epoch = true;
        vec![
            ExperimentConfig::default_toml_commented(),
            small.to_toml_string(),
            tabular.to_toml_string(),
            random.to_toml_string(),
        ]
    })
}

fn assert_one_line(message: &str, source: &str) {
    assert!(!message.contains('\n'), "error spans lines: {message:?}");
    assert!(
        message.contains(source),
        "error does not name `{source}`: {message:?}"
    );
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_maps_never_panic_and_errors_are_one_line(
        which in 0usize..4,
        edits in prop::collection::vec(mutation(), 1..4),
    ) {
        let seeds = map_seeds();
        assert_loads_or_fails_in_one_line(
            &mutate(&seeds[which % seeds.len()], &edits),
            "fuzz.toml",
            Map::from_toml_str,
            // A map that validates must build a world.
            |map| rlnn_core::env::Env::new(&map, &rlnn_core::env::EnvConfig::default()).err(),
        );
    }

    #[test]
    fn mutated_configs_never_panic_and_errors_are_one_line(
        which in 0usize..4,
        edits in prop::collection::vec(mutation(), 1..4),
    ) {
        let seeds = config_seeds();
        assert_loads_or_fails_in_one_line(
            &mutate(&seeds[which % seeds.len()], &edits),
            "fuzz-config.toml",
            ExperimentConfig::from_toml_str,
            // A config that validates must start a run (not run it: that costs seconds).
            |config| {
                let map = config.load_map().ok()?;
                Trainer::new(&config, &map).err()
            },
        );
    }
}

/// `parse(text, source)` either fails in one line naming `source`, or gives a value that `use_it`
/// uses, failing (if at all) in one line.
fn assert_loads_or_fails_in_one_line<T>(
    text: &str,
    source: &str,
    parse: impl FnOnce(&str, &str) -> rlnn_core::Result<T>,
    use_it: impl FnOnce(T) -> Option<rlnn_core::Error>,
) {
    match parse(text, source) {
        Ok(value) => {
            if let Some(e) = use_it(value) {
                assert_one_line(&e.to_string(), "");
            }
        }
        Err(e) => assert_one_line(&e.to_string(), source),
    }
}

/// A checkpoint and a model of a small run after one epoch, and the run's config.
fn trained() -> &'static (ExperimentConfig, Vec<u8>, Vec<u8>) {
    static RUN: OnceLock<(ExperimentConfig, Vec<u8>, Vec<u8>)> = OnceLock::new();
    RUN.get_or_init(|| {
        let config = ExperimentConfig {
            epochs: 2,
            steps_per_epoch: 100,
            ..ExperimentConfig::default()
        };
        let map = config.load_map().unwrap();
        let config = ValidConfig::new(config).unwrap();
        let mut trainer = Trainer::new(&config, &map).unwrap();
        trainer.run_epoch().unwrap();
        let state: TrainerState = trainer.snapshot().clone();
        let path = scratch("seed.bin");
        save_checkpoint(&path, &config, &state).unwrap();
        let checkpoint = std::fs::read(&path).unwrap();
        let model = model_bytes(&state.learner);
        (config.into_inner(), checkpoint, model)
    })
}

/// A per-thread scratch file in the temp folder.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rlnn-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("{:?}-{name}", std::thread::current().id()))
}

/// One edit of a binary file.
#[derive(Clone, Debug)]
enum BinEdit {
    Flip { at: usize, bit: u8 },
    Set { at: usize, byte: u8 },
    Truncate { at: usize },
    Insert { at: usize, byte: u8 },
    Garbage { at: usize, bytes: Vec<u8> },
}

fn bin_edit() -> impl Strategy<Value = BinEdit> {
    let n = usize::MAX / 2;
    prop_oneof![
        (0..n, 0u8..8).prop_map(|(at, bit)| BinEdit::Flip { at, bit }),
        (0..n, any::<u8>()).prop_map(|(at, byte)| BinEdit::Set { at, byte }),
        (0..n).prop_map(|at| BinEdit::Truncate { at }),
        (0..n, any::<u8>()).prop_map(|(at, byte)| BinEdit::Insert { at, byte }),
        (0..n, prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(at, bytes)| BinEdit::Garbage { at, bytes }),
    ]
}

/// Edit `bytes` from `from` on (headers before `from` stay as they were).
fn apply_bin(bytes: &mut Vec<u8>, from: usize, edit: &BinEdit) {
    let span = bytes.len().saturating_sub(from).max(1);
    match edit {
        BinEdit::Flip { at, bit } => {
            if let Some(b) = bytes.get_mut(from + at % span) {
                *b ^= 1 << bit;
            }
        }
        BinEdit::Set { at, byte } => {
            if let Some(b) = bytes.get_mut(from + at % span) {
                *b = *byte;
            }
        }
        BinEdit::Truncate { at } => bytes.truncate(from + at % span),
        BinEdit::Insert { at, byte } => {
            let i = (from + at % span).min(bytes.len());
            bytes.insert(i, *byte);
        }
        BinEdit::Garbage { at, bytes: g } => {
            for (k, b) in g.iter().enumerate() {
                if let Some(x) = bytes.get_mut(from + (at + k) % span) {
                    *x = *b;
                }
            }
        }
    }
}

const HEADER_LEN: usize = 28;

proptest! {
    #![proptest_config(config())]

    /// Damage anywhere, header included: the checksum or the header checks must catch it.
    #[test]
    fn damaged_checkpoints_are_rejected(edits in prop::collection::vec(bin_edit(), 1..4)) {
        let (_, original, _) = trained();
        let mut bytes = original.clone();
        for e in &edits {
            apply_bin(&mut bytes, 0, e);
        }
        prop_assume!(&bytes != original);
        let path = scratch("damaged.bin");
        std::fs::write(&path, &bytes).unwrap();
        let err = load_checkpoint(&path).expect_err("a damaged checkpoint must not load");
        assert_one_line(&err.to_string(), &path.display().to_string());
    }

    /// Damage the payload and fix the header up (length and checksum), so the decoder and the
    /// consistency checks behind it see the damage: they may accept it (a float changed) but
    /// must never panic, and a state they accept must resume.
    #[test]
    fn damaged_checkpoint_payloads_never_panic(edits in prop::collection::vec(bin_edit(), 1..4)) {
        let (_, original, _) = trained();
        let mut bytes = original.clone();
        for e in &edits {
            apply_bin(&mut bytes, HEADER_LEN, e);
        }
        let body_len = (bytes.len() - HEADER_LEN) as u64;
        let sum = payload_checksum(&bytes[HEADER_LEN..]);
        bytes[12..20].copy_from_slice(&body_len.to_le_bytes());
        bytes[20..28].copy_from_slice(&sum.to_le_bytes());
        let path = scratch("payload.bin");
        std::fs::write(&path, &bytes).unwrap();
        match load_checkpoint(&path) {
            Err(e) => assert_one_line(&e.to_string(), &path.display().to_string()),
            Ok((config, state)) => {
                if let Ok(map) = config.load_map()
                    && let Ok(mut trainer) = Trainer::from_state(&config, &map, state) {
                        let _ = trainer.run_epoch();
                    }
            }
        }
    }

    #[test]
    fn damaged_models_never_panic(edits in prop::collection::vec(bin_edit(), 1..4)) {
        let (config, _, original) = trained();
        let mut bytes = original.clone();
        for e in &edits {
            apply_bin(&mut bytes, 0, e);
        }
        let path = scratch("model.safetensors");
        std::fs::write(&path, &bytes).unwrap();
        let inputs = config.env.sensors.angles_deg.len();
        if let Err(e) = load_model(&path, &config.rlnn, &config.tabular, inputs) {
            assert_one_line(&e.to_string(), &path.display().to_string());
        }
    }
}

#[test]
fn the_seeds_are_valid() {
    for text in map_seeds() {
        Map::from_toml_str(text, "seed").unwrap();
    }
    for text in config_seeds() {
        ExperimentConfig::from_toml_str(text, "seed").unwrap();
    }
    let (config, checkpoint, model) = trained();
    let path = scratch("valid.bin");
    std::fs::write(&path, checkpoint).unwrap();
    load_checkpoint(&path).unwrap();
    std::fs::write(&path, model).unwrap();
    let inputs = config.env.sensors.angles_deg.len();
    load_model(&path, &config.rlnn, &config.tabular, inputs).unwrap();
    let _ = Path::new(&path);
}

/// Valid sweep specs and swarm configs whose counts the mutations can make huge (issue 31): a
/// seeds count, samples, and `env.robots` on a map with starts.
fn count_seeds() -> &'static [String] {
    static SEEDS: OnceLock<Vec<String>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        vec![
            "seeds = 3\nalgos = [\"rlnn\", \"tabular\"]\n[base]\nepochs = 1\n".to_string(),
            "samples = 2\nseeds = 2\n[params]\n\"rlnn.gamma\" = { uniform = [0.5, 0.9] }\n"
                .to_string(),
            "map = \"swarm\"\nepochs = 1\n[env]\nrobots = 3\n".to_string(),
        ]
    })
}

proptest! {
    #![proptest_config(config())]

    /// A mutated spec either fails in one line or holds at most the caps' seeds and trials,
    /// and a small one expands to exactly its count; a mutated swarm config is refused in one
    /// line or starts a run. Huge counts come from the mutations' values (2^64 - 1, 10^9, ...).
    #[test]
    fn mutated_counts_are_refused_in_one_line_or_stay_under_their_caps(
        which in 0usize..3,
        edits in prop::collection::vec(mutation(), 1..4),
    ) {
        use rlnn_core::experiment::{MAX_SEEDS, MAX_TRIALS, SweepSpec};
        let seeds = count_seeds();
        let text = mutate(&seeds[which % seeds.len()], &edits);
        if which == 2 {
            assert_loads_or_fails_in_one_line(
                &text,
                "fuzz-config.toml",
                ExperimentConfig::from_toml_str,
                |config| {
                    let map = config.load_map().ok()?;
                    Trainer::new(&config, &map).err()
                },
            );
        } else {
            assert_loads_or_fails_in_one_line(
                &text,
                "fuzz-sweep.toml",
                |text, source| SweepSpec::from_toml_str(text, source, None),
                |spec| {
                    assert!(spec.seeds.len() as u64 <= MAX_SEEDS, "{} seeds", spec.seeds.len());
                    let count = spec.trial_count();
                    assert!(count <= MAX_TRIALS, "{count} trials");
                    if count > 64 {
                        return None;
                    }
                    match spec.expand() {
                        Ok(trials) => {
                            assert_eq!(trials.len(), count);
                            None
                        }
                        Err(e) => Some(e),
                    }
                },
            );
        }
    }
}

#[test]
fn the_count_seeds_are_valid() {
    use rlnn_core::experiment::SweepSpec;
    let seeds = count_seeds();
    for text in &seeds[..2] {
        SweepSpec::from_toml_str(text, "seed", None).unwrap();
    }
    ExperimentConfig::from_toml_str(&seeds[2], "seed").unwrap();
}
