/* Half mirror, half diffuse: in physical mode trace(P, reflect(I, Nf)) is Cycles'
 * reflection closure, so the plane mirrors the lit square above it. */
surface trace_mirror_phys(float Kr = 0.5)
{
    normal Nf = faceforward(normalize(N), I);
    Ci = Kr * trace(P, reflect(I, Nf)) + (1 - Kr) * Cs * diffuse(Nf);
    Oi = 1;
}
