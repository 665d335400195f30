r"""The image formation model (paper Sec. 4-6, App. A-C): what a pixel sees of the screen.

Modules, in the order the paper builds them (on the capture's geometry and patterns,
:mod:`paper_repro.capture.setup` and :mod:`paper_repro.capture.patterns`, which the simulator shares):

- :mod:`~paper_repro.model.gaussians`    closed-form 2-D Gaussian algebra, the window as a Gaussian (Sec. 4.3, 6)
- :mod:`~paper_repro.model.emission`     the monitor's Gaussian emission and its response (Sec. 4.2)
- :mod:`~paper_repro.model.diffuse`      :math:`1/D^4` as three Gaussians, the affine factor (Sec. 5.1, App. B)
- :mod:`~paper_repro.model.specular`     the two-lobe half-vector model (Sec. 5.2, App. C), and GGX's lobe as Gaussians
- :mod:`~paper_repro.model.fresnel`      Schlick's approximation with :math:`F_0 = 0.06` (Sec. 5.2)
- :mod:`~paper_repro.model.microfacet`   the microfacet lobe's moments on the screen (Beckmann, GGX)
- :mod:`~paper_repro.model.image_formation`  the predicted spectrum of every pixel, Eq. (9)-(12)
- :mod:`~paper_repro.model.quadrature`   the same spectra by numerical integration (the check)
- :mod:`~paper_repro.model.blocks`       fixed-size pixel blocks (one compiled shape per program)

The package exports :mod:`~paper_repro.model.image_formation`'s API (imported on first use) (``model.precompute``,
``model.spectrum``, the parameter vector's layout ``model.UNKNOWNS``, ``model.pack``, ...).
"""

from ..lazy import lazy_api

__all__ = [
    "A_D",
    "A_S",
    "ALBEDOS",
    "LOG_GAMMA_M1",
    "LOG_SIGMA",
    "N_UNKNOWNS",
    "N_X",
    "N_Y",
    "NORMAL_XY",
    "SPECULAR_LOBES",
    "UNKNOWNS",
    "GeometricJacobian",
    "PixelGeometry",
    "Precomputed",
    "Q",
    "ScreenFrame",
    "diffuse_spectrum",
    "geometric_jacobian",
    "geometric_spectra",
    "geometry_terms",
    "lobe_strength",
    "pack",
    "precompute",
    "primal",
    "primal_terms",
    "spectrum",
    "spectrum_and_jacobian",
    "specular_spectrum",
    "specular_transform_params",
    "tangent_normal",
    "unpack",
]


__getattr__ = lazy_api(__name__, ".image_formation", __all__)
"""The API of :mod:`image_formation` imported on first use (:func:`paper_repro.lazy.lazy_api`)."""
