// The standard light sources of the RenderMan Interface Specification 3.2 (appendix A),
// as RSL. A light rig entry naming one of these uses this definition; the OSL writer and
// the reference evaluator both run it per light. Rig values are given in world space,
// and a light's own "shader" space is world space.

light ambientlight(float intensity = 1; color lightcolor = 1)
{
    Cl = intensity * lightcolor;
}

light pointlight(float intensity = 1; color lightcolor = 1;
                 point from = point "shader" (0, 0, 0))
{
    illuminate(from)
        Cl = intensity * lightcolor / (L . L);
}

light distantlight(float intensity = 1; color lightcolor = 1;
                   point from = point "shader" (0, 0, 0);
                   point to = point "shader" (0, 0, 1))
{
    solar(to - from, 0)
        Cl = intensity * lightcolor;
}

light spotlight(float intensity = 1; color lightcolor = 1;
                point from = point "shader" (0, 0, 0);
                point to = point "shader" (0, 0, 1);
                float coneangle = radians(30);
                float conedeltaangle = radians(5);
                float beamdistribution = 2)
{
    uniform vector A = (to - from) / length(to - from);
    illuminate(from, A, coneangle) {
        float cosangle = (L . A) / length(L);
        float atten = pow(cosangle, beamdistribution) / (L . L);
        atten *= smoothstep(cos(coneangle), cos(coneangle - conedeltaangle), cosangle);
        Cl = atten * intensity * lightcolor;
    }
}

light shadowspot(float intensity = 1; color lightcolor = 1;
                 point from = point "shader" (0, 0, 0);
                 point to = point "shader" (0, 0, 1);
                 float coneangle = radians(30);
                 float conedeltaangle = radians(5);
                 float beamdistribution = 2;
                 string shadowname = "")
{
    // Shadow maps do not exist in Cycles: the rig's `shadows = true` traces shadow rays
    // instead (exact mode) and Cycles shadows the light itself (physical mode).
    uniform vector A = (to - from) / length(to - from);
    illuminate(from, A, coneangle) {
        float cosangle = (L . A) / length(L);
        float atten = pow(cosangle, beamdistribution) / (L . L);
        atten *= smoothstep(cos(coneangle), cos(coneangle - conedeltaangle), cosangle);
        Cl = atten * intensity * lightcolor;
    }
}

// A rectangular area light (Blender's AREA light, shape SQUARE or RECTANGLE): one-sided,
// emitting toward `to` with a cosine (Lambertian) lobe, `width` along `xaxis` and
// `height` across it. Exact mode samples it at nu x nv stratified points (the cell
// centres of a grid, nu = ceil(sqrt(samples)), nv = ceil(samples / nu)): the light
// loop runs this shader once per point with `__sample` = 0 .. nu nv - 1 (docs/design.md,
// "Area lights"). Each point carries 1 / (nu nv) of the light; `intensity` is the
// Blender power / (4 pi^2), as for a point light (docs/cycles.md, "Light units").
light arealight(float intensity = 1; color lightcolor = 1;
                point from = point "shader" (0, 0, 0);
                point to = point "shader" (0, 0, -1);
                point xaxis = point "shader" (1, 0, 0);
                float width = 1; float height = 1;
                float samples = 16;
                float __sample = 0)
{
    uniform vector n = normalize(to - from);
    uniform vector x = vector xaxis - (vector xaxis . n) * n;
    uniform vector ex = x / length(x);
    uniform vector ey = n ^ ex;
    uniform float k = max(samples, 1);
    uniform float nu = ceil(sqrt(k));
    uniform float nv = ceil(k / nu);
    uniform float i = mod(__sample, nu);
    uniform float j = floor(__sample / nu);
    point p = from + ((i + 0.5) / nu - 0.5) * width * ex + ((j + 0.5) / nv - 0.5) * height * ey;
    illuminate(p, n, PI / 2) {
        float cosl = (L . n) / length(L);
        Cl = intensity * lightcolor * cosl / ((L . L) * nu * nv);
    }
}
