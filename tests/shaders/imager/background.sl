/* background: a solid colour behind the image (RISpec 3.2, the background imager):
 * the pixel colour is premultiplied, so "over" is Ci + (1 - alpha) * bgcolor. */
imager background(color bgcolor = color (0.2, 0.3, 0.4))
{
    Ci += (1 - alpha) * bgcolor;
    Oi = 1;
    alpha = 1;
}
