"""Retired options in a recipe (a checkpoint's included): read at the value that behaved as
today's code, refused at any other, naming the key and the commit that has the option."""

import pytest

from groupdet.recipe import RecipeError, recipe_from_text
from groupdet.retired import RETIRED_IN, RETIRED_KEYS

SMALL = """
data:
  train: [ucy:zara01]
  val: [ucy:zara02]
"""


def _with(key: str, value: str) -> str:
    *outer, last = key.split(".")
    lines, indent = [], ""
    for part in outer:
        lines.append(f"{indent}{part}:")
        indent += "  "
    lines.append(f"{indent}{last}: {value}")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("key", sorted(k for k in RETIRED_KEYS if not k.startswith("data.")))
def test_a_retired_key_at_its_neutral_value_reads_as_without_it(key):
    neutral = RETIRED_KEYS[key]
    text = str(neutral).lower() if isinstance(neutral, bool) else str(neutral)
    assert recipe_from_text(SMALL + _with(key, text)) == recipe_from_text(SMALL)


def test_a_retired_augmentation_inside_data_reads_too():
    plain = recipe_from_text(SMALL)
    assert recipe_from_text(SMALL + "  augment:\n    scale: 0.0\n") == plain


@pytest.mark.parametrize(
    "key,value",
    [
        ("model.pair_features", "true"),
        ("model.node_input", "motion"),
        ("loss.pos_weight", "4"),
        ("loss.pos_weight", "true"),  # True == 1.0 in Python, but not the neutral value
        ("optim.weight_ema", "0.998"),
        ("optim.weight_decay", "1e-4"),
    ],
)
def test_a_retired_option_switched_on_is_refused(key, value):
    with pytest.raises(RecipeError) as err:
        recipe_from_text(SMALL + _with(key, value), "r.yaml")
    assert key in str(err.value) and RETIRED_IN in str(err.value)
