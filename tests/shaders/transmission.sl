/* transmission() between the shading point and a fixed point above the scene: black in
 * the square's shadow from that point, white elsewhere (visibility() gives the same). */
surface transmission(point from = point(0.3, 0.2, 2.5); float usevisibility = 0)
{
    color seen = usevisibility > 0 ? color(visibility(P, from)) : transmission(P, from);
    Ci = 0.2 + 0.8 * seen;
    Oi = 1;
}
