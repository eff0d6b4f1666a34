"""Renderer profiles: where RenderMan renderers disagreed and RISpec was silent, a profile
picks the renderer a shader was tuned on, so it looks as it did there.

A profile changes the meaning of a built-in in lowering (``ir/lower.py``), so the OSL back
end and the reference evaluator, which both run the lowered IR, follow it alike.

| behaviour | rispec | prman | bmrt | aqsis | pixie | source |
|---|---|---|---|---|---|---|
| ``specular()`` exponent | 1/roughness | 1/roughness | 8/roughness | 8/roughness | 10/roughness | RISpec 3.2 15.6 (``specularbrdf``); BMRT's and Aqsis' shadeops use 8, Pixie's 10 |

Not modelled (every profile gives the RISpec meaning; docs/compat.md says so):
- ``noise()``/``cellnoise()``: all five return values in [0, 1] centred on 0.5 (RISpec
  15.1); their lattices differ, so a noise pattern is never bit-identical to any of them;
  rsl_bridge uses OSL's (Perlin's improved noise), for every profile.
- ``random()``: a different sequence in every renderer (and every render in some);
  rsl_bridge's is a hash of P and a call counter, repeatable.
- ``faceforward(N, I)`` at exactly grazing incidence: RISpec's definition gives 0
  (``sign(0)``), which rsl_bridge keeps for every profile.
- ``__nondiffuse`` / ``__nonspecular``: all five skip such lights in ``diffuse()`` /
  ``specular()``, as ``ir/stdlib.sl`` does.
"""

from __future__ import annotations

from .records import record


@record(frozen=True)
class Profile:
    name: str
    #: ``specular()``'s exponent is ``specular_exponent / roughness``
    specular_exponent: float
    description: str


PROFILES: dict[str, Profile] = {p.name: p for p in (
    Profile("rispec", 1.0, "the RenderMan Interface Specification 3.2 (default)"),
    Profile("prman", 1.0, "Pixar's PhotoRealistic RenderMan (as RISpec)"),
    Profile("bmrt", 8.0, "BMRT: specular exponent 8/roughness"),
    Profile("aqsis", 8.0, "Aqsis: specular exponent 8/roughness"),
    Profile("pixie", 10.0, "Pixie: specular exponent 10/roughness"),
)}
DEFAULT_PROFILE = "rispec"


def get_profile(name: str | None) -> Profile:
    """The profile called ``name`` (None: the default). KeyError for an unknown name."""
    return PROFILES[name or DEFAULT_PROFILE]
