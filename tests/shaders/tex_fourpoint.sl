/* The 4-point form over a footprint of `texels` texels of the 64 x 64 checker (corners in
 * RenderMan's order), and a float lookup of channel 1 by the same corners. */
surface tex_fourpoint(float texels = 3)
{
    float ss = 0.1 + 0.8 * s, tt = 0.1 + 0.8 * t, d = texels / 64;
    color c = color texture("../textures/checker.tx", ss, tt, ss + d, tt, ss, tt + d,
                            ss + d, tt + d);
    Ci = color(comp(c, 0), float texture("../textures/checker.tx"[1], ss, tt, ss + d, tt,
                                         ss, tt + d, ss + d, tt + d), comp(c, 2));
    Oi = 1;
}
