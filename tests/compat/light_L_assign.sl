// Case 3 (W3009): uberlight-style lights assign L inside illuminate.
light light_L_assign(float intensity = 1; point from = point "shader" (0, 0, 0))
{
    illuminate(from) {
        L = Ps - from + vector(0, 0, -2);  // expect: W3009 (a direction tilted down)
        Cl = intensity / max(L . L, 1);
    }
}
