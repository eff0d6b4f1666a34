/* rayinfo(): camera rays are depth 0 and of type "camera" (R = 1 when both answers are
 * given and right, G the depth + 0.5, B raydepth() + 0.25). */
surface rayinfo()
{
    float d = -1;
    string k = "";
    float ok = rayinfo("depth", d) + rayinfo("type", k);
    Ci = color(ok / 2 * match("^camera$", k), d + 0.5, raydepth() + 0.25);
    Oi = 1;
}
