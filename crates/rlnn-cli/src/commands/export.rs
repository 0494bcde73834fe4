//! `rlnn export`: a trained model in another format.

use rlnn_core::experiment::{load_learner, onnx_bytes};
use rlnn_core::output::{check_output, write_output};

use super::{CommandResult, outln};
use crate::cli::ExportArgs;

pub fn export(args: ExportArgs) -> CommandResult {
    check_output(&args.onnx).map_err(|e| e.to_string())?;
    if same_file(&args.model, &args.onnx) {
        return Err(format!(
            "{}: the ONNX file would replace the model it is exported from; write it elsewhere",
            args.onnx.display()
        )
        .into());
    }
    let learner = load_learner(&args.model).map_err(|e| e.to_string())?;
    let bytes = onnx_bytes(&learner).map_err(|e| format!("{}: {e}", args.model.display()))?;
    write_output(&args.onnx, &bytes).map_err(|e| e.to_string())?;
    outln!(
        "wrote {} ({} bytes, ONNX opset 13)",
        args.onnx.display(),
        bytes.len()
    );
    Ok(())
}

/// Whether `a` and `b` name one existing file (through links and `..`).
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}
