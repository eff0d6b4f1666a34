/*
 * A second co-shader with the same method as stripes.sl: rings round the
 * (s, t) centre. construct() sets a member that begin() reads.
 */
class rings(float freq = 6; color ink = color(0.8, 0.1, 0.1))
{
    uniform float scale = 1;
    varying float phase = 0;

    public void construct()
    {
        scale = 2 * PI * freq;
    }

    public void begin()
    {
        float r = sqrt((s - 0.5) * (s - 0.5) + (t - 0.5) * (t - 0.5));
        phase = 0.5 + 0.5 * cos(scale * r);
    }

    public color tint(color base)
    {
        return mix(base, ink, phase);
    }
}
