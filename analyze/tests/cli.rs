//! The `ctr-analyze` binary starts, and says that it has no subcommands yet.

#[test]
fn runs_and_says_nothing_is_built_yet() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ctr-analyze"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no subcommands are built yet"));
}
