"""What the benchmarks share about scoring a grouper on windows."""

from __future__ import annotations

from groupdet.metrics import GroupingScores


def f1_with_groups(grouper, windows) -> float:
    """Group match F1 at T = 2/3 of ``grouper`` on the ``windows`` with a labelled group (as
    ``groupdet eval`` prints it), the windows read in one ``predict_many`` call."""
    scores = GroupingScores()
    for w, p in zip(windows, grouper.predict_many(windows)):
        scores.add(p.labels, w.groups)
    return float(scores.summary(labelled_groups_only=True)["group_match"]["2/3"]["f1"])
