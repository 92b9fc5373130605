#!/usr/bin/env bash
# Regenerates the bundled runs:
# - sample_logs/target1.mcap and target2.mcap: sessions recorded on the simulated phantom bench
#   with the QP shape controller (the default), 640x360 cameras at 10 fps, as the scenario files
#   in sample_logs/scenarios/ say. The bench is deterministic for a scenario's seed; only the
#   session's start time (and so the timestamps and session id) changes.
# - sample_logs/target1.dls.mcap and target2.dls.mcap: the same sessions' commands replayed
#   through the DLS controller, with the camera frames rendered (`ctr-replay bag --render`).
# `ctr-analyze report sample_logs --out report` measures the four.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p ctr-record -p ctr-replay
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for target in target1 target2; do
    target/release/ctr-record sim --force --quiet \
        --scenario "sample_logs/scenarios/${target}.toml" \
        --out "sample_logs/${target}.mcap"
    target/release/ctr-record info "sample_logs/${target}.mcap" | head -n 4
    target/release/ctr-replay bag "sample_logs/${target}.mcap" \
        --controllers dls --render --out "$out"
    mv "$out/${target}.dls.mcap" "sample_logs/${target}.dls.mcap"
done
