//! SIGINT and SIGTERM end a recording cleanly: the first raises the stop signal (sources stop,
//! the writer drains the queues and finishes the file); a second SIGINT exits at once.

use crate::error::{RecordError, Result};
use crate::source::StopSignal;

/// Route SIGINT and SIGTERM to `stop`.
pub fn install(stop: &StopSignal) -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let fail = |e: std::io::Error| RecordError::Source {
        source_name: "signals".into(),
        reason: format!("cannot install the signal handler: {e}"),
    };
    let flag = stop.flag();
    // The conditional shutdown must be registered first: it fires only if the flag is
    // already set, i.e. on the second signal.
    signal_hook::flag::register_conditional_shutdown(SIGINT, 130, std::sync::Arc::clone(&flag))
        .map_err(fail)?;
    signal_hook::flag::register(SIGINT, std::sync::Arc::clone(&flag)).map_err(fail)?;
    signal_hook::flag::register(SIGTERM, flag).map_err(fail)?;
    Ok(())
}
