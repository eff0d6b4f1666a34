/* The smooth four-channel gradient at the implicit (s, t), with channel 3 (alpha). */
surface tex_gradient()
{
    Ci = color texture("../textures/gradient.exr") * float texture("../textures/gradient.exr"[3]);
    Oi = 1;
}
