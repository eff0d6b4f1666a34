surface edge()
{
    /* 1 where (s * 3) / 3 rounds to s or above, 0 where it rounds below: a threshold
       that each pixel's rounding decides */
    Ci = color(step(s, (s * 3) / 3), 0.5, step(t, (t * 7) / 7));
}
