// Case 2 (W3005): casts between point-like types and colour copy the components.
surface color_casts()
{
    vector V = -normalize(I);
    color n = color(normalize(N));  // expect: W3005
    color v = color(V);  // expect: W3005
    color p = color(P);  // expect: W3005
    point q = point(Cs * 0.5);  // expect: W3005
    Ci = 0.25 * (n + 1) + 0.2 * v * v + 0.05 * p + color(0.1, 0.1, 0.1) * xcomp(q);
}
