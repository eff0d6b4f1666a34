// Case 5 (W2001): C-style float suffixes.
surface float_suffix(float Kd = 0.5f)  // expect: W2001
{
    float k = 2.f * s + 1e-1f;  // expect: W2001 W2001
    Ci = Kd * k * Cs;
}
