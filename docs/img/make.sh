#!/usr/bin/env bash
# Regenerates the README's charts from the examples (run from the repository root, with a
# release build and `hexguard serve` listening on 127.0.0.1:8080 for the datasheet ones).
set -euo pipefail
hg=./target/release/hexguard
out=docs/img
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$hg" check --platform flight-simulator --axes aerospace --payload flight-simulator-cabin \
    --trajectory examples/console/3-hard-landing.csv --charts "$tmp/landing" > /dev/null || true
"$hg" check --platform hexapod-6x3 --payload 6x3-top-assembly \
    --trajectory examples/tc2.json --charts "$tmp/tc2" > /dev/null || true
cp "$tmp/landing/strokes.svg" "$out/landing-strokes.svg"
cp "$tmp/landing/speeds.svg" "$out/landing-speeds.svg"
cp "$tmp/landing/hinges.svg" "$out/landing-hinges.svg"
cp "$tmp/tc2/forces.svg" "$out/tc2-forces.svg"
cp "$tmp/tc2/tipover.svg" "$out/tc2-tipover.svg"
cp "$tmp/tc2/frequencies.svg" "$out/tc2-frequencies.svg"
for kind in envelope polygons; do
    curl -sf "http://127.0.0.1:8080/v1/envelope?chart=$kind" -H 'content-type: application/json' \
        -d '{"platform": "hexapod-6x3", "dynamics": {"payload": "6x3-top-assembly"}}' \
        -o "$out/6x3-$kind.svg"
done
ls -l "$out"
