#!/usr/bin/env bash
# Regenerates the bundled sessions sample_logs/target1.mcap and target2.mcap: the simulated
# phantom bench with the QP shape controller (the default), 640x360 cameras at 10 fps, as the
# scenario files in sample_logs/scenarios/ say. The bench is deterministic for a scenario's
# seed; only the session's start time (and so the timestamps and session id) changes.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p ctr-record
for target in target1 target2; do
    target/release/ctr-record sim --force --quiet \
        --scenario "sample_logs/scenarios/${target}.toml" \
        --out "sample_logs/${target}.mcap"
    target/release/ctr-record info "sample_logs/${target}.mcap" | head -n 4
done
