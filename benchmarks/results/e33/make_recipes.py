"""E33 candidate recipes: the shipped recipe plus the families stream (M), and M with recency
(MR); full-data and leave-one-scene-out folds (the held-out scene dropped from data.train).

    python benchmarks/results/e33/make_recipes.py OUTDIR    # from the project root
"""

import sys

import yaml

from groupdet.recipe import load_recipe

base = load_recipe("recipes/shipped.yaml")
STREAM = "sim:families?view=both&windows=600&workers=1"
VAL = [
    "sim:families?view=world&windows=200&workers=1",
    "sim:families?view=camera&windows=200&workers=1",
]
d = base.to_yaml()
doc = yaml.safe_load(d)
doc["data"]["train"].append({"spec": STREAM, "weight": 1.0})
doc["data"]["val"] += VAL
for name, extra in [("M", {}), ("MR", {"recency_halflife": 3.0})]:
    for held in [None, "zara01", "zara02", "students03"]:
        x = yaml.safe_load(yaml.safe_dump(doc))
        x["model"].update(extra)
        if held:
            x["data"]["train"] = [e for e in x["data"]["train"] if e["spec"] != f"ucy:{held}"]
        out = f"{sys.argv[1]}/{name}-{held or 'full'}.yaml"
        open(out, "w").write(yaml.safe_dump(x, sort_keys=False))
        load_recipe(out)  # validates
        print(out)
