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
