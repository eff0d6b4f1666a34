/* The magnified checker with RSL's filter options: blur (OSL's), filter and samples
 * (ignored: OpenImageIO filters its own way). */
surface tex_blur(float amount = 0.05)
{
    float ss = 0.25 + 0.5 * s, tt = 0.25 + 0.5 * t;
    Ci = color texture("../textures/checker.tx", ss, tt, "blur", amount, "filter", "gaussian",
                       "samples", 4);
    Oi = 1;
}
