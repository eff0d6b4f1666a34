// Case 5 (W3013): more initialiser values than the array holds: aqsl warned and dropped
// the rest.
surface array_truncate(float w[2] = {0.25, 0.75, 9})  // expect: W3013
{
    color pal[3] = {color(1, 0, 0), color(0, 1, 0), color(0, 0, 1), color(9)};  // expect: W3013
    Ci = w[0] * pal[0] * s + w[1] * pal[2] * t + 0.2 * pal[1];
}
