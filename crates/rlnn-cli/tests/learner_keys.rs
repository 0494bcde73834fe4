//! The learner and reward keys added against the late collapse and for the reward reading: a
//! bad value ends `rlnn train` with one line naming the key and exit code 2, before training.

use std::process::Command;

fn train_with(config: &str, name: &str) -> std::process::Output {
    let dir = std::env::temp_dir().join(format!("rlnn-keys-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("config.toml");
    std::fs::write(&path, config).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rlnn"))
        .args([
            "train",
            "--epochs",
            "1",
            "--steps-per-epoch",
            "10",
            "--config",
        ])
        .arg(&path)
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(
        !dir.join("run").join("metrics.csv").exists(),
        "{name}: trained anyway"
    );
    let _ = std::fs::remove_dir_all(&dir);
    out
}

#[test]
fn bad_values_of_the_new_keys_exit_2_with_one_line_naming_the_key() {
    let cases = [
        (
            "[rlnn]\ncollision_share = 1.5\ncollision_memory = 100\n",
            "rlnn.collision_share",
        ),
        (
            "[rlnn]\ncollision_memory = 0\ncollision_share = 0.5\n",
            "rlnn.collision_share",
        ),
        ("[rlnn]\nhuber_delta = -1.0\n", "rlnn.huber_delta"),
        ("[rlnn]\nloss = \"cubic\"\n", "loss"),
        (
            "[rlnn]\ndouble_q = true\ntarget_sync_every = 0\n",
            "rlnn.double_q",
        ),
        (
            "[env.reward]\nright_forward = inf\n",
            "env.reward.right_forward",
        ),
        ("[rlnn]\ncollision_memory = -3\n", "collision_memory"),
    ];
    for (i, (config, key)) in cases.iter().enumerate() {
        let out = train_with(config, &format!("case{i}"));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{config}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{config}: {err}");
        assert!(err.contains(key), "{config}: `{key}` missing from {err}");
    }
}

#[test]
fn the_new_keys_train_when_valid() {
    let config = "[rlnn]\ncollision_memory = 100\ncollision_share = 0.0625\ndouble_q = true\nloss = \"huber\"\nhuber_delta = 0.5\n[rlnn.optimizer]\nlr_half_life = 5\n[env.reward]\nright_forward = 0.0\nleft_forward = 0.0\n";
    let dir = std::env::temp_dir().join(format!("rlnn-keys-{}-valid", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("c.toml"), config).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rlnn"))
        .args([
            "train",
            "-q",
            "--epochs",
            "2",
            "--steps-per-epoch",
            "50",
            "--config",
        ])
        .arg(dir.join("c.toml"))
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let resolved = std::fs::read_to_string(dir.join("run/config.toml")).unwrap();
    assert!(
        resolved.contains("collision_memory = 100") && resolved.contains("right_forward = 0.0")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
