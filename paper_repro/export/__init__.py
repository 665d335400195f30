"""The fitted maps out into other renderers: textures in the conventions renderers expect, a
Mitsuba 3 scene and a glTF 2.0 material.

* :mod:`.textures`: linear EXR textures (base colour, specular albedo, Beckmann and GGX
  roughness, tangent-space and signed normal maps, sigma, gamma, valid) with colour primaries and
  the sample's physical size in their headers; the roughness conversions (Beckmann alpha,
  the GGX alpha fitted to App. C's two-Gaussian lobe).
* :mod:`.mitsuba`: a Mitsuba 3 scene (XML and textures) of the sample under the capture's screen,
  seen from its camera, and the helpers that render it (``scalar_rgb``).
* :mod:`.gltf`: a glTF 2.0 quad with a metallic-roughness material, and a structural validator.

The command line: ``paper-repro export RESULT --out DIR [--format exr|mitsuba|gltf]``. How exact
each mapping is, and what it loses, is in the module docs and README.md ("Using the maps in a
renderer").
"""

from .textures import TEXTURES, beckmann_alpha, export_textures, ggx_alpha, tangent_normal  # noqa: F401
