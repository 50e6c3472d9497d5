import subprocess
import sys

import groupdet
import simcrowd


def test_versions_agree():
    assert groupdet.__version__ == simcrowd.__version__


def test_groupdet_never_imports_simcrowd():
    # Data flows one way: simcrowd may import groupdet, never the reverse.
    code = (
        "import sys, pkgutil, importlib, groupdet\n"
        "for m in pkgutil.walk_packages(groupdet.__path__, 'groupdet.'):\n"
        "    try: importlib.import_module(m.name)\n"
        "    except ImportError: pass\n"
        "print('simcrowd' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_cli_help_lists_commands():
    for _prog, mod in (("groupdet", "groupdet.cli"), ("simcrowd", "simcrowd.cli")):
        out = subprocess.run([sys.executable, "-m", mod, "--help"], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        assert "COMMAND" in out.stdout
