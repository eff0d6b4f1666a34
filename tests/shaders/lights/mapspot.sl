/* PRMan's classic shadowspot, as production lights are written: the shadow map named by
 * shadowname darkens Cl. rsl_bridge traces a ray toward the light instead of reading the
 * map (docs/design.md, "Textures"). */
light mapspot(float intensity = 1; color lightcolor = 1;
              point from = point "shader" (0, 0, 0);
              point to = point "shader" (0, 0, 1);
              float coneangle = radians(30);
              float conedeltaangle = radians(5);
              float beamdistribution = 2;
              string shadowname = "")
{
    uniform vector A = (to - from) / length(to - from);
    illuminate(from, A, coneangle) {
        float cosangle = (L . A) / length(L);
        float atten = pow(cosangle, beamdistribution) / (L . L);
        atten *= smoothstep(cos(coneangle), cos(coneangle - conedeltaangle), cosangle);
        Cl = atten * intensity * lightcolor;
        if (shadowname != "")
            Cl *= 1 - shadow(shadowname, Ps);
    }
}
