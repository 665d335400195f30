"""The reconstruction's settings (paper Sec. 7, App. D, E): :class:`FitConfig`."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from .. import model
from . import lm, priors
from .initial import InitialGuess


@dataclass(frozen=True)
class FitConfig:
    """Settings of the reconstruction (Sec. 7). :meth:`paper` gives the paper's method as
    published; the default adds this project's lobe and restarts.

    ====================  ========  ===============================================================
    setting               whose     what
    ====================  ========  ===============================================================
    ``stages``            paper     coupled stages (width, LM iterations), Sec. 7.1 footnote 1
    ``high_res``          paper     the per-pixel stage (width, LM iterations), Sec. 7.1
    ``data_weight``       paper     the data term's weight against App. E's priors
    ``point_priors``      paper     App. E's point priors (:class:`~paper_repro.fit.priors.PointPriors`)
    ``smoothness``        paper     App. E's smoothness priors, relaxed by 32/w (Sec. 7.1)
    ``initial``           paper     App. D's initial guess (:class:`~paper_repro.fit.initial.InitialGuess`)
    ``upsample_window``   paper     the upsampling's window, Sec. 7.2
    ``cg_iterations``     project   conjugate-gradient steps of the coupled solve (the paper's solver
                                    is not printed)
    ``chunk``             project   pixels per band of the per-pixel stage (one task, saved for
                                    resuming; bigger bands pad less)
    ``saturation``        project   photo values counted as clipped (None: the store's mask)
    ``refit_fraction``    project   restart pixels leaving more of their data unexplained (None: no
                                    restarts at all)
    ``refit_cost``        project   ... or with a cost above this times the median pixel's
    ``flat_restarts``     project   normal searches around the flat normal for the still flagged
    ``refit_albedo``      project   the lobe search where a_d or a_s exceeds a white diffuser's
    ``lobe_fraction``     project   the lobe search where more of the data is unexplained
    ``neighbour_restarts`` project  the still flagged start from their neighbours' fits
    ``neighbour_fraction`` project  ... and so do those leaving more of the data unexplained
    ``neighbour_passes``  project   rounds of neighbour restarts
    ``uncertainty``       project   per-pixel standard deviations in the result
                                    (:mod:`paper_repro.fit.uncertainty`)
    ``placement_iterations`` project LM steps of the joint per-pixel fit over several screen
                                    placements (:mod:`paper_repro.fit.placements`; only with them), at most
    ``placement_tolerance`` project ... a pixel stops once its joint cost falls by less than this
                                    fraction over a round of ``placements.ROUND`` steps (converged)
    ``horizon_fraction``  project   ... each placement's data dropped at the pixels that see more of
                                    its screen below their tangent plane (None: all kept;
                                    :func:`~paper_repro.fit.placements.facing`)
    ``lobe``              both      ``"app_c"``: App. C's lobe (the paper's); ``"microfacet"``: the
                                    Beckmann microfacet lobe's moments (this project's default);
                                    ``"ggx"``: two GGX lobes as eight Gaussians (this project's,
                                    :data:`paper_repro.model.SPECULAR_LOBES`)
    ``ior``               both      the Fresnel law across the microfacet lobe: None, Schlick's at
                                    ``F0`` = 0.06 (the paper's Sec. 5.2); a number, the exact
                                    dielectric of that index (this project's, for a material its
                                    user knows: 1.5 for most plastics; relight it with
                                    ``render.Dielectric`` of the same index)
    ``metal``             project   the material is a metal: Schlick's law at its grey
                                    ``model.fresnel.METAL_F0`` (0.7) across the lobe, nearly flat
                                    (relight it with ``fresnel="conductor"``); not with ``ior``
    ====================  ========  ===============================================================

    The restarts are described in :func:`paper_repro.fit.restarts.fit_pixels`; what each buys on
    the accuracy samples is in ``figures/README.md``.
    """

    stages: tuple = ((32, 12), (64, 3), (128, 3))
    high_res: tuple = (512, 4)
    data_weight: float = lm.DATA_WEIGHT
    point_priors: priors.PointPriors = field(default_factory=priors.PointPriors)
    smoothness: priors.SmoothnessPriors = field(default_factory=priors.SmoothnessPriors)
    initial: InitialGuess = field(default_factory=InitialGuess)
    upsample_window: int = 5
    cg_iterations: int = 60
    chunk: int = 65536
    saturation: float | None = None
    refit_fraction: float | None = 0.02
    lobe_fraction: float | None = 0.002
    refit_cost: float | None = 30.0
    flat_restarts: bool = True
    refit_albedo: float = 1.0
    neighbour_restarts: bool = True
    neighbour_fraction: float | None = 0.0005
    neighbour_passes: int = 2
    uncertainty: bool = True
    placement_iterations: int = 60
    placement_tolerance: float = 1e-4
    horizon_fraction: float | None = 0.05
    lobe: str = "microfacet"
    ior: float | None = None
    metal: bool = False

    def __post_init__(self):
        model.lobe_strength(self.lobe)  # ValueError for an unknown lobe
        if self.ior is not None and not (isinstance(self.ior, (int, float)) and 1 < self.ior < 10):
            raise ValueError(f"ior: the material's index of refraction, a number above 1 (1.5 for most plastics), got {self.ior!r}")
        if self.metal and self.ior is not None:
            raise ValueError(f"metal: a metal has no real index of refraction; give ior {self.ior} (a dielectric) or metal, not both")

    @classmethod
    def paper(cls, **changes) -> "FitConfig":
        """The paper's method (Sec. 7, App. C-E): App. C's specular lobe, and of this project's
        restarts of the per-pixel stage only the basic ones (``refit_fraction``; the paper prints
        none: ``refit_fraction=None`` turns them off too); ``changes`` override fields."""
        base = dict(lobe="app_c", lobe_fraction=None, refit_cost=None, flat_restarts=False, refit_albedo=float("inf"),
                    neighbour_restarts=False, neighbour_fraction=None)
        return cls(**{**base, **changes})

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)
