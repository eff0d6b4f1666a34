/*
 * A surface that calls a co-shader's method through a handle: the co-shader
 * the material names "pattern" (rsl2osl --coshader pattern=stripes.sl) tints
 * the base colour; with no such co-shader the handle is null and the
 * surface is plain. It also reads the co-shader's member `phase`.
 */
surface patterned(float Kd = 0.8; float Kp = 0.25)
{
    shader pat = getshader("pattern");
    color base = color(0.9, 0.6, 0.3);
    float glow = 0;
    if (pat != null) {
        base = pat->tint(base);
        glow = Kp * pat->phase;
    }
    normal Nf = faceforward(normalize(N), I);
    Oi = Os;
    Ci = Oi * (base * (0.1 + Kd * diffuse(Nf)) + glow);
}
