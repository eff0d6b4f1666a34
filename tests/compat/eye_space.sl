// Case 4 (W3011): "eye" is PRMan's and BMRT's name for camera space, also as a value.
surface eye_space(string space = "eye")
{
    point q = transform("eye", P);  // expect: W3011
    point o = point "eye" (0, 0, 0);  // expect: W3011
    vector z = vtransform(space, "world", vector(0, 0, 1));  // the view direction
    float d = distance(o, P);
    Ci = color(mod(xcomp(q), 1), 0.05 * zcomp(q), 0.05 * d) + 0.2 * zcomp(z);
}
