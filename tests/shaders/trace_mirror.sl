/* A mirror: the colour seen along the reflected ray (the hit object's Cs in exact mode,
 * a sharp reflection closure in physical mode). On the occluder scene the plane shows
 * the square floating above it; maxdist shorter than the way up hides it. */
surface trace_mirror(float maxdist = 0)
{
    normal Nf = faceforward(normalize(N), I);
    vector R = reflect(normalize(I), Nf);
    color seen = maxdist > 0 ? trace(P, R, "maxdist", maxdist) : trace(P, R);
    Ci = 0.1 + 0.9 * seen;
    Oi = 1;
}
