# Conda environment for paper-repro; the same dependencies as pyproject.toml (a test keeps the
# two in sync). `conda env create -f environment.yml && conda activate paper-repro`.
name: paper-repro
channels:
  - conda-forge
dependencies:
  - python>=3.11
  - pip
  - numpy>=1.26
  - scipy>=1.11
  - jax>=0.4.30
  - jaxlib>=0.4.30
  - matplotlib>=3.8
  - ipywidgets>=8.1
  - xarray>=2024.6
  - zarr>=3.0
  - tqdm>=4.66
  - pyyaml>=6.0
  - pillow>=10.0
  - jupytext>=1.16
  - nbclient>=0.10
  - nbformat>=5.10
  - ipykernel>=6.29
  - jupyterlab>=4.2
  - ipympl>=0.9.4
  - tifffile>=2024.1
  - dask>=2024.6
  - distributed>=2024.6
  - jaxopt>=0.8
  - pytest>=8.0
  - pytest-xdist>=3.5
  - hypothesis>=6.100
  - pip:
      - OpenEXR>=3.3
      - colour-science>=0.4.4
      - optimistix>=0.0.9
      - jaxtyping>=0.2.30
      - nbval>=0.11
      - mitsuba>=3.5
      - -e .
