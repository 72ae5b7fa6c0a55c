"""The held-out topology set: the rules reasoner's figure on it is measured here, not copied."""

from __future__ import annotations

from relafford_drake.knowledge.evaluate import evaluate_reasoner, load_eval_set
from relafford_drake.knowledge.kb import DATA_DIR

HOLDOUT = DATA_DIR / "eval_topology_holdout.yaml"
# 39/41: both misses are directions ("screw the lid onto the jar", "flip the switch off").
KNOWN_MISSES = {
    "screw the lid onto the jar",
    "flip the switch off",
}
MIN_EXACT = 39


def test_rules_reasoner_on_the_held_out_set_misses_only_known_directions():
    items = load_eval_set(HOLDOUT)
    assert len(items) == 41
    r = evaluate_reasoner("rules", items)
    assert r["crashes"] == 0 and r["false_rejects"] == 0
    assert r["rejected"] == "2/2"
    assert r["joint"] == 1.0
    assert round(r["exact"] * len(items)) >= MIN_EXACT, r["failures"]
    misses = {f["text"]: f for f in r["failures"]}
    assert set(misses) <= KNOWN_MISSES, r["failures"]  # any other miss is a regression
    for f in misses.values():
        # Right object, part and magnitude; only the direction (the sign) is wrong.
        ((want,), (got,)) = f["expected"], f["got"]
        w_cat, w_part, w_dir, w_q = want.split("/")
        g_cat, g_part, g_dir, g_q = got.split("/")
        assert (g_cat, g_part) == (w_cat, w_part) and g_dir != w_dir, f
        assert abs(float(g_q) + float(w_q)) < 1e-3, f
