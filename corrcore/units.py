"""Unit conversions at the edges (UI, CLI, paper presets); the solvers work in SI only."""

KMH = 1 / 3.6
"""m/s per km/h: ``speed_m_s = speed_kmh * KMH``, ``speed_kmh = speed_m_s / KMH``."""
