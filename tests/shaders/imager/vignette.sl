/* vignette: darken the pixels by their distance from the image centre in raster
 * space (P is the pixel centre, x right, y down from the top-left corner). */
imager vignette(float xcenter = 3; float ycenter = 2; float radius = 4)
{
    float d = distance(P, point (xcenter, ycenter, 0));
    float k = 1 - smoothstep(0, radius, d);
    Ci *= k;
    alpha *= k;
}
