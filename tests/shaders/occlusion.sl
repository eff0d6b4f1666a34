/* PRMan-style ambient occlusion: white where the hemisphere is open, dark under the
 * square of the occluder scene. */
surface occlusion(float samples = 16; float maxdist = 0)
{
    normal Nf = faceforward(normalize(N), I);
    float occ = maxdist > 0 ? occlusion(P, Nf, samples, "maxdist", maxdist)
                            : occlusion(P, Nf, samples);
    Ci = 1 - occ;
    Oi = 1;
}
