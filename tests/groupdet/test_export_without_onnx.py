"""``groupdet export`` without the onnx package: a one-line error naming the onnx extra.

The import failure is simulated (``sys.modules["onnx"] = None`` makes ``import onnx`` raise
ImportError), so the test runs whether onnx is installed or not.
"""

from __future__ import annotations

import pytest

from groupdet.checkpoint import save_checkpoint
from groupdet.cli import main
from groupdet.errors import GroupdetError
from groupdet.export import ONNX_INSTALL, export_onnx
from groupdet.nn import DetectorConfig, GroupDetectorNet

TINY = DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8)


@pytest.fixture
def no_onnx(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "onnx", None)


def test_install_hint_names_the_extra():
    assert ONNX_INSTALL == 'pip install -e ".[onnx]"'


def test_export_command_names_the_extra(tmp_path, capsys, no_onnx):
    ckpt = save_checkpoint(tmp_path / "m.pt", GroupDetectorNet(TINY))
    out = tmp_path / "out.onnx"
    assert main(["export", "--model", str(ckpt), "--onnx", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "groupdet export: error: ONNX export needs the onnx package, which is not installed; "
        'install the onnx extra: pip install -e ".[onnx]" (in the project folder)'
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.pt"]  # nothing written


def test_missing_onnx_is_reported_before_the_model_is_loaded(tmp_path, capsys, no_onnx):
    # a missing checkpoint would be an error too: the onnx one comes first, before any work
    assert (
        main(
            ["export", "--model", str(tmp_path / "missing.pt"), "--onnx", str(tmp_path / "x.onnx")]
        )
        == 2
    )
    assert ".[onnx]" in capsys.readouterr().err


def test_export_function_names_the_extra(tmp_path, no_onnx):
    with pytest.raises(GroupdetError, match=r'pip install -e "\.\[onnx\]"'):
        export_onnx(GroupDetectorNet(TINY), tmp_path / "m.onnx")
    assert list(tmp_path.iterdir()) == []
