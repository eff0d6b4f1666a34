/* A spot with a cookie (a slide in front of the lamp, as uberlight's "slide"): the
 * beam's slopes across and along the frame index a texture, here the test checker,
 * with a smooth cone edge and inverse-square falloff. Written for tests/test_lamps.py. */
light cookiespot(float intensity = 10; color lightcolor = 1;
                 point from = point (0.8, -0.5, 3); point to = point (0, 0, 0);
                 float coneangle = 0.45; float edge = 0.1;
                 string slide = "../../textures/checker.png"; float slidesize = 0.8)
{
    vector axis = normalize(to - from);
    vector xdir = normalize(axis ^ vector (0, 0, 1));
    vector ydir = xdir ^ axis;
    illuminate(from, axis, coneangle) {
        float z = L . axis;
        float cosang = z / length(L);
        float cone = smoothstep(cos(coneangle), cos(coneangle - edge), cosang);
        float ss = 0.5 + (L . xdir) / (z * slidesize);
        float tt = 0.5 + (L . ydir) / (z * slidesize);
        color slidecolor = color texture(slide, ss, tt);
        Cl = intensity * lightcolor * slidecolor * cone / (L . L);
    }
}
