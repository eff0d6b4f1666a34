/* gather() under the square of the occluder scene: R is the fraction of the k x k rays
 * round the normal that hit something, G the mean hit distance / 2, B the mean height of
 * the hit points (the square is at z = 0.6); "surface:Ci" is the hit object's colour. */
surface gather_hits(float samples = 16; float angle = 0.6)
{
    normal Nf = faceforward(normalize(N), I);
    float hits = 0, misses = 0, len = 0, sumlen = 0, sumz = 0;
    point hp = 0;
    color seen = 0, sumc = 0;
    gather("illuminance", P, Nf, angle, samples, "ray:length", len, "primitive:P", hp,
           "surface:Ci", seen) {
        hits += 1;
        sumlen += len;
        sumz += zcomp(hp);
        sumc += seen;
    } else {
        misses += 1;
    }
    float n = max(1, hits);
    Ci = color(hits / max(1, hits + misses), sumlen / n / 2, sumz / n) * comp(sumc, 1) / n;
    if (hits == 0)
        Ci = color(0, 0, 0.05);
    Oi = 1;
}
