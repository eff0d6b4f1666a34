/* A displacement shader with an output parameter: ridges along s whose height
 * the surface reads with displacement("height", h). Written for
 * tests/test_passing.py from RISpec 3.2 section 15.8 (message passing). */
displacement ridges(float Km = 0.05; float freq = 3; output varying float height = 0)
{
    height = 0.5 + 0.5 * sin(2 * PI * freq * s);
    P += Km * height * normalize(N);
    N = calculatenormal(P);
}
