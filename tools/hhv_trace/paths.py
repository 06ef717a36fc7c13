# Where hhv-trace finds the repository's CAN contract: can_dbc/hhv.dbc and can_dbc/busload.py,
# relative to this package's checkout (tools/hhv_trace -> repo root), overridable by --dbc / HHV_DBC.
from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType
from typing import Optional

from hhv_trace.errors import TraceError

#: The repository checkout this package lives in (tools/hhv_trace/ -> ../..).
REPO_ROOT = Path(__file__).resolve().parents[2]


def default_dbc() -> Path:
    """The DBC used without --dbc: $HHV_DBC if set, else <repo>/can_dbc/hhv.dbc."""
    env = os.environ.get("HHV_DBC")
    return Path(env) if env else REPO_ROOT / "can_dbc" / "hhv.dbc"


def load_dbc(path: Optional[Path] = None):
    """Loads the DBC with cantools. Returns a cantools Database; raises TraceError with one line."""
    import cantools

    path = Path(path) if path is not None else default_dbc()
    if not path.is_file():
        raise TraceError(f"{path}: no such DBC file; pass --dbc with the path to can_dbc/hhv.dbc")
    try:
        return cantools.database.load_file(str(path), strict=True)
    except Exception as exc:  # cantools raises many kinds of parse errors
        raise TraceError(f"{path}: cantools cannot load this DBC ({exc}); pass a valid --dbc")


def busload_module(dbc_path: Optional[Path] = None) -> Optional[ModuleType]:
    """can_dbc/busload.py of the DBC engineer (next to the DBC, else in this checkout), imported
    by path so its worst-case frame-length formula is reused, not rewritten. None if absent."""
    candidates = []
    if dbc_path is not None:
        candidates.append(Path(dbc_path).resolve().parent / "busload.py")
    candidates.append(REPO_ROOT / "can_dbc" / "busload.py")
    for path in candidates:
        if path.is_file():
            spec = importlib.util.spec_from_file_location("hhv_can_dbc_busload", path)
            module = importlib.util.module_from_spec(spec)
            sys.modules[spec.name] = module  # its @dataclass needs to find its module
            try:
                spec.loader.exec_module(module)
            except Exception:
                del sys.modules[spec.name]
                continue
            if hasattr(module, "frame_bits_worst_case"):
                return module
    return None
