// Case 1 (W3004): uniform locals that receive varying values become varying, as in the
// fractal-sum helpers of noise headers: a uniform loop counter with a varying condition.
surface uniform_promoted(float octaves = 4)
{
    uniform color c = 0;
    c = color(s, t, 0.5);  // expect: W3004
    uniform float i;
    float fw = 0.1 + 0.3 * s, sum = 0;
    for (i = 0; i < octaves && fw < 1; i += 1) {  // expect: W3004
        sum += fw;
        fw *= 2;
    }
    Ci = c * sum * 0.5 + 0.1 * i;
}
