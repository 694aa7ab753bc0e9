#!/usr/bin/env bash
# Sets up (Debian packages + Release build) and runs the main job on the bundled sample: a
# synthetic clutter scene generated from a fixed seed (no Kinect, no download), described, replayed
# through the per-frame stages, converted to a fakenect dump, and planned from its ground-truth
# support relations. Outputs go to out/sample/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
out=out/sample
rm -rf "$out"
mkdir -p "$out"
echo "== unstack info synth:1:stack"
build/unstack info synth:1:stack
echo "== unstack replay synth:1:sequence:30 (as fast as possible)"
build/unstack replay synth:1:sequence:30 --rate max
echo "== unstack convert synth:1:stack --to $out/dump (a dump Debian's fakenect plays)"
build/unstack convert synth:1:stack --to "$out/dump"
echo "== unstack order: the support order above O in the paper's Fig. 3 scene"
build/unstack order --relations tests/data/relations/fig3.json --target O
