//! The `ctr-replay` binary starts and lists its subcommands.

use ctr_tests::{run, stdout};

#[test]
fn help_lists_the_built_subcommands() {
    let _cpu = ctr_tests::shared_cpu();
    let o = run("ctr-replay", &["--help"], "");
    assert!(o.status.success());
    assert!(stdout(&o).contains("fk"));
}
