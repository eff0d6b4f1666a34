/* A light that asks the surface it lights for its "lighttint" parameter
 * (surface() message passing, RISpec 3.2 15.8), and a matte surface that has one. */
light tinted(float intensity = 40; point from = point (-3, -4, 5))
{
    color tint = 1;
    float scale = 1;
    surface("lighttint", tint);
    if (surface("lightscale", scale) == 0)
        scale = 0.5;
    illuminate(from)
        Cl = intensity * scale * tint / (L . L);
}
