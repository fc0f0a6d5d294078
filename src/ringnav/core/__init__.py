"""Foundations every layer uses: angles, size limits, JSON, table cells, elementary functions."""
