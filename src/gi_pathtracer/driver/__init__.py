"""The render driver: everything between `gi_pathtracer.render` and the integrators.

One concept per module, each importing only those above it in this list:

* `settings` -- `RenderSettings`, every knob of a render and its validation (flag names from
  `gi_pathtracer.flags`);
* `aovs` -- the first-hit arbitrary output variables (albedo, normal, depth, coverage);
* `tiles` -- how a frame is cut into tiles, how a tile takes its samples in passes (CS184's
  adaptive stopping after each pass), progress and periodic checkpoints (`TileTracker`); it
  reads the AOVs of the camera pass through `aovs`;
* `result` -- the film a render starts from, its `RenderResult`, and `save`;
* `threads` and `distributed` -- the two backends: local threads, or a Dask cluster. Neither
  imports the other; `gi_pathtracer.renderer.render` picks one.
"""
