"""Example sweep specs shipped with ringnav: ``ringnav sweep --example NAME``."""
