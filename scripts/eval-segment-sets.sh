#!/usr/bin/env bash
# The segmentation figures on the synthetic sets every segmenter choice is measured on
# (docs/SEGMENTATION.md, "Folds seen in part and tray floors"): the test split (synth:9, 19, ...,
# 399), train 1-90 and train2 101-190 (the seeds not ending in 9), and the OSD learn scenes.
# Ours only (no PCL pipelines); one summary line per set: mean best IoU / IoU >= .5 / IoU >= .8 /
# over / under, and the object count.
#
#   scripts/eval-segment-sets.sh [--out DIR] [--set NAME=VALUE ...] [--edge-model FILE|none]
#                                [--region-model FILE|none]
#
# --set, --edge-model and --region-model are passed to every `unstack eval-segment` run (a
# segmenter parameter override; the learned edge veto's model, none: the rules alone; the
# learned region merge's model, none: no merge); the JSON
# of each run is written to DIR (default out/eval-segment-sets). Needs a Release build (build/)
# and ../shared/data/real/osd-learn beside the checkout (the OSD line is skipped without it).
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/eval-segment-sets
extra=()
while (($#)); do
  case "$1" in
    --out)
      [[ $# -ge 2 ]] || { echo "eval-segment-sets: --out needs a folder" >&2; exit 2; }
      out=$2
      shift 2
      ;;
    --set)
      [[ $# -ge 2 ]] || { echo "eval-segment-sets: --set needs NAME=VALUE" >&2; exit 2; }
      extra+=(--set "$2")
      shift 2
      ;;
    --edge-model)
      [[ $# -ge 2 ]] || { echo "eval-segment-sets: --edge-model needs FILE or none" >&2; exit 2; }
      extra+=(--edge-model "$2")
      shift 2
      ;;
    --region-model)
      [[ $# -ge 2 ]] || { echo "eval-segment-sets: --region-model needs FILE or none" >&2; exit 2; }
      extra+=(--region-model "$2")
      shift 2
      ;;
    -h | --help)
      sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'
      exit 0
      ;;
    *)
      echo "eval-segment-sets: unknown argument '$1' (see --help)" >&2
      exit 2
      ;;
  esac
done
bin=build/unstack
[[ -x $bin ]] || { echo "eval-segment-sets: $bin not found (build first: scripts/setup.sh)" >&2; exit 3; }
mkdir -p "$out"
seeds() {
  local s
  for s in $(seq "$1" "$2"); do
    ((s % 10 != 9)) && printf 'synth:%d\n' "$s"
  done
  return 0
}
mapfile -t train < <(seeds 1 90)
mapfile -t train2 < <(seeds 101 190)
summary() {
  python3 -c 'import json, sys
s = json.load(open(sys.argv[1]))["summary"]["unstack"]["overall"]
print("%-7s %.3f / %.3f / %.3f / %.3f / %.3f  (%d objects)" % (sys.argv[2], s["mean_iou"], s["iou50"],
      s["iou80"], s["over"], s["under"], s["objects"]))' "$1" "$2"
}
run() {
  local name=$1
  shift
  echo "== $name" >&2
  "$bin" eval-segment "$@" --no-pcl "${extra[@]}" --json "$out/$name.json" >"$out/$name.txt"
  summary "$out/$name.json" "$name"
}
run test --synth-test 40
run train "${train[@]}"
run train2 "${train2[@]}"
osd=../shared/data/real/osd-learn
if [[ -d $osd ]]; then
  run osd "$osd"
else
  echo "eval-segment-sets: $osd not found, OSD skipped" >&2
fi
