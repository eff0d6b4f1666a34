// rsl_prelude.osl.h -- OSL implementations of RenderMan Shading Language (RSL)
// built-ins that OSL lacks or defines differently, for Blender Cycles' OSL
// (checked against bpy 5.0.1).
//
// FORMAT (read by rsl_bridge/osl/prelude.py; do not include this file whole).
// Which helper each RSL built-in uses is rsl_bridge/osl/builtins.py (the OSL
// registry); tests/test_registries.py checks that every helper here is used.
// Each helper is a block that starts with a marker line
//     // @helper NAME requires: OTHER1 OTHER2
// ("requires:" and its list are optional; square brackets around it are
// allowed) and ends just before the next marker or at the end of the file.
// NAME is the OSL function the block defines (overloads of that one name may
// share the block) and always starts with "rsl_". Everything above the first
// marker (this header) is documentation and is never emitted. The blocks only
// use stdosl.h, which Cycles' compiler includes by itself: generated shaders
// need no #include for the prelude.
//
// Conventions
// - RSL globals that Cycles defines differently (I, N, Ng, s, t, ...) are
//   never read here: callers pass the RSL values (e.g. Nref = RSL's Ng, which is
//   `backfacing() ? -Ng : Ng` in Cycles). The only exceptions are the 1-arg
//   rsl_calculatenormal overload, which derives RSL's Ng itself, and Dx/Dy.
// - RSL float indices are truncated with (int) and clamped to the valid range
//   (comp/setcomp): OSL would otherwise report a runtime range error.
// - OSL division by zero yields 0 (checked: 1.0/0.0 == 0 in Cycles), so
//   unguarded divisions below degrade to 0 rather than inf/NaN.
// - Derivatives: in Cycles 5.0, Dx(P) and Dy(P) are NOT the steps to the next
//   pixel in raster x and y: they are two orthogonal, ~45-degree diagonal
//   vectors of about 0.96 pixel each (measured Dx(raster P) = (0.68,-0.68,0),
//   Dy(raster P) = (0.68,0.68,0)). Helpers here only use combinations that do
//   not depend on the direction of that frame (filterwidth, |Dx x Dy|,
//   least-squares Deriv).
//
// RSL -> OSL mapping for built-ins with NO helper here (OSL already matches)
// | RSL                         | OSL                   | note                          |
// |-----------------------------|-----------------------|-------------------------------|
// | noise(float|f,f|point|p,f)  | noise(...)            | both [0,1] ("uperlin")        |
// |   returning float/color/point/vector: same names, return-type overloads |
// | pnoise(... , periods)       | pnoise(...)           | same signatures, [0,1]        |
// | cellnoise(float|f,f|p|p,f)  | cellnoise(...)        | both [0,1), constant per cell |
// | (signed noise, non-RSL)     | snoise(...)           | [-1,1]                        |
// | sign(x)                     | sign(x)               | sign(0) == 0 in both (checked)|
// | round(x)                    | round(x)              | half away from zero in Cycles |
// |                             |                       | (0.5->1, -0.5->-1, 2.5->3)    |
// | mod(a,b)                    | mod(a,b)              | same a-b*floor(a/b) (checked) |
// | atan(y, x)                  | atan2(y, x)           | rename only                   |
// | xcomp/ycomp/zcomp(p)        | p[0] / p[1] / p[2]    | indexing (rsl_comp for an     |
// |                             |                       | expression: OSL cannot index) |
// | ptlined(a,b,q)              | distance(a,b,q)       | segment distance (checked)    |
// | determinant, transpose      | same                  |                               |
// | m1 / m2                     | m1 / m2               | = m1 * inverse(m2) (checked)  |
// | match(pattern, subject)     | regex_search(subject, pattern) | argument order swapped |
// | rotate(Q, angle, P1, P2)    | rotate(Q, angle, P1, P2) | same                       |
// | reflect, refract, fresnel   | same                  | same formulas (stdosl.h)      |
// | area(P)                     | area(P)               | rsl_area is the same formula  |
// | random()                    | (none)                | see rsl_random_*              |
// | Du, Dv                      | (none)                | rsl_Du / rsl_Dv (lighting file)|
// | transformc("rgb","hsv"|"hsl"|"YIQ"|"XYZ"|"xyY") works in Cycles, but "xyz"  |
// |   is "Unknown color space" and XYZ follows the OCIO working space: use     |
// |   rsl_ctransform instead (fixed Rec.709/D65 primaries, all RSL names).      |
//
// Cycles facts these helpers rely on (checked with bpy 5.0.1, CPU, OSL):
// - getattribute("camera:resolution"|"camera:clip_near"|"camera:clip_far"|
//   "camera:clip") returns 0 (unsupported) in surface shaders. The image height
//   comes from transform("NDC","raster",point(0,1,0)) and the clipping planes
//   from transform("screen","camera",point(0,0,0|1)) instead.
// - Cycles' raster/NDC origin is bottom-left, y up; RenderMan's is top-left,
//   y down: RSL raster y = H - Cycles raster y, RSL NDC y = 1 - Cycles NDC y.
// - Renders smaller than 4 pixels in x or y are crops of a 4-pixel frame
//   (a 4x2 render has Cycles raster y in [2,4], a 1x1 render is one corner
//   pixel of a 4x4 frame): the H used here is Cycles' own (4 in that case).
// - OSL spline() treats an unknown basis name (e.g. RSL's "b-spline") as
//   "linear" without a message; rsl_spline maps the RSL names first.

// @helper rsl_faceforward
// RSL faceforward(N, I, Nref) = sign(-I.Nref) * N. Pass RSL's I (P - eye) and
// RSL's Ng as Nref. Unlike OSL's faceforward (which returns N when I.Nref == 0)
// this returns the zero vector exactly at grazing, as RSL's sign(0) == 0.
vector rsl_faceforward(vector N, vector I, vector Nref)
{
    return sign(-dot(I, Nref)) * N;
}
normal rsl_faceforward(normal N, vector I, vector Nref)
{
    return sign(-dot(I, Nref)) * N;
}

// @helper rsl_specularbrdf
// The seed's specularbrdf: H = normalize(L + V); pow(max(0, N.H), 1/roughness).
// L is used as given (RSL specular() passes normalize(L)).
color rsl_specularbrdf(vector L, vector N, vector V, float roughness)
{
    vector H = normalize(L + V);
    return color(pow(max(0.0, dot(N, H)), 1.0 / roughness));
}

// @helper rsl_setxcomp
// RSL setxcomp(output p, x): p's x component becomes x.
void rsl_setxcomp(output point p, float x) { p[0] = x; }
void rsl_setxcomp(output vector p, float x) { p[0] = x; }
void rsl_setxcomp(output normal p, float x) { p[0] = x; }

// @helper rsl_setycomp
// RSL setycomp(output p, y): p's y component becomes y.
void rsl_setycomp(output point p, float y) { p[1] = y; }
void rsl_setycomp(output vector p, float y) { p[1] = y; }
void rsl_setycomp(output normal p, float y) { p[1] = y; }

// @helper rsl_setzcomp
// RSL setzcomp(output p, z): p's z component becomes z.
void rsl_setzcomp(output point p, float z) { p[2] = z; }
void rsl_setzcomp(output vector p, float z) { p[2] = z; }
void rsl_setzcomp(output normal p, float z) { p[2] = z; }

// @helper rsl_comp
// RSL comp(c, index) for colours (and points/vectors/normals) and
// comp(m, row, column) for matrices. Indices are truncated and clamped.
float rsl_comp(color c, float index) { return c[clamp((int)index, 0, 2)]; }
float rsl_comp(point c, float index) { return c[clamp((int)index, 0, 2)]; }
float rsl_comp(vector c, float index) { return c[clamp((int)index, 0, 2)]; }
float rsl_comp(normal c, float index) { return c[clamp((int)index, 0, 2)]; }
float rsl_comp(matrix m, float row, float column)
{
    return m[clamp((int)row, 0, 3)][clamp((int)column, 0, 3)];
}

// @helper rsl_setcomp
// RSL setcomp(output c, index, value) and setcomp(output m, row, column,
// value). Indices are truncated and clamped.
void rsl_setcomp(output color c, float index, float value) { c[clamp((int)index, 0, 2)] = value; }
void rsl_setcomp(output point c, float index, float value) { c[clamp((int)index, 0, 2)] = value; }
void rsl_setcomp(output vector c, float index, float value) { c[clamp((int)index, 0, 2)] = value; }
void rsl_setcomp(output normal c, float index, float value) { c[clamp((int)index, 0, 2)] = value; }
void rsl_setcomp(output matrix m, float row, float column, float value)
{
    m[clamp((int)row, 0, 3)][clamp((int)column, 0, 3)] = value;
}

// @helper rsl_filterstep
// RSL filterstep with a BOX filter (RISpec's default is catmull-rom; PRMan's
// box result is documented here as the project's choice):
//   filterstep(edge, s1)     = clamp((s1 + w/2 - edge) / w, 0, 1),
//                              w = filterwidth(s1) = sqrt(Dx(s1)^2 + Dy(s1)^2)
//   filterstep(edge, s1, s2) = the step box-filtered over [min, max] of s1, s2
//                            = clamp((max - edge) / (max - min), 0, 1)
// A zero width (no derivatives, or s1 == s2) gives step(edge, s1).
float rsl_filterstep(float edge, float s1)
{
    float w = filterwidth(s1);
    if (w <= 0.0)
        return step(edge, s1);
    return clamp((s1 + 0.5 * w - edge) / w, 0.0, 1.0);
}
float rsl_filterstep(float edge, float s1, float s2)
{
    float lo = min(s1, s2);
    float hi = max(s1, s2);
    float w = hi - lo;
    if (w <= 0.0)
        return step(edge, s1);
    return clamp((hi - edge) / w, 0.0, 1.0);
}

// @helper rsl_filterstep_width requires: rsl_filterstep
// filterstep(..., "width", width): the filter width is multiplied by width.
// 2-value form: w = width * filterwidth(s1). 3-value form: the interval
// [s1, s2] is scaled by width about its centre.
float rsl_filterstep_width(float edge, float s1, float width)
{
    float w = width * filterwidth(s1);
    if (w <= 0.0)
        return step(edge, s1);
    return clamp((s1 + 0.5 * w - edge) / w, 0.0, 1.0);
}
float rsl_filterstep_width(float edge, float s1, float s2, float width)
{
    float mid = 0.5 * (s1 + s2);
    float half = 0.5 * width * (s2 - s1);
    return rsl_filterstep(edge, mid - half, mid + half);
}

// @helper rsl_spline_basis
// RSL basis name -> OSL basis name ("b-spline" -> "bspline"; the rest are the
// same). OSL would silently use "linear" for an unknown name.
string rsl_spline_basis(string basis)
{
    if (basis == "b-spline")
        return "bspline";
    return basis;
}

// @helper rsl_spline requires: rsl_spline_basis
// RSL spline([basis,] value, knots[]) over float, color, point and vector
// knots (at least 4; bezier needs 4+3n, hermite 4+2n). The default basis is
// "catmull-rom". Semantics are OSL's spline(), which uses RenderMan's basis
// matrices and steps (catmull-rom/bspline/linear 1, hermite 2, bezier 3);
// value is clamped to [0,1]. Variadic RSL calls are packed into an array by
// the writer.
float rsl_spline(string basis, float x, float knots[]) { return spline(rsl_spline_basis(basis), x, knots); }
color rsl_spline(string basis, float x, color knots[]) { return spline(rsl_spline_basis(basis), x, knots); }
point rsl_spline(string basis, float x, point knots[]) { return spline(rsl_spline_basis(basis), x, knots); }
vector rsl_spline(string basis, float x, vector knots[]) { return spline(rsl_spline_basis(basis), x, knots); }
float rsl_spline(float x, float knots[]) { return spline("catmull-rom", x, knots); }
color rsl_spline(float x, color knots[]) { return spline("catmull-rom", x, knots); }
point rsl_spline(float x, point knots[]) { return spline("catmull-rom", x, knots); }
vector rsl_spline(float x, vector knots[]) { return spline("catmull-rom", x, knots); }

// @helper rsl_rgb_to_hsv
// rgb -> hsv (hue in [0,1)), the Foley-van Dam formulas OSL's transformc uses.
color rsl_rgb_to_hsv(color c)
{
    float r = c[0], g = c[1], b = c[2];
    float mx = max(r, max(g, b));
    float mn = min(r, min(g, b));
    float delta = mx - mn;
    float h = 0.0;
    float s = (mx != 0.0) ? delta / mx : 0.0;
    if (s > 0.0) {
        if (r >= mx)
            h = (g - b) / delta;
        else if (g >= mx)
            h = 2.0 + (b - r) / delta;
        else
            h = 4.0 + (r - g) / delta;
        h /= 6.0;
        if (h < 0.0)
            h += 1.0;
    }
    return color(h, s, mx);
}

// @helper rsl_hsv_to_rgb
// hsv -> rgb (hue wraps modulo 1). Inverse of rsl_rgb_to_hsv.
color rsl_hsv_to_rgb(color c)
{
    float h = c[0], s = c[1], val = c[2];
    color r = color(val, val, val);  // one exit: OSL's optimizer folds constant input
    if (!(s < 0.0001)) {
        h = 6.0 * (h - floor(h));
        int i = (int)floor(h);
        float f = h - i;
        float p = val * (1.0 - s);
        float q = val * (1.0 - s * f);
        float tt = val * (1.0 - s * (1.0 - f));
        if (i == 0)
            r = color(val, tt, p);
        else if (i == 1)
            r = color(q, val, p);
        else if (i == 2)
            r = color(p, val, tt);
        else if (i == 3)
            r = color(p, q, val);
        else if (i == 4)
            r = color(tt, p, val);
        else
            r = color(val, p, q);
    }
    return r;
}

// @helper rsl_rgb_to_hsl
// rgb -> hsl (hue as in hsv, lightness = (max+min)/2), as OSL's transformc.
color rsl_rgb_to_hsl(color c)
{
    float r = c[0], g = c[1], b = c[2];
    float mx = max(r, max(g, b));
    float mn = min(r, min(g, b));
    float delta = mx - mn;
    float l = 0.5 * (mn + mx);
    float h = 0.0, s = 0.0;
    if (delta > 0.0) {
        s = (l < 0.5) ? delta / (mx + mn) : delta / (2.0 - mx - mn);
        if (r >= mx)
            h = (g - b) / delta;
        else if (g >= mx)
            h = 2.0 + (b - r) / delta;
        else
            h = 4.0 + (r - g) / delta;
        h /= 6.0;
        if (h < 0.0)
            h += 1.0;
    }
    return color(h, s, l);
}

// @helper rsl_hsl_to_rgb requires: rsl_hsv_to_rgb
// hsl -> rgb through hsv, as OSL's transformc does. Inverse of rsl_rgb_to_hsl.
color rsl_hsl_to_rgb(color c)
{
    float h = c[0], s = c[1], l = c[2];
    float mx = (l <= 0.5) ? l * (1.0 + s) : l + s - l * s;
    color r = color(0.0);  // one exit (see rsl_hsv_to_rgb)
    if (!(mx <= 0.0)) {
        float mn = 2.0 * l - mx;
        r = rsl_hsv_to_rgb(color(h, (mx - mn) / mx, mx));
    }
    return r;
}

// @helper rsl_rgb_to_yiq
// rgb -> NTSC YIQ (the matrix OSL's transformc uses).
color rsl_rgb_to_yiq(color c)
{
    return color(0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2],
                 0.596 * c[0] - 0.275 * c[1] - 0.321 * c[2],
                 0.212 * c[0] - 0.523 * c[1] + 0.311 * c[2]);
}

// @helper rsl_yiq_to_rgb
// YIQ -> rgb: the inverse of rsl_rgb_to_yiq's matrix to 7 digits (a round
// trip is exact to float precision; OSL's 4-digit inverse differs by ~1e-4).
color rsl_yiq_to_rgb(color c)
{
    return color(c[0] + 0.9556881 * c[1] + 0.6198581 * c[2],
                 c[0] - 0.2715818 * c[1] - 0.6468738 * c[2],
                 c[0] - 1.1081773 * c[1] + 1.7050646 * c[2]);
}

// @helper rsl_rgb_to_xyz
// linear rgb -> CIE XYZ with Rec.709 primaries and D65 white (the sRGB
// matrix). Fixed here, not taken from Cycles' OCIO working space.
color rsl_rgb_to_xyz(color c)
{
    return color(0.4123908 * c[0] + 0.3575843 * c[1] + 0.1804808 * c[2],
                 0.2126390 * c[0] + 0.7151687 * c[1] + 0.0721923 * c[2],
                 0.0193308 * c[0] + 0.1191948 * c[1] + 0.9505322 * c[2]);
}

// @helper rsl_xyz_to_rgb
// CIE XYZ -> linear rgb (Rec.709/D65), the inverse of rsl_rgb_to_xyz.
color rsl_xyz_to_rgb(color c)
{
    return color( 3.2409699 * c[0] - 1.5373832 * c[1] - 0.4986108 * c[2],
                 -0.9692436 * c[0] + 1.8759675 * c[1] + 0.0415551 * c[2],
                  0.0556301 * c[0] - 0.2039770 * c[1] + 1.0569715 * c[2]);
}

// @helper rsl_xyz_to_xyY
// XYZ -> xyY (x = X/(X+Y+Z), y = Y/(X+Y+Z), Y); black gives (0, 0, 0).
color rsl_xyz_to_xyY(color c)
{
    float n = c[0] + c[1] + c[2];
    float ninv = (n >= 1.0e-6) ? 1.0 / n : 0.0;
    return color(c[0] * ninv, c[1] * ninv, c[1]);
}

// @helper rsl_xyY_to_xyz
// xyY -> XYZ (X = xY/y, Z = (1-x-y)Y/y); y == 0 gives (0, 0, 0).
color rsl_xyY_to_xyz(color c)
{
    float x = c[0], y = c[1], Y = c[2];
    color r = color(0.0);  // one exit (see rsl_hsv_to_rgb)
    if (y != 0.0)
        r = color(x * Y / y, Y, (1.0 - x - y) * Y / y);
    return r;
}

// @helper rsl_color_to_rgb requires: rsl_hsv_to_rgb rsl_hsl_to_rgb rsl_yiq_to_rgb rsl_xyz_to_rgb rsl_xyY_to_xyz
// Colour in the named RSL colour space -> rgb. Names: "rgb", "hsv", "hsl",
// "YIQ", "xyz" == "XYZ" (CIE XYZ), "xyY"; upper/lower-case variants of rgb,
// hsv, hsl and YIQ are accepted too. An unknown name returns c unchanged
// (the front end rejects unknown literal names).
color rsl_color_to_rgb(string space, color c)
{
    color r = c;  // one exit, so that OSL's optimizer folds a constant space name
    if (space == "hsv" || space == "HSV")
        r = rsl_hsv_to_rgb(c);
    else if (space == "hsl" || space == "HSL")
        r = rsl_hsl_to_rgb(c);
    else if (space == "YIQ" || space == "yiq")
        r = rsl_yiq_to_rgb(c);
    else if (space == "xyz" || space == "XYZ")
        r = rsl_xyz_to_rgb(c);
    else if (space == "xyY")
        r = rsl_xyz_to_rgb(rsl_xyY_to_xyz(c));
    return r;
}

// @helper rsl_color_from_rgb requires: rsl_rgb_to_hsv rsl_rgb_to_hsl rsl_rgb_to_yiq rsl_rgb_to_xyz rsl_xyz_to_xyY
// rgb -> colour in the named RSL colour space (names as rsl_color_to_rgb).
color rsl_color_from_rgb(string space, color c)
{
    color r = c;  // one exit, so that OSL's optimizer folds a constant space name
    if (space == "hsv" || space == "HSV")
        r = rsl_rgb_to_hsv(c);
    else if (space == "hsl" || space == "HSL")
        r = rsl_rgb_to_hsl(c);
    else if (space == "YIQ" || space == "yiq")
        r = rsl_rgb_to_yiq(c);
    else if (space == "xyz" || space == "XYZ")
        r = rsl_rgb_to_xyz(c);
    else if (space == "xyY")
        r = rsl_xyz_to_xyY(rsl_rgb_to_xyz(c));
    return r;
}

// @helper rsl_ctransform requires: rsl_color_to_rgb rsl_color_from_rgb
// RSL ctransform([fromspace,] tospace, c): fromspace defaults to "rgb".
color rsl_ctransform(string fromspace, string tospace, color c)
{
    color r = c;  // one exit, so that OSL's optimizer folds constant space names
    if (fromspace != tospace)
        r = rsl_color_from_rgb(tospace, rsl_color_to_rgb(fromspace, c));
    return r;
}
color rsl_ctransform(string tospace, color c)
{
    return rsl_color_from_rgb(tospace, c);
}

// @helper rsl_calculatenormal
// RSL calculatenormal(p), NORMALIZED (RSL returns Du(p)^Dv(p) unnormalized;
// Cycles has no u/v derivatives, and the screen-space cross product has a
// meaningless length). The orientation follows Nref (pass RSL's Ng), so an
// undisplaced p gives the surface's own normal, as in RenderMan; with no
// derivatives the result is normalize(Nref). The 1-argument form uses RSL's
// Ng from Cycles' globals: backfacing() ? -Ng : Ng.
normal rsl_calculatenormal(point p, vector Nref)
{
    vector n = cross(Dx(p), Dy(p));
    float len = length(n);
    if (len <= 0.0)
        return normal(normalize(Nref));
    n /= len;
    return normal(dot(n, Nref) < 0.0 ? -n : n);
}
normal rsl_calculatenormal(point p)
{
    vector ng = backfacing() ? -Ng : Ng;
    return rsl_calculatenormal(p, ng);
}

// @helper rsl_area
// RSL area(p) ~ length(Dx(p) x Dy(p)): the footprint of one shading sample
// (about 0.92 pixel area in Cycles, not a micropolygon). Same as OSL area().
float rsl_area(point p)
{
    return length(cross(Dx(p), Dy(p)));
}

// @helper rsl_Deriv
// RSL Deriv(num, den) = d num / d den. Cycles has no Du/Dv, so this is the
// least-squares chain rule over the two screen differentials:
//   (Dx(num) Dx(den) + Dy(num) Dy(den)) / (Dx(den)^2 + Dy(den)^2)
// which equals Dx(num)/Dx(den) when Dy(den) == 0, is exact whenever num is a
// function of den, and does not depend on the (diagonal) direction of
// Cycles' Dx/Dy. 0 where den has no derivative.
float rsl_Deriv(float num, float den)
{
    float dx = Dx(den), dy = Dy(den);
    float dd = dx * dx + dy * dy;
    if (dd <= 0.0)
        return 0.0;
    return (Dx(num) * dx + Dy(num) * dy) / dd;
}
color rsl_Deriv(color num, float den)
{
    float dx = Dx(den), dy = Dy(den);
    float dd = dx * dx + dy * dy;
    if (dd <= 0.0)
        return color(0.0);
    return (Dx(num) * dx + Dy(num) * dy) / dd;
}
point rsl_Deriv(point num, float den)
{
    float dx = Dx(den), dy = Dy(den);
    float dd = dx * dx + dy * dy;
    if (dd <= 0.0)
        return point(0.0);
    return point((Dx(num) * dx + Dy(num) * dy) / dd);
}
vector rsl_Deriv(vector num, float den)
{
    float dx = Dx(den), dy = Dy(den);
    float dd = dx * dx + dy * dy;
    if (dd <= 0.0)
        return vector(0.0);
    return (Dx(num) * dx + Dy(num) * dy) / dd;
}

// @helper rsl_translate
// RSL translate(m, t) (RISpec 3.2 section 15.4): m followed by a translation by t.
// Row vectors, as RSL and OSL both use (p' = p * M): the translation matrix times m.
matrix rsl_translate(matrix m, vector t)
{
    return matrix(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, t[0], t[1], t[2], 1) * m;
}

// @helper rsl_scale
// RSL scale(m, s): m followed by a scale by s's components (the scale matrix times m).
matrix rsl_scale(matrix m, point s)
{
    return matrix(s[0], 0, 0, 0, 0, s[1], 0, 0, 0, 0, s[2], 0, 0, 0, 0, 1) * m;
}

// @helper rsl_rotate_matrix
// RSL rotate(m, angle, axis): m followed by a rotation of angle radians about axis
// (through the origin), the rotation of stdosl.h's rotate(): the rotation times m.
// A zero axis gives NaN, as normalize(0) does there: callers avoid it.
matrix rsl_rotate_matrix(matrix m, float angle, vector axis)
{
    vector a = normalize(axis);
    float x = a[0], y = a[1], z = a[2];
    float c = cos(angle), s = sin(angle), c1 = 1.0 - c;
    matrix r = matrix(x * x + (1 - x * x) * c, x * y * c1 + z * s, x * z * c1 - y * s, 0,
                      x * y * c1 - z * s, y * y + (1 - y * y) * c, y * z * c1 + x * s, 0,
                      x * z * c1 + y * s, y * z * c1 - x * s, z * z + (1 - z * z) * c, 0,
                      0, 0, 0, 1);
    return r * m;
}

// @helper rsl_depth
// RSL depth(p): camera-space z of p (p in "current" = "common" space) mapped
// to [0,1] between the near and far clipping planes: (z - near)/(far - near).
// Cycles (5.0) does not answer getattribute("camera:clip_near"/"clip_far"),
// so the planes come from the screen projection: screen z 0 / 1 are camera z
// near / far for Cycles' perspective and orthographic cameras (measured:
// near 0.1 exact, far 99.9977 for clip 0.1..100, so depth is good to ~2e-5).
// The attributes are still tried first, for renderers that provide them.
float rsl_depth(point p)
{
    point pc = transform("common", "camera", p);
    float cn = 0.0, cf = 1.0;
    if (!(getattribute("camera:clip_near", cn) && getattribute("camera:clip_far", cf))) {
        point pn = transform("screen", "camera", point(0, 0, 0));
        point pf = transform("screen", "camera", point(0, 0, 1));
        cn = pn[2];
        cf = pf[2];
    }
    return (pc[2] - cn) / (cf - cn);
}

// @helper rsl_random_float
// RSL float random(): uniform in [0,1). OSL has no random(), so this is
// hashnoise(p, seq) after seq += 1: DETERMINISTIC for a given point and call
// sequence (same picture every render), different for each call through the
// counter. The writer declares one `float rsl_rand_seq = 0;` per shader and
// passes it (and P, or a fixed point for uniform random()) to every call.
float rsl_random_float(point p, output float seq)
{
    seq += 1.0;
    float r = hashnoise(p, seq);
    return r;
}

// @helper rsl_random_color
// RSL color random(): three independent [0,1) values; see rsl_random_float.
color rsl_random_color(point p, output float seq)
{
    seq += 1.0;
    color r = hashnoise(p, seq);
    return r;
}

// @helper rsl_random_point
// RSL point random(): three independent [0,1) values; see rsl_random_float.
point rsl_random_point(point p, output float seq)
{
    seq += 1.0;
    point r = hashnoise(p, seq);
    return r;
}

// @helper rsl_space_shader
// The OSL space that stands for RSL "shader" space: the object's space (in
// Cycles "shader" and "object" are the same matrix).
string rsl_space_shader()
{
    return "object";
}

// @helper rsl_space requires: rsl_space_shader
// RSL space name -> OSL space name: "current" -> "common", "shader" ->
// rsl_space_shader(); "object", "world", "camera", "screen", "raster", "NDC"
// and named coordinate systems pass through (raster/NDC still need the y flip
// that rsl_transform_* and rsl_space_matrix apply). Keep the early returns:
// they keep "current" non-constant for OSL's optimiser, which folds a
// matrix(from, to) of constant names by asking Cycles for the matrix without
// shading globals, and Cycles crashes there for "camera" (docs/cycles.md).
string rsl_space(string name)
{
    if (name == "current")
        return "common";
    if (name == "shader")
        return rsl_space_shader();
    if (name == "eye")  // PRMan's and BMRT's name for camera space
        return "camera";
    return name;
}

// @helper rsl_raster_height
// Height in pixels of Cycles' raster space (the image height; 4 for renders
// under 4 pixels high). From transform("NDC", "raster"), because Cycles does
// not answer getattribute("camera:resolution").
float rsl_raster_height()
{
    point h = transform("NDC", "raster", point(0, 1, 0));
    return h[1];
}

// @helper rsl_transform_point requires: rsl_space rsl_raster_height
// RSL transform([fromspace,] tospace, p) for points, with RenderMan's raster
// and NDC conventions (origin top-left, y down): RSL raster y = H - Cycles
// raster y, RSL NDC y = 1 - Cycles NDC y. fromspace defaults to "current".
point rsl_transform_point(string fromspace, string tospace, point p)
{
    string src = rsl_space(fromspace);
    string dst = rsl_space(tospace);
    point q = p;
    if (src == "raster")
        q[1] = rsl_raster_height() - q[1];
    else if (src == "NDC")
        q[1] = 1.0 - q[1];
    q = transform(src, dst, q);
    if (dst == "raster")
        q[1] = rsl_raster_height() - q[1];
    else if (dst == "NDC")
        q[1] = 1.0 - q[1];
    return q;
}
point rsl_transform_point(string tospace, point p)
{
    return rsl_transform_point("common", tospace, p);
}

// @helper rsl_transform_vector requires: rsl_space
// RSL vtransform([fromspace,] tospace, v): like rsl_transform_point, but a
// vector only changes the sign of its y component in raster/NDC space.
// (Vectors into projective spaces are linear approximations, as in OSL.)
vector rsl_transform_vector(string fromspace, string tospace, vector v_in)
{
    string src = rsl_space(fromspace);
    string dst = rsl_space(tospace);
    vector q = v_in;
    if (src == "raster" || src == "NDC")
        q[1] = -q[1];
    q = transform(src, dst, q);
    if (dst == "raster" || dst == "NDC")
        q[1] = -q[1];
    return q;
}
vector rsl_transform_vector(string tospace, vector v_in)
{
    return rsl_transform_vector("common", tospace, v_in);
}

// @helper rsl_transform_normal requires: rsl_space
// RSL ntransform([fromspace,] tospace, n): normals transform by the inverse
// transpose; the y flip is its own inverse transpose, so y changes sign in
// raster/NDC space as for vectors.
normal rsl_transform_normal(string fromspace, string tospace, normal n)
{
    string src = rsl_space(fromspace);
    string dst = rsl_space(tospace);
    normal q = n;
    if (src == "raster" || src == "NDC")
        q[1] = -q[1];
    q = transform(src, dst, q);
    if (dst == "raster" || dst == "NDC")
        q[1] = -q[1];
    return q;
}
normal rsl_transform_normal(string tospace, normal n)
{
    return rsl_transform_normal("common", tospace, n);
}

// @helper rsl_space_matrix requires: rsl_space rsl_raster_height
// The matrix taking points from RSL space fromspace to RSL space tospace
// (OSL row-vector convention: transform(M, p) == p * M), including the
// raster/NDC y flips: F_from * matrix(from, to) * F_to, where F (its own
// inverse) maps y to H - y (raster) or 1 - y (NDC). For RSL's
// `matrix "space" (...)` and transform(string, matrix, p) forms.
matrix rsl_space_matrix(string fromspace, string tospace)
{
    string src = rsl_space(fromspace);
    string dst = rsl_space(tospace);
    matrix m = matrix(src, dst);
    if (src == "raster")
        m = matrix(1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, rsl_raster_height(), 0, 1) * m;
    else if (src == "NDC")
        m = matrix(1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1) * m;
    if (dst == "raster")
        m = m * matrix(1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, rsl_raster_height(), 0, 1);
    else if (dst == "NDC")
        m = m * matrix(1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1);
    return m;
}
