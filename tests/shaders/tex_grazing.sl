/* The periodic checker, 8 x 8 times over the oblique plane (the displace scene): far away and at a grazing
 * angle many texels fall into one pixel. width 1 is RenderMan's default filter width;
 * width 0 asks for a point lookup (aliased). */
surface tex_grazing(float width = 1)
{
    Ci = color texture("../textures/checker_periodic.tx", 8 * s, 8 * t, "width", width);
    Oi = 1;
}
