"""KH bounds per preset: not calibrated yet (compare reports the metrics unbounded)."""
from __future__ import annotations

BOUNDS: dict[str, dict] = {}
