/*
 * A co-shader (RSL 2.0 class without a shader-type method): stripes along s.
 * begin() computes the member `phase` once per shading point; the public
 * method tint() blends a colour toward `ink` by it. Written for
 * tests/test_coshaders.py from the RenderMan Interface Specification's
 * shader-object and co-shader descriptions (PRMan 13.5's RSL 2.0).
 */
class stripes(float freq = 4; color ink = color(0.1, 0.2, 0.8))
{
    varying float phase = 0;

    public void begin()
    {
        phase = 0.5 + 0.5 * sin(2 * PI * freq * s);
    }

    public color tint(color base)
    {
        return mix(base, ink, phase);
    }
}
