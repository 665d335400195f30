"""paper_repro: a reproducible toolkit for Aittala, Weyrich & Lehtinen (2013),
"Practical SVBRDF Capture In The Frequency Domain", ACM TOG 32(4) (SIGGRAPH 2013).

One module per concept of the paper (see README.md for the map):

- :mod:`paper_repro.setup`      screen frame, camera and sample plane (Sec. 4.1, App. A)
- :mod:`paper_repro.gaussians`  closed-form 2-D Gaussian algebra (Sec. 6)
- :mod:`paper_repro.emission`   monitor emission and response linearisation (Sec. 4.2)
- :mod:`paper_repro.patterns`   window, frequency set, phase patterns (Sec. 4.3, 8)
- :mod:`paper_repro.diffuse`    1/D^4 as three Gaussians, affine factor (Sec. 5.1, App. B)
- :mod:`paper_repro.specular`   two-lobe half-vector model (Sec. 5.2, App. C)
- :mod:`paper_repro.fresnel`    Schlick's approximation, F0 = 0.06 (Sec. 5.2)
- :mod:`paper_repro.model`      the predicted spectrum, Eq. (9)-(12)
"""

__version__ = "0.1.0"
