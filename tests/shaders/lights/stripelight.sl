// A user-written sampled light (docs/design.md, "Area lights"): a line light from `from`
// to `to`. The light loop runs it at nu * nv points, nu = ceil(sqrt(samples)),
// nv = ceil(samples / nu) (the arealight's grid), setting `__sample` = 0, 1, ...; here
// the points are spaced evenly along the line.
light stripelight(float intensity = 1; color lightcolor = 1;
                  point from = point "shader" (-1, 0, 1);
                  point to = point "shader" (1, 0, 1);
                  float samples = 9; float __sample = 0)
{
    uniform float nu = ceil(sqrt(max(samples, 1)));
    uniform float k = nu * ceil(max(samples, 1) / nu);
    point p = from + (to - from) * ((__sample + 0.5) / k);
    illuminate(p)
        Cl = intensity * lightcolor / ((L . L) * k);
}
