// rsl_prelude_trace.osl.h -- OSL helpers of RSL's ray-tracing built-ins
// (osl/tracecalls.py): trace(), transmission(), indirectdiffuse(), rayinfo() and the
// gather statement. Same format as rsl_prelude.osl.h (see its header): one block per
// helper, emitted on demand.
//
// What a hit gives (docs/design.md, "Ray tracing"): Cycles' OSL trace() tests a ray
// against the scene and getmessage("trace", ...) then reads the hit's geometry
// ("hitdist", "P", "N", ...) and its object's attributes; it does NOT run the shader of
// the surface that was hit. So "the colour seen along a ray" is defined here as the hit
// object's colour (its RSL Cs, OSL "object:color"), 0 when the ray hits nothing.

// @helper rsl_trace_eps
// The self-intersection distance of a ray that leaves p (as rsl_unshadowed's).
float rsl_trace_eps(point p)
{
    return 1e-4 * (1 + length(p));
}

// @helper rsl_hit_color requires: rsl_trace_eps
// Trace from p along dir (maxdist 0: unbounded) and return the hit object's colour
// (its Cs), color(0) when nothing is hit. The trace's messages stay readable after it.
color rsl_hit_color(point p, vector dir, float maxdist)
{
    float eps = rsl_trace_eps(p);
    int hit = maxdist > 0 ? trace(p, normalize(dir), "mindist", eps, "maxdist", maxdist)
                          : trace(p, normalize(dir), "mindist", eps);
    color c = color(0);
    if (hit) {
        c = color(1);
        getmessage("trace", "object:color", c);
    }
    return c;
}

// @helper rsl_transmission requires: rsl_trace_eps
// PRMan's transmission(Psrc, Pdst): color(1) when nothing lies between the two points
// (the ray stops eps short of Pdst), else color(0). Opacity of what is hit is not read
// (Cycles' trace() does not run its shader): an occluder is opaque.
color rsl_transmission(point src, point dst)
{
    vector d = dst - src;
    float len = length(d);
    float eps = rsl_trace_eps(src);
    if (len <= 2 * eps) return color(1);
    return trace(src, d / len, "mindist", eps, "maxdist", len - eps) ? color(0) : color(1);
}

// @helper rsl_visibility requires: rsl_transmission
// Pixie's visibility(P1, P2): 1 when nothing lies between the two points, else 0.
float rsl_visibility(point a, point b)
{
    color c = rsl_transmission(a, b);
    return c[0];
}

// @helper rsl_indirectdiffuse requires: rsl_hit_color rsl_hemisphere_dir
// PRMan's indirectdiffuse(P, N, samples): the mean over the k x k cosine-weighted
// hemisphere rays round N (k = ceil(sqrt(samples)), the grid of rsl_occlusion) of what
// each ray sees: the hit object's colour (rsl_hit_color), 0 for a ray that escapes.
// The hit is not lit (its shader does not run), so this is the "one bounce of a
// constant shader" estimate; the reference evaluator computes the same rays.
color rsl_indirectdiffuse(point p, normal n, float samples, float maxdist)
{
    int k = max(1, (int)ceil(sqrt(samples)));
    color sum = color(0);
    for (int i = 0; i < k; i++)
        for (int j = 0; j < k; j++)
            sum += rsl_hit_color(p, rsl_hemisphere_dir(n, (i + 0.5) / k, (j + 0.5) / k),
                                 maxdist);
    return sum / (float)(k * k);
}

// @helper rsl_cone_dir
// Direction (i + 0.5, j + 0.5) / k of the k x k grid over the cone of half-angle
// `angle` round `axis`, uniform in solid angle: cos(theta) = 1 - u1 (1 - cos(angle)),
// phi = 2 pi u2, in the frame of rsl_hemisphere_dir.
vector rsl_cone_dir(vector axis, float angle, int k, int i, int j)
{
    vector nn = normalize(axis);
    vector a = abs(nn[0]) > 0.9 ? vector(0, 1, 0) : vector(1, 0, 0);
    vector T = normalize(cross(nn, a));
    vector B = cross(nn, T);
    float u1 = (i + 0.5) / k, u2 = (j + 0.5) / k;
    float ca = cos(clamp(angle, 0.0, M_PI));
    float ct = 1 - u1 * (1 - ca);
    float st = sqrt(max(0.0, 1 - ct * ct)), phi = 2 * M_PI * u2;
    return st * cos(phi) * T + st * sin(phi) * B + ct * nn;
}

// @helper rsl_gather_trace requires: rsl_trace_eps
// One ray of a gather loop: 1 on a hit (its messages are then read by the loop's
// output variables), 0 when it escapes.
int rsl_gather_trace(point p, vector dir, float maxdist)
{
    float eps = rsl_trace_eps(p);
    return maxdist > 0 ? trace(p, dir, "mindist", eps, "maxdist", maxdist)
                       : trace(p, dir, "mindist", eps);
}

// @helper rsl_rayinfo_depth
// rayinfo("depth"): the number of bounces of the ray being shaded (0 for a camera ray).
float rsl_rayinfo_depth()
{
    int d = 0;
    getattribute("path:ray_depth", d);
    return d;
}

// @helper rsl_rayinfo_type
// rayinfo("type"): "camera", "light" (shadow), "specular", "diffuse" or
// "transmission", by OSL's raytype() of the ray being shaded.
string rsl_rayinfo_type()
{
    if (raytype("camera")) return "camera";
    if (raytype("shadow")) return "light";
    if (raytype("glossy") || raytype("reflection")) return "specular";
    if (raytype("refraction")) return "transmission";
    return "diffuse";
}

// @helper rsl_rayinfo_set
// rayinfo(name, v) as an expression: v = x, and 1 (the query was answered).
float rsl_rayinfo_set(output float v, float x)
{
    v = x;
    return 1;
}
float rsl_rayinfo_set(output string v, string x)
{
    v = x;
    return 1;
}
