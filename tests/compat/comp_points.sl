// Case 2 (W3006): comp() and setcomp() on points, vectors and normals.
surface comp_points()
{
    float x = comp(P, 0);  // expect: W3006
    vector w = vector(s, t, 0);
    setcomp(w, 2, 0.5 + 0.25 * sin(6 * x));  // expect: W3006
    normal n = normalize(N);
    Ci = color(comp(w, 0), comp(w, 2), 0.5 + 0.5 * comp(n, 2));  // expect: W3006 W3006 W3006
}
