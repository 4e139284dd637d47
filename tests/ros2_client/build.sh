#!/usr/bin/env bash
# Build lagr-ros2-probe (a hiroz ROS 2 client) into a cache outside the checkout; print the binary's path.
# The first build compiles Zenoh and hiroz (about 14 minutes on 2 cores); later builds take seconds.
# The cache: $LAGR_CACHE (default ~/.cache/lagr)/ros2-client.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cache="${LAGR_CACHE:-$HOME/.cache/lagr}/ros2-client"
mkdir -p "$cache"
CARGO_TARGET_DIR="$cache/target" cargo build --quiet --release --locked --manifest-path "$here/Cargo.toml" >&2
echo "$cache/target/release/lagr-ros2-probe"
