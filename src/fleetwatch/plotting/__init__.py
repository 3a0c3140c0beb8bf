"""Figures (matplotlib, imported lazily so the CLI starts fast and works headless)."""

from __future__ import annotations

from fleetwatch.plotting.network import plot_network

__all__ = ["plot_network"]
