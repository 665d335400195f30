"""The capture simulator: plays the screen and the camera of the paper's setup (Sec. 4, 8).

It renders each photo by numerical integration of a *physically standard* reflectance over the
screen (Lambert plus a microfacet lobe with Smith shadowing, optional anisotropy and
self-shadowing), lit by an LCD with a non-Gaussian emission profile, 8-bit levels
shown through the thresholded binary frames of Sec. 4.2, and photographed by a noisy 14-bit
linear camera. It never calls the analytic model (``model``, ``diffuse``, ``specular``): the gap
between the two is the approximation error the paper accepts (docs/conventions.md).

Each sample chooses its material (:class:`.brdf.Material`): Beckmann or GGX lobes, their weights,
and the Fresnel term (Schlick with F0 = 0.06 by default, off, exact dielectric, or a conductor's
complex index of refraction); and its screen (the LCD profile, or a flat constant-radiance one).
The four samples of :data:`.samples.MATERIALS` lie outside the analytic model's family.

Modules: :mod:`.display` (the screen), :mod:`.brdf` (the reflectance), :mod:`.camera`,
:mod:`.render` (the quadrature), :mod:`.samples` (the procedural materials), :mod:`.capture`
(whole captures as stores).
"""
