"""The detector network: shapes, ablations, padding and permutation invariance, features."""

from dataclasses import replace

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


def _panorama_window(turn=0.0, scale=1.0):
    """Three people, one of them across the seam of a 1000-pixel panorama, ``turn`` pixels
    round the panorama and the image ``scale`` times larger."""
    boxes = np.array(
        [
            [[980, 20, 1000, 60], [985, 20, 1005, 60]],  # walks across the seam
            [[10, 30, 20, 50], [12, 30, 22, 50]],  # farther away: half as tall
            [[500, 0, 540, 80], [500, 0, 540, 80]],  # nearer, on the far side
        ],
        np.float64,
    )
    boxes[..., [0, 2]] = (boxes[..., [0, 2]] + turn) % 1000.0
    right = boxes[..., 2] < boxes[..., 0]  # a box that the turn cut at the seam
    boxes[..., 2][right] += 1000.0
    return TrackWindow(
        boxes=(boxes * scale).astype(np.float32),
        present=np.ones((3, 2), bool),
        person_ids=[0, 1, 2],
        frames=[0, 1],
        image_size=(1000.0 * scale, 100.0 * scale),
        wrap=True,
    )


def test_local_pixel_frame_is_centred_scaled_and_unchanged_by_turning_or_zooming():
    cfg = DetectorConfig(dim=8, layers=1, heads=2, meter_scale=1.0, pixel_frame="local")
    x, _ = window_features(_panorama_window(), cfg)
    # key-frame box heights 40, 20, 80 px: median 40 px for 1.7 m
    per_px = 1.7 / 40.0
    # the two people near the seam sit 5 + 17 = 22 px apart (centres 995 and 1017)
    centre_x = (x[:, -1, 0] + x[:, -1, 2]) / 2
    assert abs((centre_x[1] - centre_x[0]) - 22 * per_px) < 1e-5
    np.testing.assert_allclose(x[0, 0, 2] - x[0, 0, 0], 20 * per_px, rtol=1e-6)  # widths kept
    key_cy = (x[:, -1, 1] + x[:, -1, 3]) / 2
    assert abs(key_cy.mean()) < 1e-6  # centred on the key-frame centroid
    for turn, scale in [(250.0, 1.0), (517.0, 1.0), (0.0, 3.0), (333.0, 0.5)]:
        xt, _ = window_features(_panorama_window(turn, scale), cfg)
        np.testing.assert_allclose(xt, x, atol=1e-4)
    image, _ = window_features(_panorama_window(), DetectorConfig(dim=8, layers=1, heads=2))
    assert not np.allclose(image[..., :4], x[..., :4], atol=1e-3)  # the paper's frame differs
    xs, _ = window_features(_panorama_window(250.0), DetectorConfig(dim=8, layers=1, heads=2))
    assert not np.allclose(xs, image, atol=1e-3)  # and moves with the turn


def test_both_frames_give_nine_channels_the_presence_flag_last():
    both = DetectorConfig(dim=8, layers=1, heads=2, meter_scale=1.0, pixel_frame="both")
    x, _ = window_features(_panorama_window(), both)
    image, _ = window_features(_panorama_window(), replace(both, pixel_frame="image"))
    local, _ = window_features(_panorama_window(), replace(both, pixel_frame="local"))
    assert x.shape == (3, 2, 9)
    np.testing.assert_array_equal(x[..., :4], image[..., :4])
    np.testing.assert_array_equal(x[..., 4:8], local[..., :4])
    np.testing.assert_array_equal(x[..., 8], image[..., 4])
    m, _ = window_features(_meter_window(), replace(both, meter_scale=5.0))
    plain, _ = window_features(_meter_window(), DetectorConfig(meter_scale=5.0))
    np.testing.assert_array_equal(m[..., :4], plain[..., :4])
    np.testing.assert_array_equal(m[..., 4:8], plain[..., :4])  # a metric window, twice
    # the network takes nine channels, padding keeps the flag last, and it runs batched
    net = GroupDetectorNet(both)
    batch = collate([_panorama_window(), _meter_window()], both)
    assert batch.x.shape[-1] == 9 and net(batch.x, batch.dist, batch.mask).logits.shape == (2, 3, 3)
    assert batch.x[1, :2, :, 8].tolist() == [[1, 0, 1], [1, 1, 1]]


def test_local_pixel_frame_leaves_metric_windows_alone():
    local = DetectorConfig(dim=8, layers=1, heads=2, pixel_frame="local")
    x0, _ = window_features(_meter_window(), TINY)
    x1, _ = window_features(_meter_window(), replace(TINY, pixel_frame="local"))
    np.testing.assert_array_equal(x0, x1)
    with pytest.raises(ConfigError, match="pixel_frame"):
        DetectorConfig(pixel_frame="camera")
    assert local.pixel_frame == "local"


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


# --- retired options: a checkpoint that stored one at its neutral value still loads ----------


def _stored_with(tmp_path, **extra):
    """A checkpoint of TINY whose stored config also holds ``extra`` (as one written before
    those options were retired would)."""
    from groupdet.checkpoint import save_checkpoint

    path = save_checkpoint(tmp_path / "a.pt", _net(), k_mode="linkage")
    payload = torch.load(path, weights_only=True)
    payload["config"].update(extra)
    torch.save(payload, path)
    return path


def test_a_retired_key_at_its_neutral_value_is_dropped(tmp_path):
    from groupdet.checkpoint import load_checkpoint
    from groupdet.retired import RETIRED

    path = _stored_with(tmp_path, **RETIRED)
    ckpt = load_checkpoint(path)
    assert ckpt.config == TINY
    assert not set(RETIRED) & set(ckpt.config.to_dict())


@pytest.mark.parametrize(
    "key,value",
    [
        ("node_input", "motion"),
        ("pair_features", True),
        ("distance_frames", "shared"),
        ("affinity_skip", True),
    ],
)
def test_a_checkpoint_that_used_a_retired_option_is_refused_naming_key_and_commit(
    tmp_path, key, value
):
    from groupdet.checkpoint import load_checkpoint
    from groupdet.errors import GroupdetError
    from groupdet.retired import RETIRED_IN

    path = _stored_with(tmp_path, **{key: value})
    with pytest.raises(GroupdetError) as err:
        load_checkpoint(path)
    text = str(err.value)
    assert f"config.{key}" in text and RETIRED_IN in text and repr(value) in text


def test_the_shipped_checkpoint_is_written_by_this_code_and_holds_no_retired_key():
    """The shipped checkpoint was trained from a recipe after the options of
    :mod:`groupdet.retired` left; older checkpoints that hold them at their neutral values
    still load (test above)."""
    from groupdet.checkpoint import load_checkpoint
    from groupdet.detector import pretrained_path
    from groupdet.retired import RETIRED

    stored = torch.load(pretrained_path(), weights_only=True)["config"]
    assert not set(RETIRED) & set(stored)
    ckpt = load_checkpoint(pretrained_path())
    loaded = ckpt.config.to_dict()
    assert {k: v for k, v in loaded.items() if k in stored} == stored
    # fields added after it was written load at their defaults
    defaults = DetectorConfig().to_dict()
    assert {k: v for k, v in loaded.items() if k not in stored} == {
        k: defaults[k] for k in loaded if k not in stored
    }
