#!/usr/bin/env bash
# Sets up (Debian packages + Release build) and runs the main job on the bundled sample: a
# synthetic clutter scene generated from a fixed seed (no Kinect, no download), described, replayed
# through the whole pipeline with a target (segmentation, structure classes, support relations,
# removal order, re-planned when the scene changes), converted to a fakenect dump, and planned
# from the ground-truth support relations of the paper's Fig. 3. Outputs go to out/sample/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
out=out/sample
rm -rf "$out"
mkdir -p "$out"
echo "== unstack info synth:1:stack"
build/unstack info synth:1:stack
echo "== unstack replay synth:1:sequence:30 --target label:11 (plans for object 11; re-plans when the scene changes)"
build/unstack replay synth:1:sequence:30 --rate max --target label:11 --events "$out/plans.jsonl" --profile
echo "== the plan events in $out/plans.jsonl (one JSON line per plan): frame, scene, order (region ids)"
if command -v python3 >/dev/null; then
  python3 -c 'import json, sys
for line in open(sys.argv[1]):
    e = json.loads(line)
    print(e["frame"], e["scene"], e["order"])' "$out/plans.jsonl"
else
  wc -l <"$out/plans.jsonl"
fi
echo "== unstack convert synth:1:stack --to $out/dump (a dump Debian's fakenect plays)"
build/unstack convert synth:1:stack --to "$out/dump"
echo "== unstack order: the support order above O in the paper's Fig. 3 scene"
build/unstack order --relations tests/data/relations/fig3.json --target O
