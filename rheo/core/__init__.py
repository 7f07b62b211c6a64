"""Scenes, profiles, provenance, the seed's published parameters, errors and figures:
the data every other room passes around.  May import :mod:`rheo.laws` only (no dolfinx)."""
