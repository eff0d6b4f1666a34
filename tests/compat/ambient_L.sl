// Case 3 (W3008): `L = 0;` in an ambient light, outside illuminate: it sets nothing.
light ambient_L(float intensity = 0.5; color lightcolor = color(1, 0.8, 0.6))
{
    Cl = intensity * lightcolor;
    L = 0;  // expect: W3008
}
