/* An uberlight-style spot (after Barzel's "Lighting Controls for Computer Cinematography",
 * the shaping uberlight shaders implement): a cone with a smooth edge, barn doors that
 * cut the beam to a rectangle in the light's own space, a distance falloff with a
 * near cut-on, and a colour. Written for these tests. */
light barnlight(float intensity = 6; color lightcolor = color (1, 0.9, 0.8);
                point from = point (0, -3, 4); point to = point (0, 0, 0);
                float coneangle = 0.22; float edge = 0.06;
                float barnleft = -0.12; float barnright = 0.08; float barnsoft = 0.02;
                float cuton = 1; float cutonsoft = 0.5)
{
    vector axis = normalize(to - from);
    /* the light's frame: x across the beam, y the other way, z along it */
    vector up = vector (0, 0, 1);
    vector xdir = normalize(axis ^ up);
    vector ydir = xdir ^ axis;
    illuminate(from, axis, coneangle) {
        float dist = length(L);
        float z = L . axis;
        float x = (L . xdir) / z, y = (L . ydir) / z;  /* slopes: a rectangle in the beam */
        float cosang = z / dist;
        float cone = smoothstep(cos(coneangle), cos(max(coneangle - edge, 0)), cosang);
        float barn = smoothstep(barnleft - barnsoft, barnleft + barnsoft, x)
                   * (1 - smoothstep(barnright - barnsoft, barnright + barnsoft, x));
        float near = smoothstep(cuton - cutonsoft, cuton + cutonsoft, dist);
        Cl = intensity * lightcolor * cone * barn * near / (dist * dist) * (1 + 0 * y);
    }
}
