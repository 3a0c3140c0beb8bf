"""Tests of fleetwatch.viz: figures, animation, replay page (docs/figures.md)."""
