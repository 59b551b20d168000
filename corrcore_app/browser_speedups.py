"""Two reads of the CSS cascade that BokehJS (3.9) makes at every paint, answered without a style
recalculation, and one write it makes at every paint, skipped when it changes nothing. Installed on the
served page's document (``install``), once per browser window.

BokehJS lets a page theme its canvas through ``--bk-*`` CSS custom properties: every read of a line,
fill, text or hatch property (``VisualProperties._get_css_value``) first asks
``getComputedStyle(el).getPropertyValue("--bk-...")``, and every axis asks the plot's font size
(``PlotView.base_font_size``, ``getComputedStyle(el).fontSize``) for each of its label sets. Between two
reads a paint moves the renderers' DOM elements, so each read forces a style recalculation of the whole
page (Panel's page: about 700 models in shadow roots). Measured in headless Chromium on the served
page, one speed-slider step: 1765 - 2070 such reads, 140 - 270 ms of the browser's main thread, then
another ~100 ms in ``base_font_size`` (see docs/limits.md, "Latency").

The app sets no ``--bk-*`` property anywhere (its figures are styled through their Bokeh models, a test
checks the app's CSS), so the first read always answers "": it is answered so at once. The plot's font
size is read once per task (a microtask clears it), as no paint can change it.

At every paint, each renderer (axis, grid, legend, annotation) writes its DOM element's position into
its stylesheet (``InlineStyleSheet.replace``), which sets a ``<style>``'s text even when it is the same:
the browser parses the sheet again and restyles, and the next read of a size or a style (the axes'
``has_size_changed``, a legend's ``getBoundingClientRect``) waits for a style recalculation and a
layout. An unchanged text is no longer written. Measured, a CPU profile of six speed steps on the
served page (3D view paused): BokehJS's repaints 517 -> 215 ms, ``base_font_size`` 162 -> 14 ms,
``getBoundingClientRect`` 82 -> 12 ms.
"""

from __future__ import annotations

JS = r"""
if (window.Bokeh != null && !window.__corrcore_speedups) {
  window.__corrcore_speedups = true;
  const visual = Bokeh.require("core/visuals/visual");
  visual.VisualProperties.prototype._get_css_value = function(_name) { return ""; };
  const canvas = Bokeh.require("models/plots/plot_canvas");
  const proto = canvas.PlotView.prototype;
  const read = Object.getOwnPropertyDescriptor(proto, "base_font_size").get;
  Object.defineProperty(proto, "base_font_size", {
    configurable: true,
    get() {
      if (this.__corrcore_font_size === undefined) {
        this.__corrcore_font_size = read.call(this);
        queueMicrotask(() => { this.__corrcore_font_size = undefined; });
      }
      return this.__corrcore_font_size;
    },
  });
  const dom = Bokeh.require("core/dom");
  dom.InlineStyleSheet.prototype._update = function(css) {
    if (this.el.textContent !== css) this.el.textContent = css;
  };
}
"""


def install(doc) -> None:
    """Patch the page's BokehJS once its document is ready (a ``document_ready`` callback of ``doc``)."""
    from bokeh.models import CustomJS
    doc.js_on_event("document_ready", CustomJS(code=JS))
