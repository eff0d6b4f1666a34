/*
 * Bump mapping as RISpec 3.2 (section 15.6.2) describes it: move P along the normal by a
 * pattern, then recompute the normal with calculatenormal() and shade with it.
 */
surface ripple_bump(float Km = 0.04; float frequency = 10)
{
    normal Nn = normalize(N);
    float h = sin(s * frequency * 2 * PI) * sin(t * frequency * PI);
    point Pb = P + Km * h * Nn;
    normal Nb = calculatenormal(Pb);
    vector L = normalize(vector(-1, -1, 1));
    Oi = Os;
    Ci = Oi * (color(0.5) + 0.5 * color(xcomp(Nb), ycomp(Nb), zcomp(Nb))) * max(0, Nb . L);
}
