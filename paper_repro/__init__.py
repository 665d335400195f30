"""paper_repro: a reproducible toolkit for Aittala, Weyrich & Lehtinen (2013),
"Practical SVBRDF Capture In The Frequency Domain", ACM TOG 32(4) (SIGGRAPH 2013).

One module per concept of the paper (see README.md for the map):

- :mod:`paper_repro.model.setup`      screen frame, camera and sample plane (Sec. 4.1, App. A)
- :mod:`paper_repro.model.gaussians`  closed-form 2-D Gaussian algebra (Sec. 6)
- :mod:`paper_repro.model.emission`   monitor emission and response linearisation (Sec. 4.2)
- :mod:`paper_repro.model.patterns`   window, frequency set, phase patterns (Sec. 4.3, 8)
- :mod:`paper_repro.model.diffuse`    1/D^4 as three Gaussians, affine factor (Sec. 5.1, App. B)
- :mod:`paper_repro.model.specular`   two-lobe half-vector model (Sec. 5.2, App. C)
- :mod:`paper_repro.model.fresnel`    Schlick's approximation, F0 = 0.06 (Sec. 5.2)
- :mod:`paper_repro.model`      the predicted spectrum, Eq. (9)-(12)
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
