/*
 * Every co-shader present, in the order named, tints the colour in turn
 * (getshaders() and a shader[] array).
 */
surface layered()
{
    shader layers[] = getshaders();
    color c = color(0.9, 0.9, 0.9);
    uniform float i;
    for (i = 0; i < arraylength(layers); i += 1)
        c = layers[i]->tint(c);
    Oi = Os;
    Ci = Oi * c;
}
