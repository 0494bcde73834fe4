//! `rlnn export`: a trained model in another format.

use rlnn_core::experiment::{load_learner, onnx_bytes, write_atomic};

use super::{CommandResult, outln};
use crate::cli::ExportArgs;

pub fn export(args: ExportArgs) -> CommandResult {
    let learner = load_learner(&args.model).map_err(|e| e.to_string())?;
    let bytes = onnx_bytes(&learner).map_err(|e| format!("{}: {e}", args.model.display()))?;
    write_atomic(&args.onnx, &bytes).map_err(|e| e.to_string())?;
    outln!(
        "wrote {} ({} bytes, ONNX opset 13)",
        args.onnx.display(),
        bytes.len()
    );
    Ok(())
}
