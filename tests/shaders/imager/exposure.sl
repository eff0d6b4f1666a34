/* exposure: RiExposure's gain and gamma as an imager, Ci = (Ci * gain) ^ (1 / gamma)
 * per component (RISpec 3.2 section 4.1.4, "Exposure"). */
imager exposure(float gain = 2; float gamma = 2.2)
{
    color c = Ci * gain;
    float i;
    for (i = 0; i < 3; i += 1)
        setcomp(c, i, pow(max(comp(c, i), 0), 1 / gamma));
    Ci = c;
}
