"""Architecture configuration of the detector: frozen, validated, with the paper's defaults."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Mapping

from ..errors import ConfigError

__all__ = ["DetectorConfig", "ABLATIONS"]

#: Ablation name -> the config field it switches on (method.md, "Ablations the paper reports").
ABLATIONS: dict[str, str] = {
    "gat": "gat",  # GAT instead of the graph transformer
    "no_euclidean": "no_euclidean",  # affinity MLP on [H_N,i, H_N,j, D_ij] instead of [D_E, D]
    "no_motion": "no_motion",  # key-frame box only ("Det" instead of "Track")
    "no_residual": "no_residual",  # H_N = H' instead of H + H'
}


@dataclass(frozen=True)
class DetectorConfig:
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
        gat: ablation, GAT layers (Velickovic et al. 2018) instead of the graph transformer.
        no_euclidean: ablation, no feature distance D_E: the affinity MLP sees
            ``[H_N,i, H_N,j, D_ij]`` (symmetrized) instead of ``[D_E,ij, D_ij]``.
        no_motion: ablation, only the key-frame box: the LSTM sees one step and D is the
            key-frame GIoU distance.
        no_residual: ablation, ``H_N = H'`` instead of ``H + H'``.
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
    gat: bool = False
    no_euclidean: bool = False
    no_motion: bool = False
    no_residual: bool = False

    def __post_init__(self) -> None:
        for name in ("lstm_hidden", "dim", "layers", "heads", "ffn_mult", "affinity_hidden", "count_hidden"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"DetectorConfig.{name}: expected an integer >= 1, got {value!r}")
        if self.dim % self.heads:
            raise ConfigError(f"DetectorConfig.heads: must divide dim={self.dim}, got {self.heads}")
        if not (isinstance(self.dropout, (int, float)) and 0.0 <= self.dropout < 1.0):
            raise ConfigError(f"DetectorConfig.dropout: expected a number in [0, 1), got {self.dropout!r}")
        if not (isinstance(self.meter_scale, (int, float)) and self.meter_scale > 0):
            raise ConfigError(f"DetectorConfig.meter_scale: expected a positive number of meters, got {self.meter_scale!r}")
        for name in ABLATIONS.values():
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"DetectorConfig.{name}: expected true or false, got {getattr(self, name)!r}")

    @property
    def ablation(self) -> str | None:
        """The name of the ablation switched on, ``None`` for the full model (several: joined by '+')."""
        on = [name for name, f in ABLATIONS.items() if getattr(self, f)]
        return "+".join(on) if on else None

    def with_ablation(self, name: str | None) -> "DetectorConfig":
        """A copy with ablation ``name`` (one of :data:`ABLATIONS`, or None/"none") on."""
        if name is None or name == "none":
            return self
        if name not in ABLATIONS:
            raise ConfigError(f"ablation: expected one of {sorted(ABLATIONS)} or 'none', got {name!r}")
        return replace(self, **{ABLATIONS[name]: True})

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "config") -> "DetectorConfig":
        """Build from a mapping; unknown keys are an error naming ``where``."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where}: expected a mapping of DetectorConfig fields, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{where}: unknown DetectorConfig fields {unknown}; known: {sorted(known)}")
        try:
            return cls(**dict(data))
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
