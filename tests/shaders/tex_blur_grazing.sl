/* The periodic checker 4 x 4 times over the oblique plane (the displace scene) with
 * RSL's blur: OpenImageIO adds the blur to the filter footprint that the derivatives of
 * s and t give, on both sides (Cycles' OSL and the reference's TextureSystem). */
surface tex_blur_grazing(float amount = 0.05; float repeats = 4)
{
    Ci = color texture("../textures/checker_periodic.tx", repeats * s, repeats * t,
                       "blur", amount);
    Oi = 1;
}
