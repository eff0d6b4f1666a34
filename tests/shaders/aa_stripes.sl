/*
 * Antialiased stripes in the style of the RenderMan Companion and "Advanced RenderMan":
 * a pulse in s box-filtered over the pixel's footprint, the footprint measured with
 * filterwidth(x) = abs(Du(x) * du) + abs(Dv(x) * dv), and bands in t filtered with the
 * two-value filterstep (RISpec 3.2, section 15.1: the filter width comes from the
 * derivative of its argument).
 */
#define filterwidth(x) (abs(Du(x) * du) + abs(Dv(x) * dv))

surface aa_stripes(float frequency = 12; color stripecolor = color(0.9, 0.2, 0.1);
                   color basecolor = color(0.1, 0.3, 0.8))
{
    float ss = mod(s * frequency, 1);
    float fw = filterwidth(s * frequency);
    float inside = filterstep(0.25, ss, ss + fw) - filterstep(0.75, ss - fw, ss);
    float band = filterstep(0.5, mod(t * frequency, 1));
    Oi = Os;
    Ci = Oi * mix(basecolor * (0.5 + 0.5 * band), stripecolor, inside);
}
