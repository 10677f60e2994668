"""Rock media (Paper I) and the dynamic contact of large bodies (Paper H).

- :mod:`~granwave.rock.gauges` -- strain-gauge records: arrival, peak, speed with its uncertainty, attenuation,
  duration, wavelength; the CSV format.
- :mod:`~granwave.rock.hertz_gauge` -- gauge strain <-> contact half-width <-> load (Paper I eqs. 1-4), the
  gauge averaging error (Fig. 5), and where the inversion stops being trustworthy.
- :mod:`~granwave.rock.brazil` -- Brazilian tests (eq. 5), Tables A-C and their data checks.
- :mod:`~granwave.rock.calcite` -- the marble's mineral: moduli of a crack-free aggregate.
- :mod:`~granwave.rock.marble` -- marble disks in the DEM: calibration, repeated loading.
- :mod:`~granwave.rock.contact_size` -- Paper H eqs. 1-2 and the Rayleigh speed.
"""

from granwave.rock import brazil, calcite, contact_size, gauges, hertz_gauge

# marble runs the DEM: import it by name (``from granwave.rock import marble``), so reading lab records loads no engine
__all__ = ["brazil", "calcite", "contact_size", "gauges", "hertz_gauge"]
