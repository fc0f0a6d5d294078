"""JavaScript probes for driving the explorer page from a script (tests, benchmarks, demos).

The page names its Bokeh models (``plane``, ``start``, ``trajectory``, ...), so a
browser driver such as Playwright can find a point on screen without knowing
the layout: ``page.evaluate(POINT_JS, "start")`` gives the pixel position of the
start handle, where a drag begins.
"""

from __future__ import annotations

#: Pixel position of the first point of a named ColumnDataSource on the plane figure.
POINT_JS = """(name) => {
  const doc = Bokeh.documents[0];
  const view = Bokeh.index.get_one(doc.get_model_by_name("plane"));
  const src = doc.get_model_by_name(name);
  const box = view.canvas_view.el.getBoundingClientRect();
  return [box.left + view.frame.x_scale.compute(src.data.x[0]),
          box.top + view.frame.y_scale.compute(src.data.y[0])];
}"""
