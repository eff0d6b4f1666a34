/* fog: RISpec 3.2 appendix A's fog volume. The light of the surface is attenuated
 * exponentially with the distance it travels, length(I) (RSL's I is not normalised),
 * and the background colour scatters in. */
volume fog(float distance = 1; color background = 0)
{
    float d = 1 - exp(-length(I) / distance);
    Ci = mix(Ci, background, d);
    Oi = mix(Oi, color (1, 1, 1), d);
}
