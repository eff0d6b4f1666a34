// Case 5 (W2003): a macro that ends in ';' leaves a stray ';' before ')'.
#define SURFACE_PARAMS float Kd = 0.8; color tint = color(1, 0.5, 0.25);
surface param_semicolon(SURFACE_PARAMS;)  // expect: W2003
{
    Ci = Kd * tint * t;
}
