/* PRMan's indirectdiffuse(): the mean colour seen over the cosine-weighted hemisphere
 * (the hit object's colour: white here, so it equals occlusion() ray for ray). */
surface indirect(float samples = 16; float maxdist = 0)
{
    normal Nf = faceforward(normalize(N), I);
    Ci = maxdist > 0 ? indirectdiffuse(P, Nf, samples, "maxdist", maxdist)
                     : indirectdiffuse(P, Nf, samples);
    Oi = 1;
}
