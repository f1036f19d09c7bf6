#!/usr/bin/env python3
"""Builds src/model/support_prior.json, the support prior P(surface kind | category)
of the `human` method, from real human judgements: Housekeep (Kant et al. 2022, MIT
licence), 10 annotators ranking 128 room|receptacle pairs for 269 objects
(../shared/data/housekeep/housekeep_ranks.json).

For each of place-cloud's 19 categories, the Housekeep objects that stand for it; for
each surface kind, the receptacles that are such a surface. acceptability(kind | c) is
the share of (annotator, receptacle of that kind, object of c) triples where the
annotator put the receptacle in the object's "correct" list (rank > 0), averaged over
receptacles so kinds with many receptacles are not favoured.

    python3 scripts/support_prior.py [../shared/data/housekeep/housekeep_ranks.json]
"""
import json, os, sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SRC = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "data", "housekeep", "housekeep_ranks.json")

CATEGORIES = {
    "book": ["book"],
    "clean_tool": ["bleach_cleanser", "sponge", "dustpan_and_brush"],
    "laptop": ["laptop"],
    "monitor": ["laptop", "keyboard"],  # no monitor in Housekeep: the desk set stands in
    "keyboard": ["keyboard"],
    "mouse": ["mouse", "mouse_pad"],
    "pen": ["pencil_case", "large_marker", "crayon"],
    "deco": ["vase", "picture_frame", "plant", "candle_holder", "clock"],
    "dishware": ["bowl", "cup", "mug", "plate", "saucer"],
    "pan": ["pan", "saute_pan", "skillet", "dutch_oven"],
    "cushion": ["cushion", "pillow"],
    "tv": ["set-top_box", "portable_speaker"],  # no TV: what stands on a TV stand
    "desk_light": ["table_lamp"],
    "floor_light": ["lamp"],
    "utensil": ["fork", "spatula", "spoon", "knife"],
    "food": ["apple", "banana", "cereal", "cracker_box", "orange"],
    "shoe": ["shoe", "shoe_box"],
    "remote": ["remote_control"],
    "phone": ["phone_stand", "tablet", "wireless_accessory"],
}
KINDS = {
    "floor": ["carpet"],
    "bed": ["bed"],
    "sofa": ["sofa"],
    "seat": ["chair", "office chair", "sofa chair", "stool"],
    "low_table": ["coffee table"],
    "table": ["table", "console table"],
    "counter": ["counter", "cooktop", "stove", "sink"],
    "cabinet_top": ["bottom cabinet", "chest", "dryer", "washer"],
    "shelf": ["shelf"],
    "high_shelf": ["top cabinet"],
}

d = json.load(open(SRC))
objects = {o: k for k, o in enumerate(d["objects"])}
recs = d["room_receptacles"]
ranks = d["ranks"]
out = {}
for cat, objs in CATEGORIES.items():
    row = {}
    for kind, names in KINDS.items():
        shares = []
        for r, rr in enumerate(recs):
            if rr.split("|", 1)[1] not in names:
                continue
            votes = [a > 0 for o in objs for a in ranks[r][objects[o]]]
            shares.append(sum(votes) / len(votes))
        row[kind] = round(sum(shares) / len(shares), 4) if shares else 0.0
    out[cat] = row
# Kinds whose receptacles got no vote for any object (Housekeep's annotators did not
# rank them) take the nearest kind's value; then each row is scaled to a maximum of 1.
FALLBACK = {"low_table": "table", "high_shelf": "shelf"}
for kind, near in FALLBACK.items():
    if all(row[kind] == 0.0 for row in out.values()):
        for row in out.values():
            row[kind] = row[near]
for row in out.values():
    top = max(row.values())
    for k in row:
        row[k] = round(row[k] / top, 4)
doc = {
    "format": "place-cloud/support-prior@1",
    "source": "Housekeep (Kant et al., ECCV 2022; MIT licence): share of 10 annotators who call a receptacle of this kind correct for the category's objects; built by scripts/support_prior.py; kinds without votes (low_table, high_shelf) take table\u0027s and shelf\u0027s; each row scaled to a maximum of 1",
    "acceptability": out,
}
path = os.path.join(ROOT, "src", "model", "support_prior.json")
with open(path + ".tmp", "w") as f:
    json.dump(doc, f, indent=1)
    f.write("\n")
os.replace(path + ".tmp", path)
for cat, row in out.items():
    print(f"{cat:12s} " + " ".join(f"{k}={v:.2f}" for k, v in row.items()))
