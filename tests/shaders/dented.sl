// An RSL 2.0 shader object with displacement and surface methods sharing a member:
// the displacement method computes the height of ridges along s, moves P along N by it
// and tilts N by the ridges' slope; the surface method colours by that height. As
// RenderMan runs displacement before surface on the same object (RISpec 3.2 9.1,
// RSL 2.0 shader objects), the surface sees the member and the displaced P and N.
class Dented(float Km = 0.05; float freq = 3; color base = color(0.9, 0.55, 0.25);
             color top = color(0.95, 0.95, 1))
{
    varying float height = 0;
    varying float slope = 0;

    public void displacement(output point P; output normal N)
    {
        float a = 2 * PI * freq * s;
        height = 0.5 + 0.5 * sin(a);
        slope = PI * freq * cos(a);
        normal Nn = normalize(N);
        P += Km * height * Nn;
        N = normalize(Nn - Km * slope * normalize(dPdu));
    }

    public void surface(output color Ci, Oi)
    {
        normal Nf = faceforward(normalize(N), I);
        Oi = Os;
        Ci = Oi * mix(base, top, height) * (0.1 + 0.9 * diffuse(Nf));
    }
}
