"""``ringnav explore``: an interactive page over the library (docs/EXPLORER.md).

:mod:`~ringnav.explore.model` computes what the page shows (no Bokeh there);
:mod:`~ringnav.explore.app` is the Bokeh document and :mod:`~ringnav.explore.serve`
the local server. Needs the ``explore`` extra.
"""
