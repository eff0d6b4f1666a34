/* A surface that asks the material's other shaders: the displacement's
 * output "height" colours it, the atmosphere's "distance" (read with
 * atmosphere() and incident()) scales a tint; opposite() has no answer. */
surface askpeers(color lo = color(0.2, 0.3, 0.9); color hi = color(0.9, 0.8, 0.2))
{
    float h = -1;
    float found = displacement("height", h);
    float dist = 0;
    float dist2 = 0;
    float a = atmosphere("distance", dist);
    float b = incident("distance", dist2);
    float inside = 7;
    float c = opposite("distance", inside);
    Oi = Os;
    Ci = mix(lo, hi, h) * found + color(dist, dist2, inside) * 0.01 + color(a, b, c) * 0.001;
}
