#!/usr/bin/env python3
"""Turns the candidates of osd_support_candidates (src/plan/tools) into the checked OSD support
ground truth tests/data/osd-support/learnN.json (docs/EVAL.md).

usage: scripts/osd-support-truth.py CANDIDATES_DIR OUT_DIR

Rules, from looking at every scene's image (RGB with the objects outlined, written by the tool):
  - a candidate relation from the geometry is kept unless HAND_REMOVE lists it;
  - an object with no candidate supporter stands on the table (its bottom is hidden behind another
    object in every such scene we looked at): added with source "hand";
  - HAND_ADD lists relations the geometry missed.
Expected orders: for every graspable target, breadth-first from the target over the relations
(children in id order), reversed, the target last (the paper's order; no containment in OSD).
"""
import json, sys, os, glob, collections

# (scene, supporter, supported, type, why)
HAND_ADD = [
    (18, 3, 2, "below", "2 lies on 3; the contact is hidden under 2's near edge"),
    (23, 3, 4, "below", "4 lies on 3; the candidate test missed the occluded contact"),
    (26, 3, 2, "side", "2 stands tilted on the table, its back against 3's edge"),
]
HAND_REMOVE = []  # (scene, supporter, supported, why)
# Scenes whose image was looked at: all 45 (11 in the first pass, the other 34 in a second one,
# which found nothing to correct).
VIEWED = set(range(45))
# Scenes whose support is not certain from the image, noted in the file.
AMBIGUOUS = {
    21: "4 stands behind 3; the geometry (4's visible bottom 8 mm above 3's top) says 4 rests on 3, "
        "the image cannot rule out 4 standing on 2 behind 3",
}

# What the second look noted, where the image shows something the rules do not say.
NOTES = {
    7: "3 stands on the table behind 2; only its top shows above 2",
    8: "3 stands on the table behind 2; its lower part is hidden by 2",
    34: "2, a round tin, stands on its rim on the table",
    37: "2, a round tin, stands on its rim on the table",
    38: "4, a round tin, stands on its rim on the table",
    43: "2, a crisps tube, lies on its side on the table",
}

def order_for(target, rel):
    kids = collections.defaultdict(list)
    for r in rel:
        kids[r["supporter"]].append(r["supported"])
    # levels: longest path from the target
    level = {target: 0}
    changed = True
    while changed:
        changed = False
        for r in rel:
            s, d = r["supporter"], r["supported"]
            if s in level and level.get(d, -1) < level[s] + 1:
                level[d] = level[s] + 1
                changed = True
    kept = collections.defaultdict(list)
    for r in rel:
        s, d = r["supporter"], r["supported"]
        if s in level and d in level and level[s] == level[d] - 1:
            kept[s].append(d)
    bfs, seen, q = [], {target}, [target]
    while q:
        x = q.pop(0)
        bfs.append(x)
        for c in sorted(kept[x]):
            if c not in seen:
                seen.add(c)
                q.append(c)
    return list(reversed(bfs))

def main():
    cand_dir, out_dir = sys.argv[1], sys.argv[2]
    os.makedirs(out_dir, exist_ok=True)
    for path in sorted(glob.glob(os.path.join(cand_dir, "learn*.candidates.json"))):
        c = json.load(open(path))
        n = int(c["scene"][5:])
        objects = [{k: o[k] for k in ("id", "labels", "structure") if k in o} for o in c["objects"]]
        rel = []
        for r in c["relations"]:
            if any(h[0] == n and h[1] == r["supporter"] and h[2] == r["supported"] for h in HAND_REMOVE):
                continue
            rel.append(dict(r))
        for h in HAND_ADD:
            if h[0] == n:
                rel.append({"supporter": h[1], "supported": h[2], "type": h[3], "source": "hand",
                            "why": h[4]})
        for o in c["objects"]:
            if o["structure"] != "graspable":
                continue
            if not any(r["supported"] == o["id"] and r["type"] == "below" for r in rel):
                rel.append({"supporter": 1, "supported": o["id"], "type": "below", "source": "hand",
                            "why": "bottom hidden (lowest visible point %.3f m above the table); "
                                   "stands on the table in the image" % o["bottom_m"]})
        rel.sort(key=lambda r: (r["supported"], r["supporter"]))
        targets = [{"target": o["id"], "order": order_for(o["id"], rel)}
                   for o in objects if o["structure"] == "graspable"]
        out = {"format": "unstack-osd-support/1", "scene": c["scene"], "category": c["category"],
               "checked": ("by eye on the RGB image with the labels outlined" if n in VIEWED
                           else "no: derived by the rules only, not yet looked at"),
               "objects": objects, "relations": rel, "targets": targets}
        if n in AMBIGUOUS or n in NOTES:
            out["note"] = AMBIGUOUS.get(n, NOTES.get(n))
        with open(os.path.join(out_dir, c["scene"] + ".json"), "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")

main()
