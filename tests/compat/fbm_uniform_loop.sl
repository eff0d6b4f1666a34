// Case 1 (W3004) as the fractal-sum helpers of noise headers write it: a uniform loop
// counter and amplitude under a varying loop condition.
#define snoise(p) (2 * (float noise(p)) - 1)
float fBm(point p; uniform float octaves, lacunarity, gain)
{
    uniform float i;
    uniform float amp = 1;
    varying point pp = p;
    varying float sum = 0, fw = 0.05 + 0.2 * xcomp(p);
    for (i = 0; i < octaves && fw < 1; i += 1) {  // expect: W3004
        sum += amp * snoise(pp);
        amp *= gain;  // expect: W3004
        pp *= lacunarity;
        fw *= lacunarity;
    }
    return sum;
}
surface fbm_uniform_loop(float octaves = 6)
{
    Ci = color(0.5 + 0.5 * fBm(P * 4, octaves, 2, 0.5));
}
