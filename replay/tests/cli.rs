//! The `ctr-replay` binary starts and lists its subcommands (end-to-end tests of the whole
//! toolchain live in the workspace's `tests/` crate).

#[test]
fn help_lists_the_built_subcommands() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ctr-replay"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("fk"));
}
