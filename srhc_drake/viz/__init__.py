"""Meshcat views and matplotlib scene figures."""

from srhc_drake.core.exports import lazy_exports

_EXPORTS = {
    "DeferredMeshcat": "srhc_drake.viz.meshcat_view:DeferredMeshcat",
    "draw_scene": "srhc_drake.viz.scene_figures:draw_scene",
    "NavigationVisualizer": "srhc_drake.viz.meshcat_view:NavigationVisualizer",
    "plot_plan": "srhc_drake.viz.scene_figures:plot_plan",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
