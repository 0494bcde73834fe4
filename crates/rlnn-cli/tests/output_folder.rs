//! `rlnn train --out` at a folder that cannot be written: exit 2 with one line naming it,
//! before any training starts. (How fast the refusal comes is measured by bench/refusal.py.)

use crate::common;

use std::process::Stdio;
use std::time::Duration;

use common::{assert_usage_error, rlnn_command, wait_for};

fn assert_refused_at_start(out: &str, needle: &str) {
    // A budget no test could wait for: a refusal after training would hang here instead.
    let child = rlnn_command()
        .args(["train", "--quiet", "--epochs", "1000000", "--out", out])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let output = wait_for(child, Duration::from_secs(60))
        .unwrap_or_else(|| panic!("{out}: training started instead of a refusal"));
    assert_usage_error(&output, &[out, needle]);
}

#[test]
fn unwritable_output_folders_are_refused_before_training() {
    // /proc takes no new folders, even for root.
    assert_refused_at_start("/proc/nope", "No such file or directory");
    assert_refused_at_start("/proc/nope/deeper", "No such file or directory");
    // A folder under a file.
    let file = std::env::temp_dir().join(format!("rlnn-out-{}", std::process::id()));
    std::fs::write(&file, b"not a folder").unwrap();
    let under = file.join("run");
    assert_refused_at_start(under.to_str().unwrap(), "Not a directory");
    // The file itself.
    assert_refused_at_start(file.to_str().unwrap(), "is a file");
    std::fs::remove_file(&file).unwrap();
    // A folder that exists but takes no files: /sys/kernel refuses new files even for root.
    if std::path::Path::new("/sys/kernel").is_dir() {
        assert_refused_at_start("/sys/kernel", "Permission denied");
    }
}
