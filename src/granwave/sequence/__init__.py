"""A Cranz-Schardin sequence of isochromatic frames turned into a DEM model (issue 27).

* :mod:`~granwave.sequence.frames` reads the frames (PNG, JPEG, TIFF, camera raw) and their times (a CSV, or
  the camera's frame rate and delay) -- lab data, no engine;
* :mod:`~granwave.sequence.layout` places the assembly in the frames: from the first frame's detected disks, or a
  scenario file checked against them;
* :mod:`~granwave.sequence.model` is the DEM as a function of the free parameters (contact law, pulse, time
  origin), sampled at the frame times;
* :mod:`~granwave.sequence.forcefit` inverts every frame into contact forces and fits the DEM's histories to them;
  :mod:`~granwave.sequence.imagefit` fits the DEM drawn through the camera to the pixels;
* :mod:`~granwave.sequence.render` draws frames of any stress field (a finite element model's, a closed form), so
  the fits can be tested on sequences no DEM drew; :mod:`~granwave.sequence.outputs` writes calibration.json,
  histories.nc and the figures.
"""
