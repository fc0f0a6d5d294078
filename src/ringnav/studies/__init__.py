"""Studies built from many closed-loop runs."""
