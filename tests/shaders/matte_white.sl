/* A white diffuse surface: in physical mode under a white world and no other light,
 * with direct light only, Cycles path-traces 1 - occlusion() (bench/occlusion.py). */
surface matte_white()
{
    Ci = diffuse(faceforward(normalize(N), I));
    Oi = 1;
}
