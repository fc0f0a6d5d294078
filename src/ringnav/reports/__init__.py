"""The reports of ``ringnav reproduce``: the paper's numbers beside ours, its errata, Section 6."""
