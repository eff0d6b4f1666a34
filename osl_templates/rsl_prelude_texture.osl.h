// rsl_prelude_texture.osl.h -- OSL helpers of RSL's texture-map built-ins
// (osl/texcalls.py). Same format as rsl_prelude.osl.h (see its header): one block
// per helper, emitted on demand.

// @helper rsl_texture_check
// A texture name that is not a constant (checked at translation time otherwise):
// a render-time warning when the file does not exist; the lookup itself then
// returns its missingcolor (magenta), never black.
string rsl_texture_check(string name)
{
    int found = 0;
    if (!gettextureinfo(name, "exists", found) || !found)
        warning("rsl_bridge: texture \"%s\" not found (magenta is used)\n", name);
    return name;
}

// @helper rsl_shadow requires: rsl_unshadowed
// RSL shadow(name, P) inside a light's illuminate (solar = 0) or solar (1): shadow
// maps do not exist in Cycles, so a ray is traced from P toward the light (its
// position Ps - L; along -L for solar) and the result is 1 when it is blocked.
float rsl_shadow(point p, point Ps, vector L, int solar)
{
    if (solar) return 1 - rsl_unshadowed(p, -L, 0);
    vector toward = (Ps - L) - p;
    return 1 - rsl_unshadowed(p, toward, length(toward));
}
