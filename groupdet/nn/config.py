"""Architecture configuration of the detector: frozen, validated, with the paper's defaults."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any, ClassVar

from ..errors import ConfigError
from ..lift import PANORAMA_LIFTS
from ..params import BOOLEAN, Interval, Options, Validated, check_value

__all__ = ["DetectorConfig", "ABLATIONS"]

#: Ablation name -> the config field it switches on (the ablations the paper reports;
#: ``docs/detector.md``, "Ablations").
ABLATIONS: dict[str, str] = {
    "gat": "gat",  # GAT instead of the graph transformer
    "no_euclidean": "no_euclidean",  # affinity MLP on [H_N,i, H_N,j, D_ij] instead of [D_E, D]
    "no_motion": "no_motion",  # key-frame box only ("Det" instead of "Track")
    "no_residual": "no_residual",  # H_N = H' instead of H + H'
}

_POSITIVE_INT = [Interval(int, 1, None)]


@dataclass(frozen=True)
class DetectorConfig(Validated):
    """The detector's architecture.

    Defaults follow the paper where it states a value (LSTM hidden size 32, 5 graph
    transformer layers, 8 heads). The paper does not state the transformer's width; it
    reports about 700K parameters, which ``dim=104`` reproduces (7.2e5) (see ``groupdet info``).
    The shipped model is smaller (see ``docs/detector.md``).

    Args:
        lstm_hidden: LSTM hidden size (paper: 32).
        dim: width of node and edge features in the graph transformer.
        layers: number of graph transformer (or GAT) layers (paper: 5).
        heads: attention heads per layer (paper: 8); must divide ``dim``.
        ffn_mult: FFN width as a multiple of ``dim`` (paper: 2).
        dropout: dropout rate inside the layers (0 disables it).
        affinity_hidden: hidden width of the affinity MLP.
        count_hidden: hidden width of each cardinality branch (paper: 16).
        meter_scale: meters per unit of the normalized coordinates of ``units="meters"``
            windows (coordinates are relative to the window's key-frame centroid).
        pixel_frame: how ``units="pixels"`` boxes are normalized: ``"image"`` (the paper's:
            x by the image width, y by its height) or ``"local"`` (relative to the window's
            key-frame centroid, in pseudo-meters at the median key-frame box height, read as
            a person of :data:`groupdet.nn.features.PERSON_HEIGHT` meters, divided by
            ``meter_scale``), so that a camera window's coordinates have the scale of a
            metric one whatever the people's distance to the camera, or ``"both"`` (the
            paper's four coordinates and the local frame's four, nine input channels; a
            metric window's second four repeat its first: :mod:`groupdet.nn.features`).
        gat: ablation, GAT layers (Velickovic et al. 2018) instead of the graph transformer.
        no_euclidean: ablation, no feature distance D_E: the affinity MLP sees
            ``[H_N,i, H_N,j, D_ij]`` (symmetrized) instead of ``[D_E,ij, D_ij]``.
        no_motion: ablation, only the key-frame box: the LSTM sees one step and D is the
            key-frame GIoU distance.
        no_residual: ablation, ``H_N = H'`` instead of ``H + H'``.
        recency_halflife: the track distance D's weighting of the window's frames: 0 (the
            paper's uniform mean over frames, the default) or h > 0 window frames: frame
            weights ``2 ** (-age / h)``, 1 at the key frame, halving every h frames back
            (:func:`groupdet.distance.recency_weights`), so that what people did last
            counts most and a person who walked away reads as apart sooner.
        linkage_cut: with ``k_mode="linkage"``, the mean affinity a merge of average
            linkage needs (the cut of ``1 - Y'`` is ``1 - linkage_cut``); an inference
            setting, no effect on the network or its training (default 0.5).
        pixel_linkage_cut: the same cut for pixel windows (``units="pixels"``), or None
            (the default): ``linkage_cut`` for every window. An inference setting: the
            validation during training groups every window at ``linkage_cut``.
        pixel_cut_per_halving: how much a pixel window's cut rises for each halving of its
            length below ``pixel_window_frames``: a window of T < F frames groups at
            ``min(0.95, cut + s * log2(F / T))``, ``cut`` the pixel cut above (0, the
            default: every length at ``cut``). The network joins more in short pixel
            windows (log E52); an inference setting like the cut.
        pixel_window_frames: F above, frames: the length of the pixel windows the network
            was trained on, at and above which the pixel cut applies as it is (default 16,
            the simulated pixel windows: every 2nd frame of 15 fps).
        pixel_window_seconds: None (the default): a window's length is its frame count T;
            a number: its length is read in seconds of history, T times its median frame
            step (``frames`` over ``fps``; one frame, or no ``fps``: T frames at
            ``pixel_window_frames / pixel_window_seconds`` Hz), and the halvings are counted
            against this many seconds, so that a window of another frame rate that spans
            the network's time is not read as short (log E53).
        pixel_distance_frames: the frames a pixel window's track distance D averages over:
            ``"union"`` (OSPA's, the paper's, the default: a frame where only one of the pair
            has a box counts as the cut-off 1) or ``"shared"`` (the frames both are seen,
            :func:`groupdet.distance.shared_track_distance`), so that a track that begins
            inside the window is read by where it is (log E54). Changes what the network
            reads, training included; set by ``groupdet tune`` like the inference settings.
        fill_gaps: the longest gap inside a track, in seconds, that the detector fills in
            before reading a window (:func:`groupdet.tracks.fill_gaps`: the box interpolated
            between the sightings either side, as a tracker's interpolation does), so that a
            missed box does not read as the person being elsewhere; 0 fills nothing (the
            paper's input, the default), ``inf`` every gap. An inference setting, no effect on
            the network or its training.
        panorama_lift: how the detector reads a 360-degree panorama window: ``"none"`` (its
            pixels, the paper's, the default) or ``"ground"`` (lifted to the ground plane
            first, a metric window of 0.6 m footprints every 0.4 s: :mod:`groupdet.lift`;
            after ``fill_gaps``, and read with the metric windows' symmetry and cut; log
            E58). An inference setting: the network's training and its validation read
            panoramas as pixels.
        top_view_blend: the weight, in [0, 1], of ``baseline:proximity``'s affinity (at its
            defaults, tuned on the bundled UCY scenes) averaged with the network's in windows
            given in meters (top views: ETH/UCY-style files, the world view), before they are
            grouped; 0 (the default) reads every window by the network alone, and windows in
            pixels (cameras, panoramas, lifted or not) always are (log E69-E70:
            :func:`groupdet.blend.top_view_affinity`). An inference setting: the network's
            training and its validation read the network alone.
        pinhole_lift: how the detector reads a pixel window of a pinhole camera that carries
            its intrinsics (``TrackWindow.intrinsics``): ``"none"`` (its pixels, the default)
            or ``"ground"`` (lifted to the ground plane first, as ``panorama_lift`` lifts a
            panorama: :func:`groupdet.lift.lift_panorama` with ``pinhole=True``). Windows
            without intrinsics (the JRDB and ETH/UCY layouts carry none) are read in pixels either way. An
            inference setting like ``panorama_lift``.
        attention_neighbours: K > 0: in every graph-transformer (or GAT) layer each person
            attends to the K people nearest by the track distance D, and to themselves, and
            the edge stream is computed for those edges only
            (:func:`groupdet.nn.layers.nearest_people`), so that a crowd of n people costs
            n (K + 1) edges instead of n^2; windows of K + 1 people or fewer are read
            exactly as with 0, everyone attending to everyone (the paper's, the default).
            The affinity and count heads read every pair as before. Training reads it too;
            set on a trained checkpoint by ``groupdet tune`` it changes what the network
            computes on crowds (log E78: on the one real crowd, -.003 to -.007 with K = 48
            and 32, so the shipped checkpoint keeps 0).
    """

    lstm_hidden: int = 32
    dim: int = 104
    layers: int = 5
    heads: int = 8
    ffn_mult: int = 2
    dropout: float = 0.0
    affinity_hidden: int = 16
    count_hidden: int = 16
    meter_scale: float = 5.0
    pixel_frame: str = "image"
    gat: bool = False
    no_euclidean: bool = False
    no_motion: bool = False
    no_residual: bool = False
    recency_halflife: float = 0.0
    linkage_cut: float = 0.5
    fill_gaps: float = 0.0
    pixel_linkage_cut: float | None = None
    pixel_cut_per_halving: float = 0.0
    pixel_window_frames: int = 16
    pixel_window_seconds: float | None = None
    pixel_distance_frames: str = "union"
    panorama_lift: str = "none"
    top_view_blend: float = 0.0
    attention_neighbours: int = 0
    pinhole_lift: str = "none"

    constraints: ClassVar = {
        "lstm_hidden": _POSITIVE_INT,
        "dim": _POSITIVE_INT,
        "layers": _POSITIVE_INT,
        "heads": _POSITIVE_INT,
        "ffn_mult": _POSITIVE_INT,
        "affinity_hidden": _POSITIVE_INT,
        "count_hidden": _POSITIVE_INT,
        "dropout": [Interval(float, 0, 1, closed="left")],
        "meter_scale": [Interval(float, 0, None, closed="neither")],
        "pixel_frame": [Options("image", "local", "both")],
        **{name: [BOOLEAN] for name in ABLATIONS.values()},
        "recency_halflife": [Interval(float, 0, None)],
        "linkage_cut": [Interval(float, 0, 1, closed="neither")],
        "fill_gaps": [Interval(float, 0, None)],
        "pixel_linkage_cut": [None, Interval(float, 0, 1, closed="neither")],
        "pixel_cut_per_halving": [Interval(float, 0, 1)],
        "pixel_window_frames": [Interval(int, 2, None)],
        "pixel_window_seconds": [None, Interval(float, 0, None, closed="neither")],
        "pixel_distance_frames": [Options("union", "shared")],
        "panorama_lift": [Options(*PANORAMA_LIFTS)],
        "top_view_blend": [Interval(float, 0, 1)],
        "attention_neighbours": [Interval(int, 0, None)],
        "pinhole_lift": [Options(*PANORAMA_LIFTS)],
    }

    def check(self) -> None:
        super().check()
        if self.dim % self.heads:
            raise ConfigError(
                "DetectorConfig.heads", f"expected a divisor of dim={self.dim}, got {self.heads}"
            )

    @property
    def ablation(self) -> str | None:
        """The name of the ablation switched on, ``None`` for the full model (several: joined by '+')."""
        on = [name for name, f in ABLATIONS.items() if getattr(self, f)]
        return "+".join(on) if on else None

    def with_ablation(self, name: str | None) -> DetectorConfig:
        """A copy with ablation ``name`` (one of :data:`ABLATIONS`, or None/"none") on."""
        if name is None or name == "none":
            return self
        check_value(name, [Options(*ABLATIONS, "none")], "ablation")
        return replace(self, **{ABLATIONS[name]: True})

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain mapping (what a checkpoint stores; read back with
        :func:`groupdet.params.from_mapping`)."""
        return asdict(self)
