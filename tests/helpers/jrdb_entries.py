"""Hand-written JRDB-Act label entries, in the layout of ``docs/jrdb-act.md``."""


def label_entry(pid, box, cluster, no_eval=False, stat=1):
    """One label entry: person ``pid``, ``box`` xywh pixels, ``cluster_ID`` ``cluster``."""
    return {
        "label_id": f"pedestrian:{pid}",
        "box": list(box),
        "attributes": {"occlusion": "Mostly_visible", "truncated": "false", "no_eval": no_eval},
        "social_group": {"cluster_ID": cluster, "cluster_stat": stat},
        "action_label": {"walking": 1},
        "social_activity": {"walking": 1},
    }
