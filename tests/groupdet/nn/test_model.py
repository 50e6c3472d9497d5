"""The detector network: shapes, ablations, padding and permutation invariance, features."""

import numpy as np
import pytest
import torch

from groupdet.errors import ConfigError
from groupdet.nn import ABLATIONS, DetectorConfig, GroupDetectorNet, collate, window_features
from groupdet.nn.features import group_targets
from groupdet.nn.synthetic import random_walk_window
from groupdet.params import from_mapping
from groupdet.tracks import TrackWindow

TINY = DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8)


def _net(config=TINY, seed=0):
    torch.manual_seed(seed)
    return GroupDetectorNet(config).eval()


@pytest.mark.parametrize("ablation", ["none", *ABLATIONS])
def test_shapes_and_symmetry_for_every_ablation(ablation):
    cfg = TINY.with_ablation(ablation)
    net = _net(cfg)
    rng = np.random.default_rng(0)
    ws = [random_walk_window(rng, n) for n in (3, 7, 1)]
    b = collate(ws, cfg)
    assert b.x.shape == (3, 7, 1 if cfg.no_motion else 15, 5)
    with torch.no_grad():
        out = net(b.x, b.dist, b.mask)
    assert out.logits.shape == (3, 7, 7) and out.count.shape == (3,)
    assert torch.allclose(out.logits, out.logits.transpose(1, 2), atol=1e-5)
    assert torch.isfinite(out.logits).all()


@pytest.mark.parametrize("ablation", ["none", "gat"])
def test_padding_does_not_change_a_graph(ablation):
    cfg = TINY.with_ablation(ablation)
    net = _net(cfg)
    rng = np.random.default_rng(1)
    small, big = random_walk_window(rng, 4), random_walk_window(rng, 9)
    with torch.no_grad():
        alone = collate([small], cfg)
        o1 = net(alone.x, alone.dist, alone.mask)
        both = collate([small, big], cfg)
        o2 = net(both.x, both.dist, both.mask)
    assert torch.allclose(o1.logits[0], o2.logits[0, :4, :4], atol=1e-5)
    assert torch.allclose(o1.count[0], o2.count[0], atol=1e-4)


def test_permuting_people_permutes_the_affinity():
    net = _net()
    w = random_walk_window(np.random.default_rng(2), 6)
    perm = np.array([3, 0, 5, 1, 4, 2])
    with torch.no_grad():
        a = collate([w], TINY)
        b = collate([w.subset(perm)], TINY)
        la = net(a.x, a.dist, a.mask).logits[0]
        lb = net(b.x, b.dist, b.mask).logits[0]
    assert torch.allclose(la[perm][:, perm], lb, atol=1e-5)


def test_paper_config_has_about_700k_parameters():
    cfg = DetectorConfig()
    assert (cfg.layers, cfg.heads, cfg.lstm_hidden) == (5, 8, 32)
    n = GroupDetectorNet(cfg).num_parameters()
    assert 6.5e5 < n < 7.5e5


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"heads": 3}, "heads"),
        ({"layers": 0}, "layers"),
        ({"dropout": 1.0}, "dropout"),
        ({"meter_scale": 0}, "meter_scale"),
        ({"gat": 1}, "gat"),
    ],
)
def test_config_validation_names_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        DetectorConfig(**kwargs)


def test_config_round_trip_and_unknown_keys():
    cfg = TINY.with_ablation("no_motion")
    assert from_mapping(DetectorConfig, cfg.to_dict()) == cfg
    assert cfg.ablation == "no_motion"
    with pytest.raises(ConfigError, match="config.bogus: unknown key 'bogus'"):
        from_mapping(DetectorConfig, {"bogus": 1}, where="config")
    with pytest.raises(ConfigError, match="config.layers: expected an integer >= 1, got 0"):
        from_mapping(DetectorConfig, {"layers": 0}, where="config")
    with pytest.raises(
        ConfigError, match="DetectorConfig.heads: expected a divisor of dim=16, got 3"
    ):
        DetectorConfig(dim=16, heads=3)
    with pytest.raises(ConfigError, match="ablation: expected one of 'gat', .*'none', got 'nope'"):
        TINY.with_ablation("nope")


def _meter_window(offset=0.0):
    boxes = np.array(
        [
            [[0, 0, 1, 1], [9, 9, 9.5, 9.5], [2, 0, 3, 1]],
            [[5, 5, 6, 6], [5, 6, 6, 7], [5, 7, 6, 8]],
        ],
        np.float32,
    ) + np.float32(offset)
    present = np.array([[True, False, True], [True, True, True]])
    return TrackWindow(
        boxes=boxes,
        present=present,
        person_ids=[1, 2],
        frames=[0, 1, 2],
        units="meters",
        groups=[0, -1],
    )


def test_gaps_repeat_the_last_box_and_clear_the_presence_flag():
    x, d = window_features(_meter_window(), DetectorConfig(meter_scale=1.0))
    # key-frame centroid: ((2.5 + 5.5) / 2, (0.5 + 7.5) / 2) = (4, 4)
    np.testing.assert_allclose(x[0, 1, :4], x[0, 0, :4])  # the gap repeats frame 0's box
    np.testing.assert_allclose(x[0, 0, :4], [-4, -4, -3, -3])
    np.testing.assert_array_equal(x[:, :, 4], [[1, 0, 1], [1, 1, 1]])
    assert d.shape == (2, 2) and d[0, 1] == d[1, 0]


def test_meter_features_do_not_depend_on_the_world_origin():
    x0, _ = window_features(_meter_window(0.0), TINY)
    x1, _ = window_features(_meter_window(100.0), TINY)
    np.testing.assert_allclose(x0, x1, atol=1e-4)


def test_pixels_are_divided_by_image_size_and_panorama_tracks_unwrap():
    boxes = np.array([[[990, 10, 1010, 50], [5, 10, 25, 50]]], np.float32)  # crosses the seam
    w = TrackWindow(
        boxes=boxes,
        present=np.ones((1, 2), bool),
        person_ids=[0],
        frames=[0, 1],
        image_size=(1000, 100),
        wrap=True,
    )
    x, _ = window_features(w, TINY)
    np.testing.assert_allclose(x[0, 1, :4], [0.005, 0.1, 0.025, 0.5], atol=1e-6)
    np.testing.assert_allclose(
        x[0, 0, :4], [-0.01, 0.1, 0.01, 0.5], atol=1e-6
    )  # moved next to the key frame


def test_group_targets_make_unknown_people_singletons():
    w = _meter_window()
    np.testing.assert_array_equal(group_targets(w), [0, 1])
    w2 = w.with_groups([-1, 7])
    np.testing.assert_array_equal(group_targets(w2), [0, 1])


# --- the inference path against the reference implementation --------------------------------

SHIPPED_SIZE = DetectorConfig(dim=32, heads=4, layers=2)


@pytest.mark.parametrize(
    "cfg",
    [SHIPPED_SIZE, DetectorConfig(dim=16, heads=4, layers=3, lstm_hidden=8, ffn_mult=3)]
    + [TINY.with_ablation(a) for a in ABLATIONS],
    ids=lambda c: f"dim{c.dim}-L{c.layers}-{c.ablation or 'full'}",
)
def test_inference_path_equals_reference(cfg):
    net = _net(cfg, seed=3)
    rng = np.random.default_rng(4)
    # a batch of small padded graphs (several graphs per edge block) and one graph large
    # enough to be split into row blocks
    batches = [
        [random_walk_window(rng, n) for n in (5, 1, 23, 12, 2, 30)],
        [random_walk_window(rng, 130, area=25.0)],
    ]
    for ws in batches:
        b = collate(ws, cfg)
        with torch.no_grad():
            ref = net.forward_reference(b.x, b.dist, b.mask)
            fast = net(b.x, b.dist, b.mask)
        with torch.inference_mode():
            fast2 = net(b.x, b.dist, b.mask)
        real = b.mask[:, :, None] & b.mask[:, None, :]
        for out in (fast, fast2):
            assert torch.allclose(out.affinity[real], ref.affinity[real], atol=1e-5, rtol=0)
            assert torch.allclose(out.count, ref.count, atol=1e-4, rtol=0)


def test_forward_uses_the_reference_when_recording_gradients():
    net = _net()
    b = collate([random_walk_window(np.random.default_rng(5), 6)], TINY)
    out = net(b.x, b.dist, b.mask)
    assert out.logits.requires_grad  # training still gets the differentiable path
    out.logits.sum().backward()
    assert net.layers[0].qkv.weight.grad is not None
    with pytest.raises(RuntimeError, match="no_grad"):
        net.forward_inference(b.x, b.dist, b.mask)


@pytest.mark.parametrize(
    "B, N, edges", [(1, 1, 8), (3, 4, 40), (2, 50, 400), (5, 7, 10), (0, 3, 10)]
)
def test_edge_blocks_cover_every_row_once(B, N, edges):
    from groupdet.nn.layers import edge_blocks

    seen = np.zeros((B, N), int)
    for b0, b1, i0, i1 in edge_blocks(B, N, edges):
        assert (b1 - b0 == 1) or (i0, i1) == (0, N)  # contiguous in a [B, N, N, ...] tensor
        seen[b0:b1, i0:i1] += 1
    assert (seen == 1).all()


def test_inference_shortcuts_leave_the_state_dict_and_copies_intact():
    """The inference path's cached layer tuples are not parameters: the state dict keys are
    the registered ones, and a deep copy's cache points at the copy's own layers."""
    import copy

    torch.manual_seed(0)
    net = GroupDetectorNet(DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8))
    keys = list(net.state_dict())
    assert not any("_linears" in k for k in keys)
    twin = copy.deepcopy(net)
    for layer, orig in zip(twin.layers, net.layers):
        assert layer._linears[0] is layer.ffn_h[0] and layer._linears[0] is not orig.ffn_h[0]
    assert list(twin.state_dict()) == keys


def test_kept_scratch_works_across_grad_modes_and_threads():
    # The edge stream's scratch memory outlives a call: created under inference_mode it
    # must still serve a later torch.no_grad call, and each thread gets its own.
    import threading

    from groupdet.nn import layers

    layers._SCRATCH.__dict__.clear()
    net = _net(SHIPPED_SIZE, seed=5)
    b = collate([random_walk_window(np.random.default_rng(6), 140, area=25.0)], SHIPPED_SIZE)
    with torch.no_grad():
        ref = net.forward_reference(b.x, b.dist, b.mask).affinity
    with torch.inference_mode():
        first = net(b.x, b.dist, b.mask).affinity
    assert layers._SCRATCH.buffers  # the call kept its scratch
    with torch.no_grad():
        second = net(b.x, b.dist, b.mask).affinity
    other = {}

    def run() -> None:
        with torch.inference_mode():
            other["aff"] = net(b.x, b.dist, b.mask).affinity
        other["buffers"] = dict(layers._SCRATCH.buffers)

    t = threading.Thread(target=run)
    t.start()
    t.join()
    for out in (first, second, other["aff"]):
        assert torch.allclose(out, ref, atol=1e-5, rtol=0)
    mine = layers._SCRATCH.buffers
    assert all(other["buffers"][key].data_ptr() != buf.data_ptr() for key, buf in mine.items())


# --- the scene-invariant options (node_input="motion", pair_features) ----------------------

INVARIANT = DetectorConfig(
    dim=16, heads=4, layers=2, lstm_hidden=8, node_input="motion", pair_features=True
)


def _turned(window, k: int, mirror: bool, shift=(0.0, 0.0)):
    """The window turned by k * 90 degrees about the origin, optionally mirrored (x -> -x)
    first, then shifted: symmetries that map axis-aligned square footprints onto themselves."""
    b = window.boxes.astype(np.float64)
    c = np.stack([(b[..., 0] + b[..., 2]) / 2, (b[..., 1] + b[..., 3]) / 2], -1)
    half = np.stack([(b[..., 2] - b[..., 0]) / 2, (b[..., 3] - b[..., 1]) / 2], -1)
    if mirror:
        c[..., 0] = -c[..., 0]
    for _ in range(k % 4):
        c = np.stack([-c[..., 1], c[..., 0]], -1)
        half = half[..., ::-1]
    c = c + np.asarray(shift)
    boxes = np.concatenate([c - half, c + half], -1).astype(np.float32)
    from dataclasses import replace

    return replace(
        window, boxes=np.where(window.present[..., None], boxes, np.nan).astype(np.float32)
    )


@pytest.mark.parametrize("k,mirror", [(1, False), (2, False), (3, True), (0, True)])
def test_invariant_inputs_do_not_change_when_a_scene_is_turned_mirrored_or_moved(k, mirror):
    w = random_walk_window(np.random.default_rng(11), 9)
    x0, d0 = window_features(w, INVARIANT)
    x1, d1 = window_features(_turned(w, k, mirror, shift=(37.0, -12.5)), INVARIANT)
    np.testing.assert_allclose(x1, x0, atol=2e-4)
    np.testing.assert_allclose(d1, d0, atol=2e-4)
    # the paper's box input does change (the model could learn where groups stand)
    xb0, _ = window_features(w, TINY)
    xb1, _ = window_features(_turned(w, k, mirror), TINY)
    assert not np.allclose(xb0, xb1, atol=1e-3)


def test_motion_features_by_hand():
    # one person walking 1 m/s along x for three frames at 2 fps, 0.5 m boxes, absent in frame 1
    boxes = np.array([[[0, 0, 0.5, 0.5], [0.5, 0, 1.0, 0.5], [1.0, 0, 1.5, 0.5]]], np.float32)
    present = np.array([[True, False, True]])
    w = TrackWindow(
        boxes=boxes, present=present, person_ids=[1], frames=[0, 1, 2], units="meters", fps=2.0
    )
    x, _ = window_features(w, DetectorConfig(node_input="motion"))
    # gaps repeat the last box: frame 1 = frame 0, then 1 m in 0.5 s = 2 m/s = 4 body widths/s
    np.testing.assert_allclose(x[0, :, 0], [0.0, 0.0, 4.0], atol=1e-6)
    np.testing.assert_allclose(
        x[0, :, 1], [0.2, 0.2, 0.0], atol=1e-6
    )  # 2 bw from the key position / 10
    np.testing.assert_allclose(x[0, :, 2], 1.0)
    np.testing.assert_array_equal(x[0, :, 3], [1, 0, 1])


def test_pair_features_by_hand():
    # two people 1.2 m apart (2 body widths of 0.6 m) walking side by side, a third standing 6 m off
    T = 3
    boxes = np.zeros((3, T, 4), np.float32)
    for t in range(T):
        for i, (x, y) in enumerate([(t * 0.4, 0.0), (t * 0.4, 1.2), (6.0, 0.0)]):
            boxes[i, t] = [x - 0.3, y - 0.3, x + 0.3, y + 0.3]
    present = np.ones((3, T), bool)
    present[2, 0] = False
    w = TrackWindow(
        boxes=boxes,
        present=present,
        person_ids=[1, 2, 3],
        frames=[0, 1, 2],
        units="meters",
        fps=1.0,
    )
    _, d = window_features(w, DetectorConfig(pair_features=True))
    assert d.shape == (3, 3, 5)
    np.testing.assert_allclose(
        d[0, 1, 1:], [1 - np.exp(-2 / 4), 1 - np.exp(-2 / 4), 0.0, 1.0], atol=1e-5
    )
    # person 3: mean distance over the two frames both are present; velocity difference 0.4 m/s
    mean_d = np.mean([np.hypot(6.0 - 0.4, 0.0), np.hypot(6.0 - 0.8, 0.0)]) / 0.6
    np.testing.assert_allclose(d[0, 2, 1], 1 - np.exp(-mean_d / 4), atol=1e-5)
    np.testing.assert_allclose(d[0, 2, 3], 1 - np.exp(-(0.4 / 0.6) / 2), atol=1e-5)
    np.testing.assert_allclose(d[0, 2, 4], 2 / 3, atol=1e-6)
    np.testing.assert_array_equal(np.diagonal(d[..., 1:], axis1=0, axis2=1), 0.0)
    np.testing.assert_allclose(d, d.transpose(1, 0, 2), atol=1e-6)


@pytest.mark.parametrize(
    "cfg",
    [
        INVARIANT,
        DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8, pair_features=True),
        DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8, node_input="motion"),
        INVARIANT.with_ablation("no_euclidean"),
        INVARIANT.with_ablation("gat"),
        INVARIANT.with_ablation("no_motion"),
        DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8, affinity_skip=True),
        DetectorConfig(
            dim=16, heads=4, layers=2, lstm_hidden=8, affinity_skip=True, pair_features=True
        ),
        DetectorConfig(
            dim=16, heads=4, layers=2, lstm_hidden=8, affinity_skip=True, no_euclidean=True
        ),
        DetectorConfig(
            dim=16,
            heads=4,
            layers=2,
            lstm_hidden=8,
            affinity_skip=True,
            no_euclidean=True,
            pair_features=True,
        ),
    ],
    ids=[
        "motion+pairs",
        "pairs",
        "motion",
        "pairs-no_euclidean",
        "pairs-gat",
        "pairs-no_motion",
        "skip",
        "skip-pairs",
        "skip-no_euclidean",
        "skip-pairs-no_euclidean",
    ],
)
def test_options_inference_path_equals_reference(cfg):
    net = _net(cfg, seed=3)
    if net.affinity_skip is not None:  # a trained skip, not the zero it starts at
        with torch.no_grad():
            net.affinity_skip.weight.normal_(0.0, 1.0, generator=torch.Generator().manual_seed(1))
    rng = np.random.default_rng(4)
    for ws in (
        [random_walk_window(rng, n) for n in (5, 1, 23, 12)],
        [random_walk_window(rng, 130, area=25.0)],
    ):
        b = collate(ws, cfg)
        assert b.x.shape[-1] == (4 if cfg.node_input == "motion" else 5)
        assert b.dist.dim() == (4 if cfg.pair_features else 3)
        with torch.no_grad():
            ref = net.forward_reference(b.x, b.dist, b.mask)
            fast = net(b.x, b.dist, b.mask)
        real = b.mask[:, :, None] & b.mask[:, None, :]
        assert torch.allclose(fast.affinity[real], ref.affinity[real], atol=1e-5, rtol=0)
        assert torch.allclose(fast.count, ref.count, atol=1e-4, rtol=0)


def test_invariant_model_groups_a_turned_scene_exactly_the_same():
    from groupdet.detector import Detector

    det = Detector(_net(INVARIANT, seed=7), k_mode="linkage")
    rng = np.random.default_rng(12)
    for w in (random_walk_window(rng, n) for n in (4, 11, 25)):
        a0, _ = det.forward_windows([w])[0]
        for k, mirror in ((1, False), (2, True), (3, False)):
            a1, _ = det.forward_windows([_turned(w, k, mirror, shift=(5.0, 8.0))])[0]
            np.testing.assert_allclose(a1, a0, atol=1e-4)


# --- distance_frames: the track distance over the frames both people are seen ---------------

SHARED = DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8, distance_frames="shared")


def test_shared_distance_frames_reach_the_network_in_every_path():
    from dataclasses import replace

    from groupdet.detector import Detector
    from groupdet.distance import track_distance

    rng = np.random.default_rng(5)
    ws = []
    for n in (6, 9):
        w = random_walk_window(rng, n)
        present = w.present.copy()
        present[0, :6] = False  # person 0 is tracked from frame 6 on: the two D differ
        ws.append(
            replace(
                w,
                present=present,
                boxes=np.where(present[..., None], w.boxes, np.nan).astype(np.float32),
            )
        )
    for w in ws:
        _, d = window_features(w, SHARED)
        np.testing.assert_array_equal(d, track_distance(w, "shared"))
        assert not np.allclose(d, window_features(w, TINY)[1])
    net = _net(SHARED, seed=2)
    union_net = _net(replace(SHARED, distance_frames="union"), seed=2)  # the same weights
    for mode in ("none", "ground"):
        det = Detector(net, k_mode="linkage", symmetry=mode)
        one = det.forward_windows(ws[:1])[0][0]
        both = det.forward_windows(ws)  # the batched path
        np.testing.assert_allclose(both[0][0], one, atol=1e-5)
        b = collate(ws[:1], SHARED)
        with torch.no_grad():
            ref = net(b.x, b.dist, b.mask).affinity[0].numpy()
        if mode == "none":  # the detector's affinity is the network's off the diagonal
            off = ~np.eye(len(one), dtype=bool)
            np.testing.assert_allclose(one[off], ref[off], atol=1e-5)
        other = Detector(union_net, k_mode="linkage", symmetry=mode).forward_windows(ws[:1])[0][0]
        assert np.abs(other - one).max() > 1e-4


def test_distance_frames_is_checked_and_kept_by_a_checkpoint(tmp_path):
    from groupdet.checkpoint import load_checkpoint, save_checkpoint

    with pytest.raises(ConfigError, match="distance_frames"):
        DetectorConfig(distance_frames="intersection")
    net = _net(SHARED)
    path = tmp_path / "shared.pt"
    save_checkpoint(path, net)
    assert load_checkpoint(path).config.distance_frames == "shared"


# --- affinity_skip: a linear path that cannot switch off ------------------------------------


@pytest.mark.parametrize("no_euclidean", [False, True])
def test_affinity_skip_starts_at_zero_and_keeps_learning_where_the_mlp_is_dead(no_euclidean):
    plain_cfg = DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8, no_euclidean=no_euclidean)
    skip_cfg = DetectorConfig(
        dim=16, heads=4, layers=2, lstm_hidden=8, no_euclidean=no_euclidean, affinity_skip=True
    )
    plain, skip = _net(plain_cfg, seed=4), _net(skip_cfg, seed=4)
    assert not skip.affinity_skip.weight.any()
    missing, unexpected = skip.load_state_dict(plain.state_dict(), strict=False)
    assert missing == ["affinity_skip.weight"] and not unexpected
    rng = np.random.default_rng(6)
    ws = [random_walk_window(rng, n) for n in (5, 8)]
    b = collate(ws, plain_cfg, with_labels=True)
    with torch.no_grad():
        np.testing.assert_array_equal(
            skip(b.x, b.dist, b.mask).logits.numpy(), plain(b.x, b.dist, b.mask).logits.numpy()
        )
    # Every hidden unit of the affinity MLP switched off (the state of a run stuck on the
    # base-rate plateau): no gradient reaches the MLP, so without the skip nothing below the
    # output bias moves the affinity; the skip's weights still get a gradient.
    for net in (plain, skip):
        with torch.no_grad():
            net.affinity_mlp[0].weight.clamp_(max=0.0)
            net.affinity_mlp[0].bias.fill_(-1.0)
        net.train()
        out = net(b.x, b.dist, b.mask)
        real = (b.mask[:, :, None] & b.mask[:, None, :]).float()
        same = (b.labels[:, :, None] == b.labels[:, None, :]).float()
        loss = torch.nn.functional.binary_cross_entropy_with_logits(out.logits, same, weight=real)
        net.zero_grad()
        loss.backward()
        assert net.affinity_mlp[0].weight.grad.abs().max() == 0
    assert skip.affinity_skip.weight.grad.abs().max() > 0
