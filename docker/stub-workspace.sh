#!/bin/sh
# Empty targets for every target Cargo.toml declares, so that the image's first build
# step compiles the dependencies alone (a layer that changes only with Cargo.toml or
# Cargo.lock). Run in a folder holding just those two files. .ci/deploy-check runs it too.
set -eu
mkdir -p src benches
echo 'fn main() {}' > src/main.rs
: > src/lib.rs
for b in $(grep -A1 '^\[\[bench\]\]' Cargo.toml | sed -n 's/^name = "\(.*\)"$/\1/p'); do
  echo 'fn main() {}' > "benches/$b.rs"
done
