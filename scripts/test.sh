#!/usr/bin/env bash
# wetcell's full test command (the README's second command; .ci/run calls it).
# Installs LIGGGHTS, YADE and LAMMPS (`lmp`, package `lammps`) from Debian's
# packages when missing, starts a
# one-node Slurm cluster (scripts/slurm.sh, installing slurm-wlm and munge
# when missing) for the sweep tests, then checks
# formatting and lints and runs every test in the release profile, the same
# build that `cargo run --release` uses.
set -euo pipefail
cd "$(dirname "$0")/.."

missing=()
command -v liggghts >/dev/null 2>&1 || missing+=(liggghts)
command -v yade >/dev/null 2>&1 || missing+=(yade)
command -v lmp >/dev/null 2>&1 || missing+=(lammps)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "error: ${missing[*]} not installed and not root; run as root, or: sudo apt-get install -y ${missing[*]}" >&2
    exit 2
  fi
  echo "installing ${missing[*]} (Debian packages) ..."
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi
echo "external codes: $(command -v liggghts) $(command -v yade) $(command -v lmp)"

# A real one-node Slurm cluster for the sweep tests (stopped again at exit).
if [ "$(id -u)" -eq 0 ]; then
  bash scripts/slurm.sh up
  trap 'bash scripts/slurm.sh down' EXIT
  export WETCELL_REQUIRE_SLURM=1
else
  echo "not root: the Slurm sweep test is skipped (scripts/slurm.sh up needs root)"
fi

cargo fmt --all -- --check
cargo clippy --release --all-targets --locked -- -D warnings
# The tests that need LIGGGHTS, YADE or LAMMPS are #[ignore]d (a plain
# `cargo test` lists them as ignored); here they are installed, so run them.
cargo test --release --locked -- --include-ignored
