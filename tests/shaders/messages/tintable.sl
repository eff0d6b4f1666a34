/* A matte surface whose "lighttint" parameter a light reads with surface(). */
surface tintable(float Kd = 1; color lighttint = color (1, 0.5, 0.25))
{
    normal Nf = faceforward(normalize(N), I);
    Oi = Os;
    Ci = Os * Cs * Kd * diffuse(Nf);
}
