#!/usr/bin/env bash
# Regenerates the bundled runs:
# - sample_logs/<target>.mcap: sessions recorded on the simulated phantom bench with the QP
#   shape controller (the default), as the scenario files in sample_logs/scenarios/ say (each
#   says what it exercises, its camera size and frame rate, and its recorded rates).
# - sample_logs/<target>.dls.mcap: the same sessions' commands replayed through the DLS
#   controller, with the camera frames rendered (`ctr-replay bag --render`).
# `ctr-analyze report sample_logs --out report` measures them. Usage: regenerate.sh [TARGET..]
# (default: every target below).
#
# Each session starts at the time its bundled file starts (`--start-nanos`, below), and the
# bench is deterministic for a scenario's seed, so the regenerated files hold the bundled
# files' messages: every topic's messages with the same log and publish times and the same
# bytes (JPEG frames included), except the controllers' measured computation time in
# /ctr/controller_step (`solve_time`, wall-clock time on this machine). The files are not
# byte for byte the same: those times differ, the cameras and the bench are recorded from
# threads of their own (so messages of different topics at one instant may be written in
# another order, and chunks close at other messages), and the replay's metadata records its
# command line and wall time. The tests check the rest (tests/tests/sample_logs.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p ctr-record -p ctr-replay
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# target start (ns since the Unix epoch)
while read -r target start; do
    if [ $# -gt 0 ] && [[ " $* " != *" $target "* ]]; then
        continue
    fi
    target/release/ctr-record sim --force --quiet \
        --scenario "sample_logs/scenarios/${target}.toml" \
        --start-nanos "$start" \
        --out "sample_logs/${target}.mcap"
    target/release/ctr-record info "sample_logs/${target}.mcap" | head -n 4
    target/release/ctr-replay bag "sample_logs/${target}.mcap" \
        --controllers dls --render --out "$out"
    mv "$out/${target}.dls.mcap" "sample_logs/${target}.dls.mcap"
done <<'EOF'
target1 1797289073873889272
target2 1797289074753237287
target3 1798079084121248559
target4 1798079085011324671
EOF
du -sh sample_logs
