/* The direction-coded lat-long map looked up over the whole sphere of directions:
 * s is the longitude round world z, t the latitude (-90 to 90 degrees). */
surface tex_environment()
{
    float theta = 2 * PI * s, phi = PI * (t - 0.5);
    vector R = vector(cos(phi) * cos(theta), cos(phi) * sin(theta), sin(phi));
    Ci = color environment("../textures/envlatl.exr", R);
    Oi = 1;
}
