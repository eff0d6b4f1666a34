/* clamptoalpha: every component of a premultiplied colour lies in [0, alpha]
 * (RISpec 3.2's clamptoalpha imager). */
imager clamptoalpha()
{
    Ci = clamp(Ci, color 0, color (alpha, alpha, alpha));
}
