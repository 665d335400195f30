"""paper_repro: a reproducible toolkit for Aittala, Weyrich & Lehtinen (2013),
"Practical SVBRDF Capture In The Frequency Domain", ACM TOG 32(4) (SIGGRAPH 2013).

One package per stage of the paper's pipeline, one module per concept inside (README.md has the map):

- :mod:`paper_repro.model`        the image formation model (Sec. 4-6, App. A-C)
- :mod:`paper_repro.capture`      capture stores, photos in and out, the fit's readers (Sec. 4.3, 8)
- :mod:`paper_repro.calibration`  the monitor's emission and the geometry (Sec. 4.2, App. A)
- :mod:`paper_repro.fit`          the reconstruction (Sec. 7, App. D, E)
- :mod:`paper_repro.render`       the maps under new light and views (Sec. 5.3, 8)
- :mod:`paper_repro.simulate`     the capture simulator (the ground truth)
- :mod:`paper_repro.export`       the maps for other renderers (EXR, Mitsuba 3, glTF)
- :mod:`paper_repro.figures`      what the notebooks draw with

and on top of them :mod:`~paper_repro.evaluate`, :mod:`~paper_repro.pipeline`,
:mod:`~paper_repro.accuracy`, :mod:`~paper_repro.diagnosis`, :mod:`~paper_repro.bench` and the
command line (:mod:`~paper_repro.cli`).
"""

__version__ = "0.1.0"


def _enable_compilation_cache() -> None:
    """Keep XLA's compiled programs on disk (JAX's persistent compilation cache), so that a later
    process (the next fit, the next notebook's kernel, the next test run) loads what an earlier one
    compiled instead of compiling it again: seconds per program on a CPU, a third of a 1024 x 1024
    fit's time when cold. The cache lives in ``$XDG_CACHE_HOME/paper-repro/jax`` (default
    ``~/.cache``); ``PAPER_REPRO_JAX_CACHE=DIR`` moves it, ``PAPER_REPRO_JAX_CACHE=0`` turns it off,
    and a cache configured for JAX itself (``JAX_COMPILATION_CACHE_DIR``) is left alone."""
    import os

    setting = os.environ.get("PAPER_REPRO_JAX_CACHE", "")
    if setting == "0" or os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return
    import jax

    if jax.config.jax_compilation_cache_dir:
        return
    cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    jax.config.update("jax_compilation_cache_dir", setting or os.path.join(cache, "paper-repro", "jax"))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.1)


_enable_compilation_cache()
