/* A noise volume: smoke whose density is a noise field, marched along the eye ray in
 * the manner of the classic RenderMan smoke shaders (midpoint steps of `stepsize`, the
 * optical depth summed, the light attenuated by exp(-depth) while the smoke's colour
 * scatters in). density() is the smoke's extinction at a point: physical mode hands
 * it to a Cycles volume (rsl_bridge/ir/fogmap.py). Written for
 * tests/test_volume_physical.py. */
volume smoke(float density = 0.35; float freq = 1.5; float stepsize = 0.05;
             color smokecolor = color (0.55, 0.6, 0.7))
{
    float extinction(point p)
    {
        extern float density, freq;
        return density * (0.2 + 1.6 * smoothstep(0.35, 0.65, noise(p * freq)));
    }
    float dist = length(I);
    vector dir = I / dist;
    point eye = P - I;
    float tau = 0;
    float x = 0.5 * stepsize;
    while (x < dist) {
        tau += extinction(eye + x * dir) * min(stepsize, dist - (x - 0.5 * stepsize));
        x += stepsize;
    }
    float d = 1 - exp(-tau);
    Ci = mix(Ci, smokecolor, d);
    Oi = mix(Oi, color (1, 1, 1), d);
}
