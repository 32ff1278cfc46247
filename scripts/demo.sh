#!/usr/bin/env bash
# The main job of the README (called by `make demo` after the set-up, with the environment sourced).
set -euo pipefail
exec railtwin demo "$@"
