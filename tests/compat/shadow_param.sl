// Case 5 (W3012): a local that hides a parameter of the same name.
surface shadow_param(float Kd = 0.5)
{
    float Kd = Kd * s;  // expect: W3012
    Ci = Kd * Cs;
}
