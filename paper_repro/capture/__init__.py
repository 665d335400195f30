"""Captures (paper Sec. 4, 8): their geometry and patterns, the store, photos in and out, the data
manifest, the readers.

- :mod:`~paper_repro.capture.setup`     screen frame, camera and sample plane (Sec. 4.1, App. A)
- :mod:`~paper_repro.capture.patterns`  window, frequency set, phase patterns (Sec. 4.3, 8)
- :mod:`~paper_repro.capture.store`     the capture store's schema (zarr v3, opened with xarray),
  writing and validating stores, clip levels and the photo groups of each measurement
- :mod:`~paper_repro.capture.photo_io`  a folder of photos and a geometry file into a store, and back
- :mod:`~paper_repro.capture.manifest`  content checksums of the built-in datasets (``data verify``)
- :mod:`~paper_repro.capture.readers`   a store's spectra, saturation mask, sample points and geometry
  as the fit reads them (Sec. 4.3's four-phase spectra, Sec. 7.1's downsampling)
"""
