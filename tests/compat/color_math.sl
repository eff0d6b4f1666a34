// Case 2 (W3007): pow() of a colour, mix() with a colour blend: component by component.
surface color_math(float gamma = 2.2; color colorA = color(1, 0.2, 0.1);
                   color colorB = color(0.1, 0.3, 1))
{
    color c = color(s, t, 0.5);
    color g = pow(c, 1 / gamma);  // expect: W3007
    color m = mix(colorA, colorB, c);  // expect: W3007
    Ci = 0.5 * g + 0.5 * m;
}
