/* The asymmetric checker (tests/textures) magnified on the plane: the explicit (s, t)
 * form, a colour lookup and a float lookup of channel 2, the texture named relative to
 * this file. */
surface tex_checker()
{
    float ss = 0.25 + 0.5 * s, tt = 0.25 + 0.5 * t;
    color c = color texture("../textures/checker.tx", ss, tt);
    Ci = color(comp(c, 0), comp(c, 1), float texture("../textures/checker.tx"[2], ss, tt));
    Oi = 1;
}
