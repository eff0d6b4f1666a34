/*
 * A wire-mesh screen, after the "screen" shader of the RenderMan Companion: a grid of
 * lines in s and t (each line a fraction `density` of its period wide) is opaque and
 * shaded like plastic; between the lines the surface is fully transparent (Oi = 0), so
 * the surfaces behind show through.
 */
surface wire_screen(float Ka = 0.1, Kd = 0.6, Ks = 0.3, roughness = 0.1;
                    float density = 0.25, frequency = 12;
                    color specularcolor = 1)
{
    normal Nf = faceforward(normalize(N), I);
    vector V = -normalize(I);
    if (mod(s * frequency, 1) < density || mod(t * frequency, 1) < density)
        Oi = 1;
    else
        Oi = 0;
    Ci = Oi * (Cs * (Ka * ambient() + Kd * diffuse(Nf))
               + specularcolor * Ks * specular(Nf, V, roughness));
}
