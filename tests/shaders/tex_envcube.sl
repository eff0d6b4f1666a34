/* The direction-coded cube-face environment (tests/textures/cube_*.png, made a lat-long
 * map by rsl-bridge maketx --envcube) looked up over the whole sphere of directions:
 * s is the longitude round world z, t the latitude (-90 to 90 degrees). */
surface tex_envcube()
{
    float theta = 2 * PI * s, phi = PI * (t - 0.5);
    vector R = vector(cos(phi) * cos(theta), cos(phi) * sin(theta), sin(phi));
    Ci = color environment("../textures/envcube.tx", R);
    Oi = 1;
}
